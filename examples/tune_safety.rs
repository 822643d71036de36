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
//! (and one step above; their records go to `--records`, so a run that is
//! stopped resumes), and of the MuJoCo tuning set's enforcing records
//! (`out/worlds/mujoco-tuning-enforced`). The paper's trials and the
//! reporting population are in none. The work is `limb_sim::tuning`'s; this
//! front end runs it and writes the page.
//!
//! `cargo run --release --example tune_safety [-- --threads 2]`

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::Parser;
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
    /// Where the enforcing runs keep their records (a folder per set and
    /// limit), so that a stopped run resumes.
    #[arg(long, default_value = "out/tuning")]
    records: PathBuf,
    /// The cross-world records (`examples/python/cross_world.py`): their
    /// `mujoco-tuning` and `mujoco-tuning-enforced` folders are read.
    #[arg(long, default_value = "out/worlds")]
    worlds: PathBuf,
    /// The page written.
    #[arg(long, default_value = "docs/safety_tuning.md")]
    doc: PathBuf,
    /// Worker threads of the enforcing runs (default: all cores).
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

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let threads = args.threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let set_trials = trials_of(TUNING_SET)?;
    let pop_trials = trials_of(TUNING_POPULATION)?;
    let set = tuning::measure(&set_trials, &|_| {}, Counted::Succeeded);
    let pop = tuning::measure(&pop_trials, &|_| {}, Counted::SucceededWithoutHarm);
    let mujoco = mujoco_tuning(&args.worlds)?;
    let d = SafetyParams::default();
    let num = |v: Option<f64>| v.unwrap_or(f64::NAN);
    let mut md = String::new();
    md.push_str("# Tuning the supervisor's limits\n\n");
    md.push_str(&format!(
        "Computed by build `{}` (`limb_sim::study::FINGERPRINT`: the version and a hash of the sources that \
         define a trial).\n\n",
        limb_sim::study::FINGERPRINT
    ));
    md.push_str(
        "Regenerated by `cargo run --release --example tune_safety`, with every check measuring and none ",
    );
    md.push_str(
        "tripping, on two tuning sets run here (neither is reported): `examples/studies/tuning.toml` (the default ",
    );
    md.push_str(
        "ragdoll, goals between the paper's grid points, three stiffnesses, model mass and length +/-15%, ",
    );
    md.push_str(
        "one factor at a time; its successful trials count) and `examples/studies/population_tuning.toml` ",
    );
    md.push_str("(the tuning population, seed 1: drawn bodies, a caregiver's model, realistic sensing; its ");
    md.push_str(
        "successful trials that were also free of harm count: slip under 1.5 cm, no normal force above ",
    );
    md.push_str(
        "f_discomfort); and, from its records, the same tuning set in MuJoCo with each trial's contact physics \
         drawn (below). They are what a limit must not stop.\n\n",
    );
    writeln!(
        md,
        "Tuning set: {} trials, {} succeeded. Tuning population: {} trials, {} counted.\n",
        set.trials, set.succeeded, pop.trials, pop.succeeded
    )?;
    md.push_str(
        "| reading (every tick of the counted trials) | tuning set | tuning population | default limit |\n",
    );
    md.push_str("| --- | --- | --- | --- |\n");
    let rows: [(&str, f64, f64, String); 9] = [
        (
            "largest mismatch statistic (rad)",
            set.mismatch_rad,
            pop.mismatch_rad,
            format!("{}", num(d.max_mismatch_rad)),
        ),
        (
            "largest external-moment change beyond its band (N m)",
            set.moment_nm,
            pop.moment_nm,
            format!("{}", num(d.max_external_moment_change_nm)),
        ),
        ("longest time without progress in a move (s)", set.stall_s, pop.stall_s, format!("{}", d.stall_s)),
        (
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
        (
            "largest normal force (N)",
            set.max_normal_n,
            pop.max_normal_n,
            format!("the controller's f_discomfort, {}", MpcParams::default().f_discomfort_n),
        ),
        (
            "largest normal-force rate (N/s)",
            set.rate_n_per_s,
            pop.rate_n_per_s,
            format!("{}", d.max_force_rate_n_per_s),
        ),
        (
            "smallest measured stability (N m/rad)",
            set.stability_nm_per_rad,
            pop.stability_nm_per_rad,
            format!("below {:?} for {} ticks", d.min_measured_stability_nm_per_rad, d.unstable_ticks),
        ),
        ("largest slip (m)", set.slip_m, pop.slip_m, format!("{}", d.max_slip_m)),
        (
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
    for (what, a, b, limit) in rows {
        writeln!(md, "| {what} | {a:.4} | {b:.4} | {limit} |")?;
    }
    writeln!(
        md,
        "| trials with a sensor event (these checks at their defaults) | {} | {} | |",
        set.sensor_events, pop.sensor_events
    )?;
    // The measured limits' rule over every tuning set, against the defaults.
    let (mj_mismatch, mj_stall) = mujoco.as_ref().map_or((0.0, 0.0), |m| (m.0, m.1));
    match &mujoco {
        Some((mismatch, stall, n, world)) => writeln!(
            md,
            "\nMuJoCo tuning set (`out/worlds/mujoco-tuning`, world `{world}`: `tuning.toml` with each trial's contact \
             physics drawn, written by `python examples/python/cross_world.py`): {n} successful trials, largest \
             mismatch statistic {mismatch:.4} rad, longest time without progress {stall:.4} s.",
        )?,
        None => md.push_str(
            "\nNo MuJoCo tuning records of this build (`python examples/python/cross_world.py` writes them): the rule \
             below spans the Rapier sets only.\n",
        ),
    }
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
    let criterion = limb_sim::trial::MAX_SLIP_M;
    let slip_rule = tuning::largest_inward_limit(
        criterion,
        (d.max_slip_m, at_all.slip_overshoot_m),
        (d.max_slip_m + step_m, above_all.slip_overshoot_m),
        step_m,
    );
    let chosen = [
        (
            "DEFAULT_MISMATCH_RAD",
            measured_limit(set.mismatch_rad.max(pop.mismatch_rad).max(mj_mismatch), 0.01),
            num(d.max_mismatch_rad),
        ),
        ("DEFAULT_STALL_S", measured_limit(set.stall_s.max(pop.stall_s).max(mj_stall), 1.0), d.stall_s),
        ("DEFAULT_SLIP_M", slip_rule, d.max_slip_m),
    ];
    writeln!(
        md,
        "\n## Chosen\n\nThe measured limits' rule (`limb_mpc::safety::MEASURED_LIMITS_RULE`: {}; to 0.01 rad and 1 s) \
         over the tuning set, the tuning population and the MuJoCo tuning set, against the default in the code \
         (`tests/tuning_docs.rs` fails when they differ). The slip limit is a harm limit, so the rule runs inward: \
         the largest limit, in steps of 1 mm, that plus twice the largest overshoot of its slip stops (how far the \
         true slip went past the limit while the supervisor held and lowered the limb) stays within the paper's \
         criterion ({criterion} m), over the tuning sets with the defaults enforcing; one step above the default \
         is run in Rapier only (a limit must hold in every world: one world's failure settles it).\n\n\
         | slip limit (m) | set | trials | slip stops | largest overshoot (m) |\n| --- | --- | --- | --- | --- |",
        limb_mpc::safety::MEASURED_LIMITS_RULE,
    )?;
    let mut slip_rows = vec![
        (d.max_slip_m, "Rapier tuning population".to_string(), outcome),
        (d.max_slip_m, "Rapier tuning set".to_string(), set_outcome),
    ];
    match &mj_enforced {
        Some((o, n, world)) => slip_rows.push((
            d.max_slip_m,
            format!("MuJoCo tuning set, contact physics drawn (world `{world}`, {n} records)"),
            *o,
        )),
        None => md.push_str(
            "\n(No MuJoCo records of the tuning set enforcing at this build's default slip limit: \
             `python examples/python/cross_world.py` writes them to `out/worlds/mujoco-tuning-enforced`; \
             the rule below spans Rapier only.)\n\n",
        ),
    }
    slip_rows.push((d.max_slip_m + step_m, "Rapier tuning population".to_string(), above));
    slip_rows.push((d.max_slip_m + step_m, "Rapier tuning set".to_string(), set_above));
    for (limit, set, o) in &slip_rows {
        writeln!(md, "| {limit:.3} | {set} | {} | {} | {:.4} |", o.trials, o.slip_stops, o.slip_overshoot_m)?;
    }
    md.push_str("\n| constant | the rule | default |\n| --- | --- | --- |\n");
    for (name, r, v) in chosen {
        writeln!(md, "| `{name}` | {r} | {v} |")?;
        if r != v {
            eprintln!("{name}: the rule gives {r}, the default is {v}");
        }
    }
    writeln!(
        md,
        "\nSet by a principle, not measured (its doc says which): `DEFAULT_EXTERNAL_MOMENT_NM` {} N m (`f_break` \
         at a segment's length, beyond the derived band; the table's external-moment row is what the healthy lifts \
         needed beyond that band).",
        num(d.max_external_moment_change_nm)
    )?;
    writeln!(
        md,
        "\nOn the tuning population, reached of reachable goals with the defaults: {}/{}.",
        outcome.reached, outcome.reachable
    )?;
    std::fs::write(&args.doc, &md).map_err(|e| format!("{}: {e}", args.doc.display()))?;
    print!("{md}");
    Ok(())
}
