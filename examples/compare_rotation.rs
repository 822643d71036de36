//! The effectors' rotation, passive (against the damper) or servoed to keep
//! the face on the link (the paper's "rotate to maintain contact"), measured
//! on the whole evaluation (goal and robustness studies, both presets).
//! Each world is measured twice: with the supervisor's default limits, and
//! with the limits re-derived on the tuning set in that world by the rule of
//! `tune_safety` (what the limits would be were that world the default).
//! Writes `docs/effector_rotation.md` (`--doc`); the default of
//! `EffectorConfig::rotation` follows it. The evaluation's trials run
//! through the study store (`limb_sim::tuning::summaries`, a folder per
//! limits, preset, rotation and study under `--records`), so a stopped run
//! resumes.
//!
//! `cargo run --release --example compare_rotation`

use std::path::PathBuf;

use clap::Parser;
use limb::report::tuning::rotation::{RotationComparison, Row, WorldLimits, rotation_page};
use limb_mpc::{Preset, SafetyParams};
use limb_sim::study::StudyFile;
use limb_sim::tuning::{self, Counted};
use limb_sim::{EFFECTOR_SERVO_RATE_PER_S, EffectorRotation};

/// Compare passive and servoed effector rotation on the whole evaluation
/// and write the page.
#[derive(Parser)]
#[command(name = "compare_rotation", version)]
struct Args {
    /// The page written.
    #[arg(long, default_value = "docs/effector_rotation.md")]
    doc: PathBuf,
    /// Where each world's, preset's and limits' trials keep their records
    /// (a folder each), so that a stopped run resumes.
    #[arg(long, default_value = "out/tuning/rotation")]
    records: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
}

fn main() -> std::process::ExitCode {
    limb_cli::exit_code(run().map(|()| true))
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let threads = args.threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
    pool.install(|| compare(&args, threads)).map_err(|e| e.to_string().into())
}

fn compare(args: &Args, threads: usize) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let modes = [
        ("passive", EffectorRotation::Passive),
        ("servo", EffectorRotation::Servo { rate_per_s: EFFECTOR_SERVO_RATE_PER_S }),
    ];
    let tuning_set =
        StudyFile::from_toml(&std::fs::read_to_string("examples/studies/tuning.toml")?)?.trials();
    let own: Vec<SafetyParams> = modes
        .iter()
        .map(|(name, mode)| {
            let mode = *mode;
            let jsonl = args.records.join(format!("measuring-{name}")).join("trials.jsonl");
            let set = move |cfg: &mut limb_sim::TrialConfig| cfg.world.effector.rotation = mode;
            Ok(tuning::measure(&tuning_set, &set, Counted::Succeeded, &jsonl, threads, |_| {})?.limits())
        })
        .collect::<Result<_, limb_sim::SimError>>()?;
    let limits = modes
        .iter()
        .zip(&own)
        .map(|((name, _), p)| WorldLimits {
            rotation: name.to_string(),
            mismatch: format!("{:.2}", p.max_mismatch_rad.unwrap_or(f64::NAN)),
            moment: format!("{:.1}", p.max_external_moment_change_nm.unwrap_or(f64::NAN)),
            stall: format!("{:.0}", p.stall_s),
        })
        .collect();
    // totals[limits][mode]; limits 0 = the defaults, 1 = each world's own.
    let mut totals = [[0usize; 2]; 2];
    let mut rows = Vec::new();
    for (l, limits) in ["default", "own world's"].into_iter().enumerate() {
        for preset in Preset::ALL {
            for (m, (name, mode)) in modes.into_iter().enumerate() {
                let safety = if l == 0 { None } else { Some(own[m].clone()) };
                let set = |cfg: &mut limb_sim::TrialConfig| {
                    cfg.world.effector.rotation = mode;
                    if let Some(s) = &safety {
                        cfg.safety = s.clone();
                    }
                };
                let mut cells = Vec::new();
                let mut slips = Vec::new();
                let mut forces = Vec::new();
                let mut largest = 0.0f64;
                for file in ["goals", "robustness"] {
                    let text = std::fs::read_to_string(format!("examples/studies/{file}.toml"))?;
                    let study = StudyFile::from_toml_with_preset(&text, Some(preset))?;
                    let folder =
                        format!("{}-{}-{name}-{file}", if l == 0 { "default" } else { "own" }, preset.name());
                    let jsonl = args.records.join(folder).join("trials.jsonl");
                    let results = tuning::summaries(&study.trials(), &set, &jsonl, threads, |_| {})?;
                    let ok = results.iter().filter(|r| r.as_ref().is_some_and(|s| s.success)).count();
                    totals[l][m] += ok;
                    cells.push(format!("{ok}/{}", results.len()));
                    for s in results.iter().flatten() {
                        slips.push(s.mean_slip_cm);
                        largest = largest.max(s.max_slip_cm);
                        forces.push(s.max_force_n[0].max(s.max_force_n[1]));
                    }
                }
                let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
                eprintln!("{limits} {} {name}: {} {}", preset.name(), cells[0], cells[1]);
                rows.push(Row {
                    limits: limits.to_string(),
                    preset: preset.name().to_string(),
                    rotation: name.to_string(),
                    goals: cells[0].clone(),
                    table: cells[1].clone(),
                    mean_slip: format!("{:.3}", mean(&slips)),
                    largest_slip: format!("{largest:.3}"),
                    mean_force: format!("{:.1}", mean(&forces)),
                });
            }
        }
    }
    // The fair comparison is each world with its own limits: that is what the
    // library would ship were that world the default.
    let [passive, servo] = totals[1];
    let current = limb_sim::EffectorConfig::default().rotation;
    let better = match passive.cmp(&servo) {
        std::cmp::Ordering::Greater => Some(EffectorRotation::Passive),
        std::cmp::Ordering::Less => Some(modes[1].1),
        std::cmp::Ordering::Equal => None,
    };
    let page = rotation_page(&RotationComparison {
        limits,
        rows,
        totals,
        current: format!("{current:?}"),
        better: better
            .map(|b| (format!("{b:?}"), std::mem::discriminant(&b) == std::mem::discriminant(&current))),
    })?;
    std::fs::write(&args.doc, &page)?;
    print!("{page}");
    Ok(())
}
