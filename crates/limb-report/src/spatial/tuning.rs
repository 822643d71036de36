//! The 3D tuning set's page (docs/tuning_3d.md): its counts and every
//! trial's ending, how far the checks' readings stay from their limits,
//! and each constant chosen there by its rule (the observer's gain, the
//! friction recovery, the controller's friction coefficient), from the
//! records, the prose in `templates/spatial/`.

use minijinja::context;

use super::cells::{gain_name, listed, measured};
use super::ending;
use super::results::sensing_section;
use crate::ReportError;
use crate::templates::render;
use limb_sim3d::candidates::Sweep;
use limb_sim3d::friction::{self, FRICTION_SAFETY_FACTOR, MU_CANDIDATES};
use limb_sim3d::spec::{ANGLE_FILTER_GAIN, FRICTION_RECOVERY};
use limb_sim3d::study::{Headline, SpatialRecord, SpatialStudyKind, harm};
use limb_sim3d::trial::CONTROLLER_MU;
use limb_sim3d::{recovery, tuning};

/// The 3D tuning set's page of its records `all`, read from `path` (named
/// in its text), beside the same set run in another world (`mujoco`: its
/// records and their path) when given: its counts and every trial's ending,
/// against which a change of the 3D controller or supervisor is judged,
/// and how each constant chosen there is chosen.
pub fn tuning_page(
    all: &[SpatialRecord],
    path: &std::path::Path,
    mujoco: Option<(&[SpatialRecord], &std::path::Path)>,
) -> Result<String, ReportError> {
    // The tables read the trials at the controller's own mu; the sweep's
    // section reads every candidate's.
    let chosen: Vec<SpatialRecord> = all
        .iter()
        .filter(|r| r.trial.kind == SpatialStudyKind::Tuning && r.trial.config.qp.mu == CONTROLLER_MU)
        .filter(|r| r.trial.config.qp.friction_recovery == FRICTION_RECOVERY)
        .cloned()
        .collect();
    let records = &chosen[..];
    let holdable = records.iter().filter(|r| r.holdable).count();
    let succeeded = records.iter().filter(|r| r.holdable && r.succeeded()).count();
    let rows: Vec<_> = records
        .iter()
        .map(|r| {
            let c = &r.trial.config;
            context! {
                name => &r.trial.name,
                goal => format!("{:?}", c.q_goal_rad),
                stiffness => format!("{}", c.world.effector.stiffness_n_per_m),
                mass => format!("{:.2}", 1.0 + r.trial.mass_error),
                holdable => if r.holdable { "yes" } else { "no" },
                ending => ending(r),
                measured => measured(&r.summary),
            }
        })
        .collect();
    let mut md = render(
        "spatial/tuning.md",
        context! {
            path => path.display().to_string(),
            all_trials => all.len(),
            build => limb_sim3d::fingerprint::FINGERPRINT,
            mu => format!("{CONTROLLER_MU}"),
            recovery => format!("{FRICTION_RECOVERY}"),
            trials => records.len(),
            holdable => holdable,
            succeeded => succeeded,
            percent => Headline::percent(succeeded, holdable),
            harmed => records.iter().filter(|r| !harm(r).is_empty()).count(),
            rows => rows,
        },
    )?;
    md += &extremes_section(records)?;
    // The sensing section reads the trials at the observer gain the
    // realistic-sensing trials run with; the gain's section reads each
    // candidate's.
    let mujoco_at_gain = mujoco.map(|(m, _)| tuning::at_gain(m, ANGLE_FILTER_GAIN));
    md += &sensing_section(
        &tuning::at_gain(all, ANGLE_FILTER_GAIN),
        mujoco_at_gain.as_deref(),
        "Every trial of the tuning set at the controller's friction coefficient",
    )?;
    md += &gain_section(all, mujoco.map(|(m, _)| m))?;
    md += &recovery_section(all, mujoco.map(|(m, _)| m))?;
    md += &friction_section(all, mujoco)?;
    Ok(md)
}

/// The worlds whose tuning records are there, by name: Rapier's, and
/// MuJoCo's when given.
fn worlds_of<'a>(
    all: &'a [SpatialRecord],
    mujoco: Option<&'a [SpatialRecord]>,
) -> Vec<(&'static str, &'a [SpatialRecord])> {
    [("Rapier 3D", Some(all)), ("MuJoCo", mujoco)]
        .into_iter()
        .filter_map(|(n, r)| r.map(|r| (n, r)))
        .collect()
}

