//! Measures what the supervisor's checks read in trials that succeed with the
//! checks measuring but not tripping, on the tuning set
//! (`examples/studies/tuning.toml`) and on the tuning population
//! (`examples/studies/population_tuning.toml`, its harm-free successes), and
//! writes `docs/safety_tuning.md`, with the MuJoCo tuning set's records
//! when `examples/python/cross_world.py` has written them for this build.
//! The defaults chosen by measurement (`DEFAULT_MISMATCH_RAD`,
//! `DEFAULT_STALL_S`) are the measured limits' rule over all three sets
//! (`limb_mpc::safety::MEASURED_LIMITS_RULE`). The harm limit
//! `DEFAULT_SLIP_M` is that rule turned inward, judged on the slip stops of
//! the Rapier tuning set and population run here with the defaults enforcing
//! (and one step above), and of the MuJoCo tuning set's enforcing records
//! (`out/worlds/mujoco-tuning-enforced`). The runs made here, measuring and
//! enforcing, keep their records under `--records`, so a run that is
//! stopped resumes. The paper's trials and the reporting population are in
//! none. The work is `limb_sim::tuning`'s; this front end runs it and
//! writes the page.
//!
//! `cargo run --release --example tune_safety [-- --threads 2]`

use std::path::{Path, PathBuf};

use clap::Parser;
use limb::report::tuning::controller::Chosen;
use limb::report::tuning::safety::{MujocoSet, Reading, SafetyTuning, SlipRun, TuningSet, safety_page};
use limb_mpc::safety::measured_limit;
use limb_mpc::{MpcParams, SafetyParams};
use limb_sim::study::{StudyFile, StudyTrial};
use limb_sim::tuning::{self, Counted, EnforcedOutcome};

/// The tuning population.
const TUNING_POPULATION: &str = "examples/studies/population_tuning.toml";
/// The tuning set.
const TUNING_SET: &str = "examples/studies/tuning.toml";

/// Measure the supervisor's readings on the tuning sets and write
/// docs/safety_tuning.md.
#[derive(Debug, Parser)]
#[command(name = "tune_safety")]
struct Args {
    /// Where the measuring and the enforcing runs keep their records (a
    /// folder per set and limit), so that a stopped run resumes.
    #[arg(long, default_value = "out/tuning")]
    records: PathBuf,
    /// The cross-world records (`examples/python/cross_world.py`): their
    /// `mujoco-tuning` and `mujoco-tuning-enforced` folders are read.
    #[arg(long, default_value = "out/worlds")]
    worlds: PathBuf,
    /// The page written.
    #[arg(long, default_value = "docs/safety_tuning.md")]
    doc: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
}

fn trials_of(path: &str) -> Result<Vec<StudyTrial>, Box<dyn std::error::Error>> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    Ok(StudyFile::from_toml(&text).map_err(|e| format!("{path}: {e}"))?.trials())
}

/// The largest mismatch statistic and the longest stall of the MuJoCo
/// tuning set's successful trials, how many counted and the world's
/// fingerprint.
type MujocoTuning = (f64, f64, usize, String);

/// The MuJoCo tuning set's readings ([`MujocoTuning`]) from its records
/// (`examples/python/cross_world.py` writes them), this build's only;
/// `None` when the folder has no records.
fn mujoco_tuning(worlds: &Path) -> Result<Option<MujocoTuning>, Box<dyn std::error::Error>> {
    let jsonl = worlds.join("mujoco-tuning/trials.jsonl");
    if !jsonl.exists() {
        return Ok(None);
    }
    let (records, world) = limb_sim::study::records_of_this_build(&jsonl)?;
    let ok: Vec<&limb_sim::TrialSummary> =
        records.iter().filter_map(|r| r.summary.as_ref().ok()).filter(|s| s.success).collect();
    if ok.is_empty() {
        return Ok(None);
    }
    let most =
        |f: fn(&limb_sim::TrialSummary) -> Option<f64>| ok.iter().filter_map(|s| f(s)).fold(0.0, f64::max);
    Ok(Some((most(|s| s.largest_mismatch_rad), most(|s| s.longest_stall_s), ok.len(), world)))
}

/// The MuJoCo tuning set's outcome with the defaults enforcing, how many
/// records and the world's fingerprint.
type MujocoEnforced = (EnforcedOutcome, usize, String);

