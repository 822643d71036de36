//! The paper's evaluation: the Fig. 4 goal study (25 goals), the Table I
//! robustness study (Goals 1 and 2, nine trials each), the fault study and
//! the platform-height sweep, for either preset, in parallel and resumable,
//! with a report generated from the records.
//!
//! `cargo run --release --example evaluate -- --study all --preset paper --report`
//! `cargo run --release --example evaluate -- --study all --preset recommended --report`

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Parser, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use limb::mpc::Preset;
use limb::report::planar::{self, LIMB_STUDIES, Sources};
use limb::sim::study::{
    FINGERPRINT, MAX_THREADS, RunEvent, StudyFile, StudyTrial, read_records, run_missing,
};
use limb_cli::{by_name, say};

mod records;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Which {
    Goals,
    Robustness,
    /// Table I's design at +/-30% model error (examples/studies/robustness30.toml).
    Robustness30,
    /// The fault study of the supervisor (examples/studies/faults.toml).
    Faults,
    /// The goal study at five platform heights (examples/studies/platform.toml).
    Platform,
    /// The population of bodies, identification off and on
    /// (examples/studies/population.toml, population_id.toml; not in `all`).
    Population,
    /// The arm's and leg3's goal and robustness studies
    /// (examples/studies/arm_*.toml, leg3_*.toml).
    Limbs,
    /// Goals, robustness, robustness30, faults, platform and the other
    /// limbs' studies.
    All,
}

/// Run the paper's evaluation in the simulator.
#[derive(Debug, Parser)]
#[command(name = "evaluate", version)]
struct Args {
    /// Which built-in study (examples/studies/*.toml) to run.
    #[arg(long, value_enum, default_value = "all")]
    study: Which,
    /// Run this study file instead (a copy of one in examples/studies/).
    #[arg(long)]
    study_file: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Output directory: trials.jsonl (appended per trial) and run.json.
    #[arg(long, default_value = "out/evaluate")]
    out: PathBuf,
    /// Regenerate the results page (`<docs>/results.md`), its plots and
    /// the README's headline table from the records.
    #[arg(long)]
    report: bool,
    /// The folder the results page and its plots are written to.
    #[arg(long, default_value = "docs")]
    docs: PathBuf,
    /// The README whose headline table (between its `results:begin` and
    /// `results:end` markers) the report refreshes; left alone when it is
    /// not there.
    #[arg(long, default_value = "README.md")]
    readme: PathBuf,
    /// Controller and follower preset of every trial (overrides the study
    /// files'): `paper` or `recommended`. Records of both presets share the
    /// output folder; the report shows each preset that has records.
    #[arg(long, value_parser = by_name::<Preset>)]
    preset: Option<Preset>,
    /// The cross-world records (`examples/python/cross_world.py`) the
    /// report's "Worlds" section reads.
    #[arg(long, default_value = "out/worlds")]
    worlds: PathBuf,
    /// The 3D studies' records (`examples/study3d`) the report's "Three
    /// dimensions" section reads.
    #[arg(long, default_value = "out/study3d/records.jsonl")]
    study3d: PathBuf,
    /// Run every trial with the supervisor observing only
    /// (`safety.enforce = false`: the controller's own steps, events
    /// recorded, none acted on): the reference for the supervised runs'
    /// stops. Use another `--out` (the report refuses a folder that mixes
    /// both).
    #[arg(long)]
    unsupervised: bool,
    /// The population studies run `--unsupervised` (`--study population
    /// --unsupervised --out <this>`) that the report's population section
    /// reads for its needless stops.
    #[arg(long, default_value = "out/population-unsupervised")]
    unsupervised_population: PathBuf,
    /// Run every trial with exact sensing (the sensor errors a population
    /// study draws removed: no noise, bias or latency): the reference for
    /// which stops the sensing changes. Use another `--out`.
    #[arg(long)]
    exact_sensing: bool,
    /// The population studies run `--exact-sensing` (`--study population
    /// --exact-sensing --out <this>`) that the report's population section
    /// reads.
    #[arg(long, default_value = "out/population-exact")]
    exact_population: PathBuf,
}

fn main() -> std::process::ExitCode {
    limb_cli::exit_code(run().map(|()| true))
}

/// The study files of `--study all`, in report order.
const ALL: [&str; 5] = ["goals.toml", "robustness.toml", "robustness30.toml", "faults.toml", "platform.toml"];

/// The other limbs' study files (`limb_report::planar::LIMB_STUDIES`).
fn limb_files() -> Vec<PathBuf> {
    LIMB_STUDIES.iter().flat_map(|(_, s)| s).map(|s| studies_dir().join(format!("{s}.toml"))).collect()
}

fn studies_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/studies")
}