/// The pads' friction coefficients the worlds' records ran with, each once.
fn pad_frictions(worlds: &[(&str, &[SpatialRecord])]) -> Vec<f64> {
    let mut v: Vec<f64> =
        worlds.iter().flat_map(|(_, rs)| rs.iter().map(|r| r.trial.config.world.effector.friction)).collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

/// Each world's trials harmed at every candidate alike
/// (`limb_sim3d::candidates`, `sweeps` in the worlds' order), which its
/// rule leaves out of the rows' harm, as "world: a, b; world: c" (empty
/// when there are none).
fn alike<R>(worlds: &[(&str, &[SpatialRecord])], sweeps: &[Sweep<R>]) -> String {
    let parts: Vec<String> = worlds
        .iter()
        .zip(sweeps)
        .filter(|(_, s)| !s.harmed_alike.is_empty())
        .map(|((w, _), s)| format!("{w}: {}", s.harmed_alike.join(", ")))
        .collect();
    parts.join("; ")
}

/// What the friction and recovery rules' sections say of their choice:
/// the pads' friction and the safety factor the rule reads, the trials
/// harmed alike, whether the pads' friction is mixed (the rule then not
/// applied), the rule's `chosen` candidate and whether it is the
/// code's `constant`.
fn rule_choice<R>(
    worlds: &[(&str, &[SpatialRecord])],
    sweeps: &[Sweep<R>],
    pads: &[f64],
    chosen: Option<f64>,
    constant: f64,
) -> minijinja::Value {
    context! {
        pads => listed(pads.iter().copied()),
        safety_factor => format!("{FRICTION_SAFETY_FACTOR}"),
        alike => alike(worlds, sweeps),
        mixed => pads.len() != 1,
        chosen => chosen.map(|c| format!("{c}")),
        same => chosen == Some(constant),
        constant => format!("{constant}"),
    }
}

/// A measured lean as the rules' tables write it.
fn lean_cell(lean: Option<f64>) -> String {
    lean.map_or("-".to_string(), |l| format!("{l:.3}"))
}

/// How the angle observer's gain is chosen: each candidate's counts in
/// each world, and the rule's choice, from the records (nothing when no
/// trial ran with the observer).
fn gain_section(all: &[SpatialRecord], mujoco: Option<&[SpatialRecord]>) -> Result<String, ReportError> {
    let worlds = worlds_of(all, mujoco);
    let sweeps: Vec<Sweep<tuning::GainRow>> = worlds.iter().map(|(_, r)| tuning::gain_rows(r)).collect();
    if sweeps.iter().all(|w| w.rows.iter().all(|r| r.counts.trials == 0)) {
        return Ok(String::new());
    }
    let rows: Vec<_> = worlds
        .iter()
        .zip(&sweeps)
        .flat_map(|((name, _), w)| {
            w.rows.iter().filter(|r| r.counts.trials > 0).map(move |r| {
                context! { world => name, gain => gain_name(r.gain), c => &r.counts }
            })
        })
        .collect();
    let views: Vec<&[tuning::GainRow]> = sweeps.iter().map(|w| &w.rows[..]).collect();
    render(
        "spatial/gain.md",
        context! {
            candidates => tuning::ANGLE_FILTER_CANDIDATES.iter().map(|g| gain_name(*g)).collect::<Vec<_>>().join(", "),
            rows => rows,
            alike => alike(&worlds, &sweeps),
            chosen => tuning::choose_angle_filter(&views).map(gain_name),
            constant => gain_name(ANGLE_FILTER_GAIN),
        },
    )
}

/// How the controller's friction recovery is chosen
/// (`limb_sim3d::recovery`): each candidate's counts in each world, and the
/// rule's choice, from the records (nothing when no trial ran a candidate).
fn recovery_section(all: &[SpatialRecord], mujoco: Option<&[SpatialRecord]>) -> Result<String, ReportError> {
    let worlds = worlds_of(all, mujoco);
    let sweeps: Vec<Sweep<recovery::RecoveryRow>> =
        worlds.iter().map(|(_, r)| recovery::recovery_rows(r)).collect();
    if sweeps.iter().all(|w| w.rows.iter().all(|r| r.trials == 0)) {
        return Ok(String::new());
    }
    let pads = pad_frictions(&worlds);
    let friction = pads.first().copied().unwrap_or(f64::NAN);
    let rows: Vec<_> = worlds
        .iter()
        .zip(&sweeps)
        .flat_map(|((name, _), w)| {
            w.rows.iter().filter(|r| r.trials > 0).map(move |r| {
                context! {
                    world => name,
                    recovery => format!("{}", r.recovery),
                    trials => r.trials,
                    succeeded => r.succeeded,
                    sensing_succeeded => r.sensing.succeeded,
                    sensing_trials => r.sensing.trials,
                    harmed => r.harmed,
                    sensing_harmed => r.sensing.harmed,
                    lean => lean_cell(r.lean),
                    admitted => if r.admitted(friction) { "yes" } else { "no" },
                }
            })
        })
        .collect();
    let views: Vec<&[recovery::RecoveryRow]> = sweeps.iter().map(|w| &w.rows[..]).collect();
    let chosen = recovery::choose_recovery(&views, friction);
    render(
        "spatial/recovery.md",
        context! {
            candidates => recovery::RECOVERY_CANDIDATES.iter().map(|r| format!("{r}")).collect::<Vec<_>>().join(", "),
            rows => rows,
            ..rule_choice(&worlds, &sweeps, &pads, chosen, FRICTION_RECOVERY)
        },
    )
}

/// The friction rule's input and choice (`limb_sim3d::friction`): each
/// candidate's outcome on the tuning set, and the candidate the rule takes.
fn friction_section(
    all: &[SpatialRecord],
    mujoco: Option<(&[SpatialRecord], &std::path::Path)>,
) -> Result<String, ReportError> {
    let worlds = worlds_of(all, mujoco.map(|(m, _)| m));
    let sweeps: Vec<Sweep<friction::MuRow>> = worlds.iter().map(|(_, r)| friction::mu_rows(r)).collect();
    let pads = pad_frictions(&worlds);
    let friction = pads.first().copied().unwrap_or(f64::NAN);
    let rows: Vec<_> = worlds
        .iter()
        .zip(&sweeps)
        .flat_map(|((name, _), w)| {
            w.rows.iter().map(move |r| {
                context! {
                    world => name,
                    mu => format!("{}", r.mu),
                    trials => r.trials,
                    succeeded => r.succeeded,
                    harmed => r.harmed,
                    lean => lean_cell(r.lean),
                    admitted => if r.admitted(friction) { "yes" } else { "no" },
                }
            })
        })
        .collect();
    let views: Vec<&[friction::MuRow]> = sweeps.iter().map(|w| &w.rows[..]).collect();
    let chosen = friction::choose_mu_across(&views, friction);
    render(
        "spatial/friction.md",
        context! {
            candidates => MU_CANDIDATES.iter().map(|m| format!("{m}")).collect::<Vec<_>>().join(", "),
            mujoco => mujoco.map(|(m, p)| context! { trials => m.len(), path => p.display().to_string() }),
            rows => rows,
            ..rule_choice(&worlds, &sweeps, &pads, chosen, CONTROLLER_MU)
        },
    )
}

/// One check's row of the extremes' table: its limit's cell, and its
/// extreme reading over the succeeded trials and over all.
fn extremes_row(
    limit: String,
    ok: &[&SpatialRecord],
    all: &[&SpatialRecord],
    read: fn(&limb_sim3d::SpatialTrialSummary) -> Option<f64>,
    largest: bool,
) -> minijinja::Value {
    let extreme = |rs: &[&SpatialRecord]| {
        rs.iter()
            .filter_map(|r| read(&r.summary))
            .fold(None, |a: Option<f64>, v| Some(a.map_or(v, |a| if largest { a.max(v) } else { a.min(v) })))
    };
    context! { limit => limit, succeeded => cell(extreme(ok)), all => cell(extreme(all)) }
}

/// A reading or limit to three decimals, or "-" for none.
fn cell(v: Option<f64>) -> String {
    v.map_or("-".to_string(), |v| format!("{v:.3}"))
}

/// Each check's extreme reading over the tuning set's succeeded trials and
/// over all of them, beside its limit (the default `SafetyParams`): how
/// far a healthy lift stays from each limit, the input of a rule that sets
/// one from healthy lifts.
fn extremes_section(records: &[SpatialRecord]) -> Result<String, ReportError> {
    let p = limb_mpc::SafetyParams::default();
    let ok: Vec<&SpatialRecord> = records.iter().filter(|r| r.succeeded()).collect();
    let all: Vec<&SpatialRecord> = records.iter().collect();
    let row = |limit, read, largest| extremes_row(limit, &ok, &all, read, largest);
    render(
        "spatial/extremes.md",
        context! {
            succeeded => ok.len(),
            trials => all.len(),
            mismatch => row(cell(p.max_mismatch_rad), |s| s.extremes.mismatch_rad, true),
            drift => row(format!("{:.3}", p.max_slip_m), |s| Some(s.extremes.slip_m), true),
            force_rate => row(format!("{:.0}", p.max_force_rate_n_per_s), |s| Some(s.extremes.force_rate_n_per_s), true),
            friction => row(
                p.friction_tolerance.map_or("off".to_string(), |t| format!("mu + {t}")),
                |s| Some(s.extremes.friction_ratio),
                true,
            ),
            moment => row("1".into(), |s| s.extremes.external_moment_ratio, true),
            stability => row(cell(p.min_measured_stability_nm_per_rad), |s| s.extremes.stability_nm_per_rad, false),
        },
    )
}