/// The MuJoCo tuning set run with the defaults enforcing, from its records
/// (`examples/python/cross_world.py` writes them), this build's only: its
/// outcome, how many records and the world's fingerprint; `None` when the
/// folder has none. Records run with a slip limit other than `max_slip_m`
/// (the default's) are refused: they judge another limit.
fn mujoco_enforced(
    worlds: &Path,
    max_slip_m: f64,
) -> Result<Option<MujocoEnforced>, Box<dyn std::error::Error>> {
    let jsonl = worlds.join("mujoco-tuning-enforced/trials.jsonl");
    if !jsonl.exists() {
        return Ok(None);
    }
    let (records, world) = limb_sim::study::records_of_this_build(&jsonl)?;
    let mut out = EnforcedOutcome::default();
    for r in &records {
        let ran = r.trial.config.safety.max_slip_m;
        if ran != max_slip_m {
            return Err(format!(
                "{}: trial {} ran with slip limit {ran} m, the default is {max_slip_m} m: run \
                 `python examples/python/cross_world.py --only mujoco-tuning-enforced` again",
                jsonl.display(),
                r.trial.id
            )
            .into());
        }
        if let Ok(s) = &r.summary {
            out.add_summary(s, max_slip_m);
        }
    }
    Ok((!records.is_empty()).then_some((out, records.len(), world)))
}

