//! What each preset sets, every failure of the goal and robustness
//! studies, and every deviation from the paper with its measured effect.

use minijinja::context;

use limb_mpc::{MpcParams, Preset, SafetyEventKind};
use limb_sim::paper;
use limb_sim::study::TrialRecord;
use limb_sim::{TrialConfig, TrialStatus, WorldConfig};

use super::records::{failure_text, of, ok};
use crate::ReportError;
use crate::templates::render;

type Res<T> = Result<T, ReportError>;

/// What each preset sets, read from the structs.
pub(super) fn presets_section() -> Res<String> {
    let [p, r] = Preset::ALL.map(|p| (p.mpc(), p.follower()));
    let row = |name: &str, a: String, b: String| [name.to_string(), a, b];
    let rows = [
        row(
            "linearisation (Eq. 17-19)",
            format!("{:?}", p.0.linearization),
            format!("{:?}", r.0.linearization),
        ),
        row(
            "contact frames of the predicted pose",
            p.0.rotate_contact_frames.to_string(),
            r.0.rotate_contact_frames.to_string(),
        ),
        row("settling prediction", p.0.predict_settling.to_string(), r.0.predict_settling.to_string()),
        row(
            "stability margin (N m/rad)",
            opt(p.0.min_stability_nm_per_rad),
            opt(r.0.min_stability_nm_per_rad),
        ),
        row("friction reserve", p.0.friction_reserve.to_string(), r.0.friction_reserve.to_string()),
        row("on QP failure", on_failure(&p.0), on_failure(&r.0)),
        row("follower advance", format!("{:?}", p.1.advance), format!("{:?}", r.1.advance)),
        row("follower integral gain", p.1.integral_gain.to_string(), r.1.integral_gain.to_string()),
    ];
    render("planar/presets.md", context! { rows => rows })
}

fn opt(v: Option<f64>) -> String {
    v.map_or("none".into(), |v| v.to_string())
}

fn on_failure(m: &MpcParams) -> String {
    if m.relax_on_failure { "relaxed QP".into() } else { "zero step".into() }
}

/// Every failure of the goal and robustness studies.
pub(super) fn failures(records: &[TrialRecord]) -> Res<String> {
    let failures: Vec<_> = records
        .iter()
        .filter(|r| !ok(r) && (r.trial.study == "goals" || r.trial.study == "robustness"))
        .map(|r| {
            context! {
                preset => r.trial.preset.name(),
                study => r.trial.study,
                id => r.trial.id,
                goal => format!("{:?}", r.trial.config.goal_rad),
                why => failure_text(r),
            }
        })
        .collect();
    render("planar/failures.md", context! { failures => failures })
}

/// Successes of a study for a preset, as "n/N" (or "-").
pub(super) fn count(records: &[TrialRecord], study: &str, p: Preset) -> String {
    let rs = of(records, study, p);
    if rs.is_empty() { "-".into() } else { format!("{}/{}", rs.iter().filter(|r| ok(r)).count(), rs.len()) }
}

/// Trials of the goal and robustness studies of a preset that ended by a
/// status matching `f`.
fn ended(records: &[TrialRecord], p: Preset, f: impl Fn(&TrialStatus) -> bool) -> usize {
    records
        .iter()
        .filter(|r| r.trial.preset == p && (r.trial.study == "goals" || r.trial.study == "robustness"))
        .filter(|r| r.summary.as_ref().is_ok_and(|s| f(&s.status)))
        .count()
}

/// Every deviation from the paper in one table, with its measured effect
/// where the records measure it.
pub(super) fn deviations(records: &[TrialRecord], ps: &[Preset]) -> Res<String> {
    let by_preset = |study: &str| -> String {
        ps.iter()
            .map(|p| format!("`{}` {}", p.name(), count(records, study, *p)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let rec = Preset::Recommended.mpc();
    let rf = Preset::Recommended.follower();
    let world = WorldConfig::default();
    let stops = |p: Preset| {
        ended(records, p, |s| matches!(s, TrialStatus::SafetyStop { .. } | TrialStatus::Refused { .. }))
    };
    let timeouts = |p: Preset| {
        ended(records, p, |s| {
            matches!(s, TrialStatus::TimedOut)
                || matches!(s, TrialStatus::SafetyStop { event: SafetyEventKind::MoveTimeout { .. }, .. })
        })
    };
    let per = |f: &dyn Fn(Preset) -> usize| -> String {
        ps.iter().map(|p| format!("`{}` {}", p.name(), f(*p))).collect::<Vec<_>>().join(", ")
    };
    let pt = TrialConfig::for_preset(Preset::Paper);
    render(
        "planar/deviations.md",
        context! {
            rotation => format!("{:?}", pt.world.effector.rotation),
            hip => format!("{:?}", limb_model::description::LEG_HIP_RANGE_RAD),
            knee => format!("{:?}", limb_model::description::LEG_KNEE_RANGE_RAD),
            thigh_radius => limb_model::params::LEG_THIGH_RADIUS_M.to_string(),
            shank_radius => limb_model::params::LEG_SHANK_RADIUS_M.to_string(),
            smoothing => world.force_smoothing_steps,
            timeout => pt.timeout_s.to_string(),
            move_timeout => paper::AUTHORS_MOVE_TIMEOUT_S.to_string(),
            timeouts => per(&timeouts),
            hold => pt.hold_s.to_string(),
            paper_goals => paper::FIG4_GOALS,
            platform => world.leg_platform_top_m.to_string(),
            simulator => paper::SIMULATOR,
            table_trials => paper::TABLE_I_TRIALS,
            rec => context! {
                linearization => format!("{:?}", rec.linearization),
                margin => opt(rec.min_stability_nm_per_rad),
                reserve => rec.friction_reserve.to_string(),
                advance => format!("{:?}", rf.advance),
                gain => rf.integral_gain.to_string(),
                damper => world.effector.rotational_damping_nms_per_rad.to_string(),
            },
            goals => by_preset("goals"),
            robustness => by_preset("robustness"),
            stops => per(&stops),
        },
    )
}
