//! Table I (the paper's robustness study) for each preset beside the
//! paper's, and Table I's design at twice the paper's model error.

use minijinja::context;

use limb_mpc::Preset;
use limb_sim::paper;
use limb_sim::study::TrialRecord;

use super::records::{distinct, failure_text, mean_sd, of, of_goal, ok};
use crate::ReportError;
use crate::templates::render;

type Res<T> = Result<T, ReportError>;

fn pm(v: &[f64], digits: usize) -> String {
    if v.is_empty() {
        return "-".into();
    }
    let (m, sd) = mean_sd(v);
    format!("{m:.digits$} +/- {sd:.digits$}")
}

/// Table I for each preset beside the paper's (nothing without
/// robustness records).
pub(super) fn table_i(records: &[TrialRecord], ps: &[Preset]) -> Res<String> {
    let with: Vec<Preset> =
        ps.iter().copied().filter(|p| !of(records, "robustness", *p).is_empty()).collect();
    let Some(first) = with.first() else { return Ok(String::new()) };
    // Counting, from the records of the first preset that has them.
    let rs = of_goal(records, "robustness", *first, paper::TABLE_I[0].label);
    let counting = context! { rows => rs.len(), distinct => distinct(&rs).len() };
    let goals: Vec<_> = paper::TABLE_I
        .iter()
        .map(|row| {
            let presets: Vec<_> = with
                .iter()
                .filter_map(|p| {
                    let rs = of_goal(records, "robustness", *p, row.label);
                    let d = distinct(&rs);
                    let sums: Vec<_> = d.iter().filter_map(|r| r.summary.as_ref().ok()).collect();
                    let succ: Vec<_> =
                        d.iter().filter(|r| ok(r)).filter_map(|r| r.summary.as_ref().ok()).collect();
                    let slip: Vec<f64> = sums.iter().map(|s| s.mean_slip_cm).collect();
                    let r2: Vec<f64> = sums.iter().filter_map(|s| s.r2).collect();
                    let r2_ok: Vec<f64> = succ.iter().filter_map(|s| s.r2).collect();
                    let force: Vec<f64> =
                        sums.iter().map(|s| s.max_force_n[0].max(s.max_force_n[1])).collect();
                    let lift: Vec<f64> = succ.iter().filter_map(|s| s.lift_time_s).collect();
                    let ret: Vec<f64> = succ.iter().filter_map(|s| s.return_time_s).collect();
                    (!rs.is_empty()).then(|| {
                        context! {
                            preset => p.name(),
                            rows => fraction(&rs),
                            distinct => fraction(&d),
                            slip => pm(&slip, 3),
                            r2 => pm(&r2, 4),
                            r2_ok => pm(&r2_ok, 4),
                            force => pm(&force, 2),
                            max_force => format!("{:.2}", force.iter().copied().fold(0.0, f64::max)),
                            lift => pm(&lift, 1),
                            ret => pm(&ret, 1),
                        }
                    })
                })
                .collect();
            context! {
                label => row.label,
                successes => row.successes,
                trials => paper::TABLE_I_TRIALS,
                slip => format!("{} +/- {}", row.slip_cm.0, row.slip_cm.1),
                r2 => format!("{} +/- {}", row.r2.0, row.r2.1),
                force => format!("{} +/- {}", row.mean_max_force_n.0, row.mean_max_force_n.1),
                max_force => row.max_max_force_n.to_string(),
                presets => presets,
            }
        })
        .collect();
    let tenth = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.1}"));
    let trials: Vec<_> = with
        .iter()
        .flat_map(|p| of(records, "robustness", *p))
        .filter_map(|r| {
            let s = r.summary.as_ref().ok()?;
            Some(context! {
                preset => r.trial.preset.name(),
                id => r.trial.id,
                success => s.success.to_string(),
                slip => format!("{:.3}", s.mean_slip_cm),
                r2 => s.r2.map_or("-".to_string(), |v| format!("{v:.4}")),
                force => format!("{:.1}", s.max_force_n[0].max(s.max_force_n[1])),
                lift => tenth(s.lift_time_s),
                ret => tenth(s.return_time_s),
                budget => format!("{:.1}", s.time_budget_s),
            })
        })
        .collect();
    render(
        "planar/table_i.md",
        context! {
            counting => counting,
            goals => goals,
            failures => paper::TABLE_I_FAILURES,
            trials => trials,
        },
    )
}

/// `n/N`: how many of `rs` succeeded, of how many.
fn fraction(rs: &[&TrialRecord]) -> String {
    format!("{}/{}", rs.iter().filter(|r| ok(r)).count(), rs.len())
}

/// Table I's design at twice the paper's model error
/// (`examples/studies/robustness30.toml`; nothing without its records).
pub(super) fn table_i_30(records: &[TrialRecord], ps: &[Preset]) -> Res<String> {
    let study = "robustness30";
    if !ps.iter().any(|p| !of(records, study, *p).is_empty()) {
        return Ok(String::new());
    }
    let mut rows = Vec::new();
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
            rows.push(context! {
                label => row.label,
                preset => p.name(),
                rows => fraction(&rs),
                distinct => fraction(&d),
                slip => pm(&slip, 3),
                force => pm(&force, 2),
                max_force => format!("{:.2}", force.iter().copied().fold(0.0, f64::max)),
                failed => if failed.is_empty() { "-".to_string() } else { failed.join("; ") },
            });
        }
    }
    render("planar/table_i_30.md", context! { rows => rows })
}
