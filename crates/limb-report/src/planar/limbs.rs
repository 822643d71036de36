//! The report's section on the other limbs: the arm's and leg3's
//! goal and robustness studies, per preset, from the records.

use std::collections::BTreeMap;

use limb_mpc::Preset;
use limb_sim::study::TrialRecord;
use limb_sim::{LimbPreset, TrialStatus};
use minijinja::context;

use super::records::{failure_text, of, ok};
use crate::templates::render;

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
/// then each goal study's goals (nothing without the limbs' records).
pub(super) fn limbs_section(records: &[TrialRecord], ps: &[Preset]) -> Res<String> {
    let any =
        LIMB_STUDIES.iter().flat_map(|(_, s)| s).any(|s| ps.iter().any(|p| !of(records, s, *p).is_empty()));
    if !any {
        return Ok(String::new());
    }
    // The pad forces as the records' trials ran them.
    let mut forces = Vec::new();
    for (limb, studies) in LIMB_STUDIES {
        let mut f: Vec<f64> = studies
            .iter()
            .flat_map(|s| ps.iter().flat_map(move |p| of(records, s, *p)))
            .map(|r| r.trial.config.mpc.f_break_n)
            .collect();
        f.sort_by(f64::total_cmp);
        f.dedup();
        if !f.is_empty() {
            let list: Vec<String> = f.iter().map(|f| format!("{f} N")).collect();
            forces.push(context! { limb => limb.name(), forces => list.join(", ") });
        }
    }
    let mut rows = Vec::new();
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
                rows.push(context! {
                    limb => limb.name(),
                    study => study,
                    preset => p.name(),
                    succeeded => format!("{}/{}", rs.iter().filter(|r| ok(r)).count(), rs.len()),
                    reachable => format!("{}/{}", reachable.iter().filter(|r| ok(r)).count(), reachable.len()),
                    ends => if ends.is_empty() {
                        "-".to_string()
                    } else {
                        ends.iter().map(|(k, n)| format!("{n} {k}")).collect::<Vec<_>>().join(", ")
                    },
                    slip => format!("{slip:.2}"),
                    peak => format!("{peak:.1}"),
                });
            }
        }
    }
    let mut goals = Vec::new();
    for (limb, [study, _]) in LIMB_STUDIES {
        if ps.iter().all(|p| of(records, study, *p).is_empty()) {
            continue;
        }
        let mut order: Vec<Vec<f64>> = Vec::new();
        for r in ps.iter().flat_map(|p| of(records, study, *p)) {
            if !order.contains(&r.trial.config.goal_rad) {
                order.push(r.trial.config.goal_rad.clone());
            }
        }
        let rows: Vec<_> = order
            .into_iter()
            .map(|g| {
                let cells: Vec<String> = ps
                    .iter()
                    .map(|p| {
                        of(records, study, *p)
                            .into_iter()
                            .find(|r| r.trial.config.goal_rad == g)
                            .map_or_else(|| "-".to_string(), outcome)
                    })
                    .collect();
                context! { goal => format!("{g:?}"), cells => cells }
            })
            .collect();
        goals.push(context! { limb => limb.name(), study => study, rows => rows });
    }
    let failed: Vec<_> = LIMB_STUDIES
        .iter()
        .flat_map(|(_, s)| s)
        .flat_map(|s| ps.iter().flat_map(move |p| of(records, s, *p)))
        .filter(|r| {
            !ok(r) && matches!(&r.summary, Ok(s) if s.true_reach.as_ref().is_some_and(|t| t.is_reachable()))
        })
        .map(|r| {
            context! {
                study => r.trial.study,
                id => r.trial.id,
                preset => r.trial.preset.name(),
                why => failure_text(r),
            }
        })
        .collect();
    render(
        "planar/limbs.md",
        context! {
            forces => forces,
            rows => rows,
            presets => ps.iter().map(|p| p.name()).collect::<Vec<_>>(),
            goals => goals,
            failed => failed,
        },
    )
}
