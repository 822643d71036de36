//! The report's section on the other limbs: the arm's and leg3's
//! goal and robustness studies, per preset, from the records.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use limb_mpc::Preset;
use limb_sim::study::TrialRecord;
use limb_sim::{LimbPreset, TrialStatus};

use super::records::{failure_text, of, ok};

type Res<T> = Result<T, crate::ReportError>;

/// The studies of each limb other than the leg, in report order.
pub const LIMB_STUDIES: [(LimbPreset, [&str; 2]); 2] = [
    (LimbPreset::Arm, ["arm_goals", "arm_robustness"]),
    (LimbPreset::Leg3, ["leg3_goals", "leg3_robustness"]),
];

/// How a trial ended, in a word: `succeeded`, `refused (reason)`,
/// `stopped (event)`, `completed, failed a criterion`, `timed out`, `error`.
fn outcome(r: &TrialRecord) -> String {
    match &r.summary {
        Ok(s) if s.success => "succeeded".into(),
        Ok(s) => match &s.status {
            TrialStatus::Completed => "completed, failed a criterion".into(),
            TrialStatus::TimedOut => "timed out".into(),
            TrialStatus::Refused { unreachable } => {
                // The reason's serde name (a unit variant is a string, one
                // with fields an object keyed by it).
                let reason = match serde_json::to_value(&unreachable.reason) {
                    Ok(serde_json::Value::String(s)) => s,
                    Ok(serde_json::Value::Object(o)) => o.keys().next().cloned().unwrap_or_default(),
                    _ => String::new(),
                };
                format!("refused ({reason})")
            }
            TrialStatus::SafetyStop { event, .. } => format!("stopped ({})", event.name()),
            TrialStatus::Failed { .. } => "failed".into(),
        },
        Err(_) => "error".into(),
    }
}

/// The section: per limb, study and preset, the successes, how the others
/// ended, the truly reachable trials reached, the slip and the peak force;
/// then each goal study's goals.
pub(super) fn limbs_section(records: &[TrialRecord], ps: &[Preset], md: &mut String) -> Res<()> {
    let any =
        LIMB_STUDIES.iter().flat_map(|(_, s)| s).any(|s| ps.iter().any(|p| !of(records, s, *p).is_empty()));
    if !any {
        return Ok(());
    }
    md.push_str(
        "\n## Other limbs\n\nThe same world, controller, supervisor and criteria with another limb \
         (`limb_sim::LimbPreset`; `cargo run --release --example lift_leg -- --limb arm`): the arm \
         (`limb_model::LimbDescription::arm`, de Leva's reference male, supine on a bed at the shoulder's height) \
         and leg3 (`crates/limb-sim/limbs/leg3.toml`: thigh, shank and foot on three pads). Their studies are \
         `examples/studies/arm_*.toml` and `leg3_*.toml`; both limbs' stability margins and smallest pad \
         forces (`LimbDescription::min_normal_force_n`: the controller's `f_break` and the supervisor's contact \
         threshold; the paper's 5 N stops lifts on a light pad for a contact it still has) were chosen on \
         `arm_tuning.toml` and `leg3_tuning.toml` (docs/controller_tuning.md), none of these trials. *Truly \
         reachable*: the supervisor's static test with the world's own limb (`true_reachability`).\n\n",
    );
    // The pad forces as the records' trials ran them.
    for (limb, studies) in LIMB_STUDIES {
        let mut forces: Vec<f64> = studies
            .iter()
            .flat_map(|s| ps.iter().flat_map(move |p| of(records, s, *p)))
            .map(|r| r.trial.config.mpc.f_break_n)
            .collect();
        forces.sort_by(f64::total_cmp);
        forces.dedup();
        if !forces.is_empty() {
            let list: Vec<String> = forces.iter().map(|f| format!("{f} N")).collect();
            writeln!(md, "- {}: pads held with at least {} in these trials.", limb.name(), list.join(", "))?;
        }
    }
    md.push_str(
        "\n| limb | study | preset | succeeded | truly reachable reached | how the others ended | mean slip (cm) | \
         peak normal force (N) |\n| --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for (limb, studies) in LIMB_STUDIES {
        for study in studies {
            for p in ps {
                let rs = of(records, study, *p);
                if rs.is_empty() {
                    continue;
                }
                let mut ends: BTreeMap<String, usize> = BTreeMap::new();
                for r in rs.iter().filter(|r| !ok(r)) {
                    *ends.entry(outcome(r)).or_default() += 1;
                }
                let reachable: Vec<&&TrialRecord> = rs
                    .iter()
                    .filter(|r| {
                        r.summary
                            .as_ref()
                            .is_ok_and(|s| s.true_reach.as_ref().is_some_and(|t| t.is_reachable()))
                    })
                    .collect();
                let summaries: Vec<_> = rs.iter().filter_map(|r| r.summary.as_ref().ok()).collect();
                let slip =
                    summaries.iter().map(|s| s.mean_slip_cm).sum::<f64>() / summaries.len().max(1) as f64;
                let peak =
                    summaries.iter().flat_map(|s| s.max_normal_force_n.iter().copied()).fold(0.0, f64::max);
                writeln!(
                    md,
                    "| {} | `{study}` | `{}` | {}/{} | {}/{} | {} | {slip:.2} | {peak:.1} |",
                    limb.name(),
                    p.name(),
                    rs.iter().filter(|r| ok(r)).count(),
                    rs.len(),
                    reachable.iter().filter(|r| ok(r)).count(),
                    reachable.len(),
                    if ends.is_empty() {
                        "-".to_string()
                    } else {
                        ends.iter().map(|(k, n)| format!("{n} {k}")).collect::<Vec<_>>().join(", ")
                    },
                )?;
            }
        }
    }
    for (limb, [goals, _]) in LIMB_STUDIES {
        if ps.iter().all(|p| of(records, goals, *p).is_empty()) {
            continue;
        }
        writeln!(md, "\n### {}: each goal of `{goals}`\n", limb.name())?;
        md.push_str("| goal (rad) |");
        for p in ps {
            write!(md, " `{}` |", p.name())?;
        }
        md.push_str("\n| --- |");
        for _ in ps {
            md.push_str(" --- |");
        }
        md.push('\n');
        let mut order: Vec<Vec<f64>> = Vec::new();
        for r in ps.iter().flat_map(|p| of(records, goals, *p)) {
            if !order.contains(&r.trial.config.goal_rad) {
                order.push(r.trial.config.goal_rad.clone());
            }
        }
        for g in order {
            write!(md, "| {g:?} |")?;
            for p in ps {
                let text = of(records, goals, *p)
                    .into_iter()
                    .find(|r| r.trial.config.goal_rad == g)
                    .map_or_else(|| "-".to_string(), outcome);
                write!(md, " {text} |")?;
            }
            md.push('\n');
        }
    }
    let failed: Vec<&TrialRecord> = LIMB_STUDIES
        .iter()
        .flat_map(|(_, s)| s)
        .flat_map(|s| ps.iter().flat_map(move |p| of(records, s, *p)))
        .filter(|r| {
            !ok(r) && matches!(&r.summary, Ok(s) if s.true_reach.as_ref().is_some_and(|t| t.is_reachable()))
        })
        .collect();
    if !failed.is_empty() {
        md.push_str("\nTruly reachable trials that did not succeed:\n\n");
        for r in failed {
            writeln!(
                md,
                "- `{}` `{}` ({}): {}",
                r.trial.study,
                r.trial.id,
                r.trial.preset.name(),
                failure_text(r)
            )?;
        }
    }
    Ok(())
}
