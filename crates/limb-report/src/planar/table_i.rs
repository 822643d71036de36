//! Table I (the paper's robustness study) for each preset beside the
//! paper's, and Table I's design at twice the paper's model error.

use std::fmt::Write as _;

use limb_mpc::Preset;
use limb_sim::paper;
use limb_sim::study::TrialRecord;

use super::records::{distinct, failure_text, mean_sd, of, of_goal, ok};
use crate::ReportError;

type Res<T> = Result<T, ReportError>;

fn pm(v: &[f64], digits: usize) -> String {
    if v.is_empty() {
        return "-".into();
    }
    let (m, sd) = mean_sd(v);
    format!("{m:.digits$} +/- {sd:.digits$}")
}

/// Table I for each preset beside the paper's.
pub(super) fn table_i(records: &[TrialRecord], ps: &[Preset], md: &mut String) -> Res<()> {
    let any = ps.iter().any(|p| !of(records, "robustness", *p).is_empty());
    if !any {
        return Ok(());
    }
    md.push_str("## Table I: robustness (Section V-B)\n\n");
    // Counting, from the records of the first preset that has them.
    if let Some(p) = ps.iter().find(|p| !of(records, "robustness", **p).is_empty()) {
        let rs: Vec<&TrialRecord> = of(records, "robustness", *p)
            .into_iter()
            .filter(|r| r.trial.goal_label.as_deref() == Some(paper::TABLE_I[0].label))
            .collect();
        writeln!(
            md,
            "Per goal, {} rows as in the paper (stiffness low/medium/high, modelled mass and length -15/0/+15%, \
             one factor at a time): the nominal configuration is in each of the three groups, and the simulator is \
             deterministic, so the rows are {} distinct configurations. Success is counted over the rows (as the \
             paper's) and over the distinct configurations; slip, R^2, forces and times are mean +/- sd over the \
             distinct configurations (over the rows the repeated nominal trial would deflate the sd). Max force per \
             trial is the larger of the two effectors'. The paper does not say whether its R^2 is over all trials or \
             the successful ones, so both are given. Lift and return times are over the successful trials.\n",
            rs.len(),
            distinct(&rs).len()
        )?;
    }
    md.push_str("| goal | source | success (rows) | success (distinct) | mean slip (cm) | R^2, all | R^2, successful | mean max force (N) | max max force (N) | lift (s) | return (s) |\n");
    md.push_str("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
    for row in paper::TABLE_I {
        writeln!(
            md,
            "| {} | *paper* | {}/{} | | {} +/- {} | {} +/- {} (not stated which) | | {} +/- {} | {} | | |",
            row.label,
            row.successes,
            paper::TABLE_I_TRIALS,
            row.slip_cm.0,
            row.slip_cm.1,
            row.r2.0,
            row.r2.1,
            row.mean_max_force_n.0,
            row.mean_max_force_n.1,
            row.max_max_force_n
        )?;
        for p in ps {
            let rs = of_goal(records, "robustness", *p, row.label);
            if rs.is_empty() {
                continue;
            }
            let d = distinct(&rs);
            let sums: Vec<_> = d.iter().filter_map(|r| r.summary.as_ref().ok()).collect();
            let succ: Vec<_> = d.iter().filter(|r| ok(r)).filter_map(|r| r.summary.as_ref().ok()).collect();
            let slip: Vec<f64> = sums.iter().map(|s| s.mean_slip_cm).collect();
            let r2: Vec<f64> = sums.iter().filter_map(|s| s.r2).collect();
            let r2_ok: Vec<f64> = succ.iter().filter_map(|s| s.r2).collect();
            let force: Vec<f64> = sums.iter().map(|s| s.max_force_n[0].max(s.max_force_n[1])).collect();
            let lift: Vec<f64> = succ.iter().filter_map(|s| s.lift_time_s).collect();
            let ret: Vec<f64> = succ.iter().filter_map(|s| s.return_time_s).collect();
            writeln!(
                md,
                "| {} | `{}` | {} | {} | {} | {} | {} | {:.2} | {} | {} |",
                row.label,
                p.name(),
                successes(&rs, &d),
                pm(&slip, 3),
                pm(&r2, 4),
                pm(&r2_ok, 4),
                pm(&force, 2),
                force.iter().copied().fold(0.0, f64::max),
                pm(&lift, 1),
                pm(&ret, 1)
            )?;
        }
    }
    writeln!(
        md,
        "\nThe paper's failures: {} (Goal 1) and {} (Goal 2).\n",
        paper::TABLE_I_FAILURES[0],
        paper::TABLE_I_FAILURES[1]
    )?;
    md.push_str("Per trial:\n\n| preset | trial | success | slip (cm) | R^2 | max force (N) | lift (s) | return (s) | budget (s) |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
    let opt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.1}"));
    for p in ps {
        for r in of(records, "robustness", *p) {
            if let Ok(s) = &r.summary {
                writeln!(
                    md,
                    "| {} | {} | {} | {:.3} | {} | {:.1} | {} | {} | {:.1} |",
                    p.name(),
                    r.trial.id,
                    s.success,
                    s.mean_slip_cm,
                    s.r2.map_or("-".to_string(), |v| format!("{v:.4}")),
                    s.max_force_n[0].max(s.max_force_n[1]),
                    opt(s.lift_time_s),
                    opt(s.return_time_s),
                    s.time_budget_s
                )?;
            }
        }
    }
    Ok(())
}

/// The two success cells of a Table I row: over the rows `rs` and over
/// their distinct configurations `d`.
fn successes(rs: &[&TrialRecord], d: &[&TrialRecord]) -> String {
    let n = |v: &[&TrialRecord]| v.iter().filter(|r| ok(r)).count();
    format!("{}/{} | {}/{}", n(rs), rs.len(), n(d), d.len())
}

/// Table I's design at twice the paper's model error
/// (`examples/studies/robustness30.toml`).
pub(super) fn table_i_30(records: &[TrialRecord], ps: &[Preset], md: &mut String) -> Res<()> {
    let study = "robustness30";
    if !ps.iter().any(|p| !of(records, study, *p).is_empty()) {
        return Ok(());
    }
    md.push_str(
        "\n## Table I's design at +/-30% model error\n\n`examples/studies/robustness30.toml`: the rows of Table I \
         with the modelled mass and length off by -30/0/+30% instead of 15% (nothing is chosen on these trials). \
         Counted as Table I above.\n\n",
    );
    md.push_str("| goal | preset | success (rows) | success (distinct) | mean slip (cm) | mean max force (N) | max max force (N) | failed |\n| --- | --- | --- | --- | --- | --- | --- | --- |\n");
    for row in paper::TABLE_I {
        for p in ps {
            let rs = of_goal(records, study, *p, row.label);
            if rs.is_empty() {
                continue;
            }
            let d = distinct(&rs);
            let sums: Vec<_> = d.iter().filter_map(|r| r.summary.as_ref().ok()).collect();
            let slip: Vec<f64> = sums.iter().map(|s| s.mean_slip_cm).collect();
            let force: Vec<f64> = sums.iter().map(|s| s.max_force_n[0].max(s.max_force_n[1])).collect();
            let failed: Vec<String> =
                d.iter().filter(|r| !ok(r)).map(|r| format!("{}: {}", r.trial.id, failure_text(r))).collect();
            writeln!(
                md,
                "| {} | `{}` | {} | {} | {} | {:.2} | {} |",
                row.label,
                p.name(),
                successes(&rs, &d),
                pm(&slip, 3),
                pm(&force, 2),
                force.iter().copied().fold(0.0, f64::max),
                if failed.is_empty() { "-".to_string() } else { failed.join("; ") }
            )?;
        }
    }
    Ok(())
}