fn load(path: &Path, preset: Option<Preset>) -> Result<StudyFile, Box<dyn std::error::Error>> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(StudyFile::from_toml_with_preset(&text, preset).map_err(|e| format!("{}: {e}", path.display()))?)
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let files: Vec<PathBuf> = match (&args.study_file, args.study) {
        (Some(f), _) => vec![f.clone()],
        (None, Which::Goals) => vec![studies_dir().join("goals.toml")],
        (None, Which::Robustness) => vec![studies_dir().join("robustness.toml")],
        (None, Which::Robustness30) => vec![studies_dir().join("robustness30.toml")],
        (None, Which::Faults) => vec![studies_dir().join("faults.toml")],
        (None, Which::Platform) => vec![studies_dir().join("platform.toml")],
        (None, Which::Population) => {
            vec![studies_dir().join("population.toml"), studies_dir().join("population_id.toml")]
        }
        (None, Which::Limbs) => limb_files(),
        (None, Which::All) => ALL.iter().map(|f| studies_dir().join(f)).chain(limb_files()).collect(),
    };
    let mut trials: Vec<StudyTrial> = Vec::new();
    for f in &files {
        trials.extend(load(f, args.preset)?.trials());
    }
    if args.unsupervised {
        if args.report {
            return Err("--unsupervised runs a reference, not the reported studies: no --report".into());
        }
        for t in &mut trials {
            t.config.safety.enforce = false;
        }
    }
    if args.exact_sensing {
        if args.report {
            return Err("--exact-sensing runs a reference, not the reported studies: no --report".into());
        }
        for t in &mut trials {
            let f = &mut t.config.faults;
            f.force_bias_n = None;
            f.angle_bias_rad.iter_mut().for_each(|b| *b = 0.0);
            f.force_noise_n = [0.0; 2];
            f.angle_noise_rad = 0.0;
            f.contact_noise_m = 0.0;
            f.latency_ticks = 0;
        }
    }
    let threads = args.threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if !(1..=MAX_THREADS).contains(&threads) {
        return Err(format!("--threads must be 1 to {MAX_THREADS}, got {threads}").into());
    }
    std::fs::create_dir_all(&args.out).map_err(|e| format!("--out {}: {e}", args.out.display()))?;
    let jsonl = args.out.join("trials.jsonl");
    std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&jsonl)
        .map_err(|e| format!("--out {}: cannot write {}: {e}", args.out.display(), jsonl.display()))?;
    let before = read_records(&jsonl)?.len();
    let bar = ProgressBar::new(trials.len() as u64);
    bar.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} trials {elapsed_precise} {msg}")?);
    let done_already: std::collections::HashSet<String> =
        read_records(&jsonl)?.into_iter().filter(|r| r.is_current("")).map(|r| r.key).collect();
    let keys = trials.iter().map(StudyTrial::key).collect::<Result<Vec<_>, _>>()?;
    bar.set_position(keys.iter().filter(|k| done_already.contains(*k)).count() as u64);
    let start = Instant::now();
    let ran = run_missing(&trials, &jsonl, threads, |e| match e {
        RunEvent::Done(r) => {
            bar.inc(1);
            bar.set_message(format!(
                "{} {}",
                r.trial.id,
                if r.summary.as_ref().is_ok_and(|s| s.success) { "ok" } else { "FAILED" }
            ));
        }
        RunEvent::SetAside { line, reason } => bar.println(format!(
            "{}: line {line} is not a record ({reason}); set aside, its trial runs again",
            jsonl.display()
        )),
    })?;
    bar.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();
    say!(
        "{} trials: {} were already in {} ({} records before), {} run now in {:.1} s on {} threads",
        trials.len(),
        trials.len() - ran.len(),
        jsonl.display(),
        before,
        ran.len(),
        wall,
        threads
    );
    if ran.len() == trials.len() {
        // The wall time of a whole run of one preset, for the report.
        let presets: std::collections::BTreeSet<&str> = trials.iter().map(|t| t.preset.name()).collect();
        let name = presets.into_iter().collect::<Vec<_>>().join("+");
        let studies: std::collections::BTreeSet<&str> = trials.iter().map(|t| t.study.as_str()).collect();
        let studies = studies.into_iter().collect::<Vec<_>>().join("+");
        let run = serde_json::json!({
            "trials": ran.len(), "wall_s": wall, "threads": threads, "presets": name, "studies": studies
        });
        // `run-<preset>.json` for the whole evaluation (`--study all`),
        // `run-<preset>-<studies>.json` for any other selection.
        let file = match (&args.study_file, args.study) {
            (None, Which::All) => format!("run-{name}.json"),
            _ => format!("run-{name}-{studies}.json"),
        };
        std::fs::write(args.out.join(file), serde_json::to_string_pretty(&run)?)?;
    }
    // Only the records of the trials as the study files define them now
    // (a record whose configuration has since changed is stale: its key is
    // not a current trial's), in the studies' own order and by preset (the
    // file's order is the order the threads finished in), so that the
    // report does not change with scheduling.
    let mut every = Vec::new();
    let population = ["population.toml", "population_id.toml"];
    let known: Vec<PathBuf> =
        ALL.iter().chain(&population).map(|f| studies_dir().join(f)).chain(limb_files()).collect();
    for f in &known {
        for p in Preset::ALL {
            every.extend(load(f, Some(p))?.trials());
        }
    }
    every.extend(trials.iter().cloned());
    let reported = planar::records::reported(read_records(&jsonl)?, &every)?;
    if reported.stale > 0 {
        say!(
            "{} records in {} are of trials no study file defines now: left out",
            reported.stale,
            jsonl.display()
        );
    }
    if let Some(first) = reported.other_build_only.first() {
        let what = format!(
            "{} trials in {} have records of another build only (e.g. {}/{} of {:?}; this build is {FINGERPRINT})",
            reported.other_build_only.len(),
            jsonl.display(),
            first.trial.study,
            first.trial.id,
            first.fingerprint
        );
        if args.report {
            return Err(format!("{what}: run their studies again (`--study all`) before --report").into());
        }
        say!("{what}: left out");
    }
    let records = reported.records;
    records::print_summary(&records);
    if args.report {
        let sources = Sources {
            runs: &args.out,
            worlds: &args.worlds,
            study3d: &args.study3d,
            unsupervised_population: &args.unsupervised_population,
            exact_population: &args.exact_population,
        };
        let page = planar::results_page(&records, &sources, &args.docs)?;
        let path = args.docs.join("results.md");
        std::fs::write(&path, page).map_err(|e| format!("{}: {e}", path.display()))?;
        say!("wrote {} and its plots", path.display());
        if args.readme.exists() && planar::refresh_headline(&args.readme, &records)? {
            say!("refreshed the headline table of {}", args.readme.display());
        }
    }
    Ok(())
}