fn main() -> std::process::ExitCode {
    limb_cli::exit_code(run().map(|()| true))
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let threads = args.threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let set_trials = trials_of(TUNING_SET)?;
    let pop_trials = trials_of(TUNING_POPULATION)?;
    let measured = |trials: &[StudyTrial], folder: &str, counted: Counted| {
        let jsonl = args.records.join(folder).join("trials.jsonl");
        tuning::measure(trials, &|_| {}, counted, &jsonl, threads, |_| {})
    };
    let set = measured(&set_trials, "set-measuring", Counted::Succeeded)?;
    let pop = measured(&pop_trials, "population-measuring", Counted::SucceededWithoutHarm)?;
    let mujoco = mujoco_tuning(&args.worlds)?;
    let d = SafetyParams::default();
    let num = |v: Option<f64>| v.unwrap_or(f64::NAN);
    let reading = |what: &str, a: f64, b: f64, limit: String| Reading {
        what: what.to_string(),
        set: format!("{a:.4}"),
        population: format!("{b:.4}"),
        limit,
    };
    let readings = vec![
        reading(
            "largest mismatch statistic (rad)",
            set.mismatch_rad,
            pop.mismatch_rad,
            format!("{}", num(d.max_mismatch_rad)),
        ),
        reading(
            "largest external-moment change beyond its band (N m)",
            set.moment_nm,
            pop.moment_nm,
            format!("{}", num(d.max_external_moment_change_nm)),
        ),
        reading(
            "longest time without progress in a move (s)",
            set.stall_s,
            pop.stall_s,
            format!("{}", d.stall_s),
        ),
        reading(
            "smallest normal force (N)",
            set.min_normal_n,
            pop.min_normal_n,
            format!(
                "below {} less the sensing's band (`checks::contact::lost_below_n`) for at least {} ticks \
                 (`lost_ticks`: {} at the default sensing)",
                d.contact_min_normal_n,
                d.contact_lost_ticks,
                limb_mpc::safety::checks::contact::lost_ticks(&d)
            ),
        ),
        reading(
            "largest normal force (N)",
            set.max_normal_n,
            pop.max_normal_n,
            format!("the controller's f_discomfort, {}", MpcParams::default().f_discomfort_n),
        ),
        reading(
            "largest normal-force rate (N/s)",
            set.rate_n_per_s,
            pop.rate_n_per_s,
            format!("{}", d.max_force_rate_n_per_s),
        ),
        reading(
            "smallest measured stability (N m/rad)",
            set.stability_nm_per_rad,
            pop.stability_nm_per_rad,
            format!("below {:?} for {} ticks", d.min_measured_stability_nm_per_rad, d.unstable_ticks),
        ),
        reading("largest slip (m)", set.slip_m, pop.slip_m, format!("{}", d.max_slip_m)),
        reading(
            "largest tangential-to-normal force ratio",
            set.friction_ratio,
            pop.friction_ratio,
            format!(
                "{} (the controller's mu is {})",
                d.friction_tolerance.map_or("off".to_string(), |t| format!("mu + {t}")),
                MpcParams::default().mu
            ),
        ),
    ];
    // The measured limits' rule over every tuning set, against the defaults.
    let (mj_mismatch, mj_stall) = mujoco.as_ref().map_or((0.0, 0.0), |m| (m.0, m.1));
    // The slip limit is a harm limit: the rule turned inward, from the slip
    // stops of the tuning sets with the defaults enforcing (the Rapier
    // tuning set and population, the MuJoCo tuning set from its records),
    // and, in Rapier, with the limit one step higher: a limit must hold in
    // every world, so one world's failure one step up settles the rule.
    let step_m = 0.001;
    let above_params = SafetyParams { max_slip_m: d.max_slip_m + step_m, ..d.clone() };
    let enforced = |trials: &[StudyTrial], folder: &str, safety: &SafetyParams| {
        let jsonl = args.records.join(folder).join("trials.jsonl");
        tuning::enforced(trials, safety, &jsonl, threads, |_| {})
    };
    let outcome = enforced(&pop_trials, "population-enforced", &d)?;
    let above = enforced(&pop_trials, "population-enforced-slip-above", &above_params)?;
    let set_outcome = enforced(&set_trials, "set-enforced", &d)?;
    let set_above = enforced(&set_trials, "set-enforced-slip-above", &above_params)?;
    let mj_enforced = mujoco_enforced(&args.worlds, d.max_slip_m)?;
    let at_all = [Some(&set_outcome), mj_enforced.as_ref().map(|m| &m.0)]
        .into_iter()
        .flatten()
        .fold(outcome, |a, b| a.and(b));
    let above_all = above.and(&set_above);
    let slip_rule = tuning::largest_inward_limit(
        limb_sim::trial::MAX_SLIP_M,
        (d.max_slip_m, at_all.slip_overshoot_m),
        (d.max_slip_m + step_m, above_all.slip_overshoot_m),
        step_m,
    );
    let chosen: Vec<Chosen> = [
        (
            "DEFAULT_MISMATCH_RAD",
            measured_limit(set.mismatch_rad.max(pop.mismatch_rad).max(mj_mismatch), 0.01),
            num(d.max_mismatch_rad),
        ),
        ("DEFAULT_STALL_S", measured_limit(set.stall_s.max(pop.stall_s).max(mj_stall), 1.0), d.stall_s),
        ("DEFAULT_SLIP_M", slip_rule, d.max_slip_m),
    ]
    .into_iter()
    .map(|(name, rule, default)| {
        if rule != default {
            eprintln!("{name}: the rule gives {rule}, the default is {default}");
        }
        Chosen { name: name.to_string(), rule: rule.to_string(), default: default.to_string() }
    })
    .collect();
    let run = |limit: f64, set: String, o: &EnforcedOutcome| SlipRun {
        limit: format!("{limit:.3}"),
        set,
        trials: o.trials,
        stops: o.slip_stops,
        overshoot: format!("{:.4}", o.slip_overshoot_m),
    };
    let mut slip = vec![
        run(d.max_slip_m, "Rapier tuning population".into(), &outcome),
        run(d.max_slip_m, "Rapier tuning set".into(), &set_outcome),
    ];
    if let Some((o, n, world)) = &mj_enforced {
        slip.push(run(
            d.max_slip_m,
            format!("MuJoCo tuning set, contact physics drawn (world `{world}`, {n} records)"),
            o,
        ));
    }
    slip.push(run(d.max_slip_m + step_m, "Rapier tuning population".into(), &above));
    slip.push(run(d.max_slip_m + step_m, "Rapier tuning set".into(), &set_above));
    let page = safety_page(
        &SafetyTuning {
            set: TuningSet { trials: set.trials, counted: set.succeeded, sensor_events: set.sensor_events },
            population: TuningSet {
                trials: pop.trials,
                counted: pop.succeeded,
                sensor_events: pop.sensor_events,
            },
            readings,
            mujoco: mujoco.map(|(mismatch, stall, n, world)| MujocoSet {
                world,
                trials: n,
                mismatch: format!("{mismatch:.4}"),
                stall: format!("{stall:.4}"),
            }),
            slip,
            mujoco_enforced: mj_enforced.is_some(),
            slip_step_mm: (1000.0 * step_m).to_string(),
            chosen,
            moment_default: num(d.max_external_moment_change_nm).to_string(),
            reached: outcome.reached,
            reachable: outcome.reachable,
        },
        limb_sim::study::FINGERPRINT,
    )?;
    std::fs::write(&args.doc, &page).map_err(|e| format!("{}: {e}", args.doc.display()))?;
    print!("{page}");
    Ok(())
}
