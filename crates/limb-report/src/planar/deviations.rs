//! What each preset sets, every failure of the goal and robustness
//! studies, and every deviation from the paper with its measured effect.

use std::fmt::Write as _;

use limb_mpc::{MpcParams, Preset, SafetyEventKind};
use limb_sim::paper;
use limb_sim::study::TrialRecord;
use limb_sim::{TrialConfig, TrialStatus, WorldConfig};

use super::records::{failure_text, of, ok};
use crate::ReportError;

type Res<T> = Result<T, ReportError>;

/// What each preset sets, read from the structs.
pub(super) fn presets_section(md: &mut String) -> Res<()> {
    md.push_str("## The presets\n\n");
    md.push_str(
        "`paper` is the paper's controller, unsupervised, with the paper's servoed effectors; `recommended` is \
         this project's, supervised (`limb_mpc::Preset`; the deviations from the paper: \"Every deviation from the \
         paper\" below).\n\n",
    );
    md.push_str("| setting | paper | recommended |\n| --- | --- | --- |\n");
    let [p, r] = Preset::ALL.map(|p| (p.mpc(), p.follower()));
    let row = |md: &mut String, name: &str, a: String, b: String| writeln!(md, "| {name} | {a} | {b} |");
    row(
        md,
        "linearisation (Eq. 17-19)",
        format!("{:?}", p.0.linearization),
        format!("{:?}", r.0.linearization),
    )?;
    row(
        md,
        "contact frames of the predicted pose",
        p.0.rotate_contact_frames.to_string(),
        r.0.rotate_contact_frames.to_string(),
    )?;
    row(md, "settling prediction", p.0.predict_settling.to_string(), r.0.predict_settling.to_string())?;
    row(
        md,
        "stability margin (N m/rad)",
        opt(p.0.min_stability_nm_per_rad),
        opt(r.0.min_stability_nm_per_rad),
    )?;
    row(md, "friction reserve", p.0.friction_reserve.to_string(), r.0.friction_reserve.to_string())?;
    row(md, "on QP failure", on_failure(&p.0), on_failure(&r.0))?;
    row(md, "follower advance", format!("{:?}", p.1.advance), format!("{:?}", r.1.advance))?;
    row(md, "follower integral gain", p.1.integral_gain.to_string(), r.1.integral_gain.to_string())?;
    md.push('\n');
    Ok(())
}

fn opt(v: Option<f64>) -> String {
    v.map_or("none".into(), |v| v.to_string())
}

fn on_failure(m: &MpcParams) -> String {
    if m.relax_on_failure { "relaxed QP".into() } else { "zero step".into() }
}

/// Every failure of the goal and robustness studies.
pub(super) fn failures(records: &[TrialRecord], md: &mut String) -> Res<()> {
    md.push_str("## Every failure: which criterion failed and when\n\n");
    let fails: Vec<&TrialRecord> = records
        .iter()
        .filter(|r| !ok(r) && (r.trial.study == "goals" || r.trial.study == "robustness"))
        .collect();
    if fails.is_empty() {
        md.push_str("None.\n");
    }
    for r in fails {
        writeln!(
            md,
            "- `{}` `{}/{}` goal {:?}: {}",
            r.trial.preset.name(),
            r.trial.study,
            r.trial.id,
            r.trial.config.goal_rad,
            failure_text(r)
        )?;
    }
    Ok(())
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
pub(super) fn deviations(records: &[TrialRecord], ps: &[Preset], md: &mut String) -> Res<()> {
    md.push_str("\n## Every deviation from the paper\n\n");
    md.push_str(
        "Between the paper and the `paper` preset: its controller and follower are the paper's (Eq. 17 with a \
         constant Jacobian, a zero step when the QP fails, one waypoint per tick), `f_break` 5 N on every limb, \
         and it runs unsupervised (`SafetyParams::observing`: the supervisor's events are recorded, none acts, \
         no reachability check), so that its trials end by the trial loop's own criteria alone, as the \
         paper's. What still differs:\n\n",
    );
    md.push_str("| item | paper | `paper` here | why | measured effect |\n| --- | --- | --- | --- | --- |\n");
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
    let hip = limb_model::description::LEG_HIP_RANGE_RAD;
    let knee = limb_model::description::LEG_KNEE_RANGE_RAD;
    let rows: Vec<[String; 5]> = vec![
        [
            "QP solver".into(),
            "OpenOpt with cvxopt (the authors' code)".into(),
            "a warm-started active-set method, Clarabel behind it".into(),
            "pure Rust, fast enough for any control loop".into(),
            "none expected: the same QP's optimum (tested against a second solver, crates/limb-mpc/tests)".into(),
        ],
        [
            "effector rotation".into(),
            "actively rotated to keep contact (the authors' code: a joint servo)".into(),
            format!("{:?} (a velocity servo; the paper gives no gain)", pt.world.effector.rotation),
            "the paper's effectors, as near as a planar world has them".into(),
            "docs/effector_rotation.md (`cargo run --release --example compare_rotation`)".into(),
        ],
        [
            "joint limits".into(),
            "the knee's -0.01 rad (Section V-A); no hip limits given".into(),
            format!("hip {hip:?} rad, knee {knee:?} rad (the authors' code)"),
            "the text gives only the knee's upper limit".into(),
            "not measured".into(),
        ],
        [
            "limb radii".into(),
            "named in the gravity and Jacobian terms, no values given".into(),
            format!(
                "thigh {} m, shank {} m (the authors' code)",
                limb_model::params::LEG_THIGH_RADIUS_M,
                limb_model::params::LEG_SHANK_RADIUS_M
            ),
            "the text gives none".into(),
            "not measured".into(),
        ],
        [
            "force sensing".into(),
            "the contact forces of the simulator".into(),
            format!(
                "the contact solver's impulses over dt, averaged over {} physics steps (`WorldConfig::force_smoothing_steps`; the authors' code smoothed over 20 samples)",
                world.force_smoothing_steps
            ),
            "Rapier's per-step impulses are noisy".into(),
            "not measured".into(),
        ],
        [
            "timeout".into(),
            "none given".into(),
            format!(
                "{} s per trial; the authors' code's {} s per movement is recorded by the observing supervisor, not acted on",
                pt.timeout_s,
                paper::AUTHORS_MOVE_TIMEOUT_S
            ),
            "the trial limit only bounds the run".into(),
            format!("trials ended by a timeout: {}", per(&timeouts)),
        ],
        [
            "hold at the goal".into(),
            "\"hold the goal configuration\" (Fig. 3), for how long not given".into(),
            format!("{} s (the authors' code)", pt.hold_s),
            "the text gives none".into(),
            "not measured".into(),
        ],
        [
            "start state".into(),
            "the actual leg's start pose".into(),
            "placed with the model's normal-only support at the start pose, then the controller settles it there".into(),
            "the world's leg is not the model".into(),
            "not measured".into(),
        ],
        [
            "goal grid".into(),
            "25 goals shown in Fig. 4 only".into(),
            "a reconstruction (examples/studies/goals.toml)".into(),
            "the text does not list the goals".into(),
            "see Fig. 4 and Platform height".into(),
        ],
        [
            "platform height".into(),
            "not given".into(),
            format!("top at {} m", world.leg_platform_top_m),
            "chosen with the grid".into(),
            "see Platform height".into(),
        ],
        [
            "simulator and ragdoll".into(),
            format!("{}, the authors' ragdoll", paper::SIMULATOR),
            "Rapier 2D, a planar ragdoll with the paper's link lengths and masses".into(),
            "a pure-Rust world that builds with cargo".into(),
            "another engine: see Worlds".into(),
        ],
        [
            "counting".into(),
            format!("{} trials per goal, the nominal one in each group", paper::TABLE_I_TRIALS),
            "success over the rows and over distinct configurations; statistics over distinct configurations".into(),
            "a deterministic simulator runs a repeated configuration once".into(),
            "Table I, both columns".into(),
        ],
    ];
    for r in rows {
        writeln!(md, "| {} | {} | {} | {} | {} |", r[0], r[1], r[2], r[3], r[4])?;
    }
    writeln!(
        md,
        "\n`recommended` differs from `paper` in the settings of the presets table (`{:?}` linearisation, rotated \
         contact frames, settling prediction, stability margin {} N m/rad, friction reserve {}, relaxed QP on failure; \
         follower {:?} with integral gain {}), the limbs' own `f_break`, this project's supervisor acting on every \
         check (contact, slip, force, joint limits, mismatch, external moment, stability, stall, sensors, \
         reachability) and passive effectors against a damper of {} N m s/rad. Goal study {}; Table I {}; goal and \
         robustness trials ended by a safety stop or refusal: {}. Its stability margin and friction reserve, and the \
         supervisor's measured limits, are chosen on tuning sets (docs/controller_tuning.md, \
         docs/safety_tuning.md), not on these trials.",
        rec.linearization,
        opt(rec.min_stability_nm_per_rad),
        rec.friction_reserve,
        rf.advance,
        rf.integral_gain,
        world.effector.rotational_damping_nms_per_rad,
        by_preset("goals"),
        by_preset("robustness"),
        per(&stops)
    )?;
    Ok(())
}
