//! Chooses the two measured settings of `MpcParams::recommended()` on the
//! tuning set (`examples/studies/tuning.toml`: goals between the paper's
//! grid points, three stiffnesses, model mass and length +/-15%), never on
//! the paper's trials: the stability margin (`min_stability_nm_per_rad`)
//! and the friction reserve, one at a time with the other at its default.
//! Writes `docs/controller_tuning.md`; the constants'
//! comments point there. Each setting's trials run through the study store
//! (`limb_sim::tuning::summaries`, a folder per setting under `--records`),
//! so a stopped run resumes.
//!
//! `cargo run --release --example tune_controller [-- --light-pads]`

use std::path::PathBuf;

use clap::Parser;

use limb::report::tuning::controller::{self as tuning, Chosen, ControllerTuning, Light, LimbTried, Tried};
use limb_mpc::{RECOMMENDED_FRICTION_RESERVE, RECOMMENDED_MIN_STABILITY_NM_PER_RAD};
use limb_sim::limb::{ARM_MIN_STABILITY_NM_PER_RAD, LEG3_MIN_STABILITY_NM_PER_RAD, LimbPreset};
use limb_sim::study::{StudyFile, StudyTrial};
use limb_sim::{TrialConfig, TrialSummary};

/// Margins tried, N m/rad (`None`: no stability constraint).
const MARGINS: [Option<f64>; 7] = [None, Some(0.5), Some(1.0), Some(2.0), Some(3.0), Some(4.0), Some(6.0)];
/// Reserves tried.
const RESERVES: [f64; 5] = [0.0, 0.05, 0.1, 0.15, 0.2];

/// Tune the recommended controller's measured settings on the tuning set
/// and write docs/controller_tuning.md.
#[derive(Parser)]
struct Args {
    /// Only the light limbs' sections (the arm's and leg3's margins and
    /// pads), printed; the docs are left as they are.
    #[arg(long)]
    light_pads: bool,
    /// Where each setting's trials keep their records (a folder per
    /// setting), so that a stopped run resumes.
    #[arg(long, default_value = "out/tuning/controller")]
    records: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// The page written.
    #[arg(long, default_value = "docs/controller_tuning.md")]
    doc: PathBuf,
}

/// Where and how the trials of each setting run.
struct Runner {
    records: PathBuf,
    threads: usize,
}

impl Runner {
    /// Each trial's summary with `set` applied to its configuration (`None`
    /// when the trial could not run), its records in the folder `setting`.
    fn summaries(
        &self,
        trials: &[StudyTrial],
        setting: &str,
        set: impl Fn(&mut TrialConfig) + Sync,
    ) -> Result<Vec<Option<TrialSummary>>, Box<dyn std::error::Error>> {
        let jsonl = self.records.join(setting).join("trials.jsonl");
        Ok(limb_sim::tuning::summaries(trials, &set, &jsonl, self.threads, |_| {})?)
    }
}

fn main() -> std::process::ExitCode {
    limb_cli::exit_code(run().map(|()| true))
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let runner = Runner {
        records: args.records.clone(),
        threads: args.threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
    };
    if args.light_pads {
        // Only the light limbs' sections, printed (docs untouched).
        let mut chosen = Vec::new();
        let light = light_limbs(&runner, &mut chosen)?;
        print!("{}", tuning::light_sections(&light)?);
        return Ok(());
    }
    let study = StudyFile::from_toml(&std::fs::read_to_string("examples/studies/tuning.toml")?)?;
    let trials = study.trials();
    let run = |margin: Option<f64>, reserve: f64| -> Result<Tried, Box<dyn std::error::Error>> {
        let setting =
            format!("margin-{}-reserve-{reserve}", margin.map_or("none".to_string(), |m| m.to_string()));
        let results: Vec<(bool, f64)> = runner
            .summaries(&trials, &setting, |cfg| {
                cfg.mpc.min_stability_nm_per_rad = margin;
                cfg.mpc.friction_reserve = reserve;
            })?
            .into_iter()
            .map(|s| {
                s.map_or((false, f64::NAN), |s| {
                    (s.success, s.max_normal_force_n.iter().copied().fold(0.0, f64::max))
                })
            })
            .collect();
        let peak = results.iter().map(|r| r.1).filter(|v| v.is_finite()).fold(0.0, f64::max);
        Ok(Tried {
            setting: String::new(),
            succeeded: results.iter().filter(|r| r.0).count(),
            trials: results.len(),
            peak: format!("{peak:.1}"),
            contact_lost: 0,
        })
    };
    let mut margins = Vec::new();
    for m in MARGINS {
        let t = Tried {
            setting: m.map_or("none".to_string(), |v| v.to_string()),
            ..run(m, RECOMMENDED_FRICTION_RESERVE)?
        };
        eprintln!("margin {m:?}: {}/{}", t.succeeded, t.trials);
        margins.push((m, t));
    }
    let mut reserves = Vec::new();
    for r in RESERVES {
        let t = Tried { setting: r.to_string(), ..run(Some(RECOMMENDED_MIN_STABILITY_NM_PER_RAD), r)? };
        eprintln!("reserve {r}: {}/{}", t.succeeded, t.trials);
        reserves.push((r, t));
    }
    let mut chosen = Vec::new();
    let best = margins.iter().map(|c| c.1.succeeded).max().unwrap_or(0);
    let tried: Vec<(f64, usize)> = margins.iter().filter_map(|(m, t)| Some(((*m)?, t.succeeded))).collect();
    chosen.push(chosen_of(
        "RECOMMENDED_MIN_STABILITY_NM_PER_RAD",
        largest_within_one(&tried, best),
        RECOMMENDED_MIN_STABILITY_NM_PER_RAD,
    ));
    let best = reserves.iter().map(|c| c.1.succeeded).max().unwrap_or(0);
    let tried: Vec<(f64, usize)> = reserves.iter().map(|(r, t)| (*r, t.succeeded)).collect();
    chosen.push(chosen_of(
        "RECOMMENDED_FRICTION_RESERVE",
        largest_within_one(&tried, best),
        RECOMMENDED_FRICTION_RESERVE,
    ));
    let light = light_limbs(&runner, &mut chosen)?;
    for c in &chosen {
        if c.rule != c.default {
            eprintln!("{}: the rule gives {}, the default is {}", c.name, c.rule, c.default);
        }
    }
    let page = tuning::controller_page(
        &ControllerTuning {
            margins: margins.into_iter().map(|(_, t)| t).collect(),
            reserves: reserves.into_iter().map(|(_, t)| t).collect(),
            light,
            chosen,
        },
        limb_sim::study::FINGERPRINT,
    )?;
    std::fs::write(&args.doc, &page).map_err(|e| format!("{}: {e}", args.doc.display()))?;
    print!("{page}");
    Ok(())
}

/// The light limbs' sections: their margins, then their pads.
fn light_limbs(runner: &Runner, chosen: &mut Vec<Chosen>) -> Result<Light, Box<dyn std::error::Error>> {
    let light_margins = tune_light_margins(runner, chosen)?;
    let (light_pads, leg3_now) = tune_light_pads(runner, chosen)?;
    Ok(Light {
        light_margins,
        light_pads,
        arm_now: limb_model::description::ARM_MIN_NORMAL_FORCE_N.to_string(),
        leg3_now: leg3_now.map(|v| v.to_string()),
    })
}

/// The light limbs' margins tried, N m/rad (`None`: no stability constraint).
const LIGHT_MARGINS: [Option<f64>; 6] = [None, Some(0.25), Some(0.5), Some(1.0), Some(2.0), Some(3.0)];

/// The arm's and leg3's stability margins on their own tuning sets
/// (`examples/studies/arm_tuning.toml`, `leg3_tuning.toml`), by the leg's
/// rule: the largest margin within one trial of the most successes.
fn tune_light_margins(
    runner: &Runner,
    chosen: &mut Vec<Chosen>,
) -> Result<Vec<LimbTried>, Box<dyn std::error::Error>> {
    let mut limbs = Vec::new();
    for (limb, file, now, name) in [
        (
            LimbPreset::Arm,
            "examples/studies/arm_tuning.toml",
            ARM_MIN_STABILITY_NM_PER_RAD,
            "ARM_MIN_STABILITY_NM_PER_RAD",
        ),
        (
            LimbPreset::Leg3,
            "examples/studies/leg3_tuning.toml",
            LEG3_MIN_STABILITY_NM_PER_RAD,
            "LEG3_MIN_STABILITY_NM_PER_RAD",
        ),
    ] {
        let study = StudyFile::from_toml(&std::fs::read_to_string(file)?)?;
        let trials = study.trials();
        let mut counts = Vec::new();
        let mut tried = Vec::new();
        for m in LIGHT_MARGINS {
            let setting =
                format!("{}-margin-{}", limb.name(), m.map_or("none".to_string(), |v| v.to_string()));
            let ok = runner
                .summaries(&trials, &setting, |cfg| cfg.mpc.min_stability_nm_per_rad = m)?
                .iter()
                .filter(|s| s.as_ref().is_some_and(|s| s.success))
                .count();
            eprintln!("{} margin {m:?}: {ok}/{}", limb.name(), trials.len());
            tried.push(Tried {
                setting: m.map_or("none".to_string(), |v| v.to_string()),
                succeeded: ok,
                trials: trials.len(),
                peak: "-".into(),
                contact_lost: 0,
            });
            counts.push((m, ok));
        }
        let margins: Vec<(f64, usize)> = counts.iter().filter_map(|&(m, ok)| Some((m?, ok))).collect();
        limbs.push(choose(limb, name, tried, &margins, now, chosen));
    }
    Ok(limbs)
}

/// The smallest normal forces tried for the light limbs' pads, N: the
/// paper's 5 N and below (`f_break` and the supervisor's
/// `contact_min_normal_n` together).
const MIN_NORMAL_FORCES_N: [f64; 7] = [5.0, 4.0, 3.0, 2.5, 2.0, 1.5, 1.0];

/// The arm's and leg3's smallest pad force (`LimbDescription::min_normal_force_n`)
/// on their tuning sets (`examples/studies/arm_tuning.toml`,
/// `leg3_tuning.toml`), each by the rule of the margins: the largest force
/// within one trial of the most successes (a higher force keeps the
/// contact check stricter).
fn tune_light_pads(
    runner: &Runner,
    chosen: &mut Vec<Chosen>,
) -> Result<(Vec<LimbTried>, Option<f64>), Box<dyn std::error::Error>> {
    let mut limbs = Vec::new();
    let leg3 = LimbPreset::Leg3.description()?.min_normal_force_n;
    for (limb, file, name, now) in [
        (
            LimbPreset::Arm,
            "examples/studies/arm_tuning.toml",
            "ARM_MIN_NORMAL_FORCE_N",
            limb_model::description::ARM_MIN_NORMAL_FORCE_N,
        ),
        (
            LimbPreset::Leg3,
            "examples/studies/leg3_tuning.toml",
            "leg3 min_normal_force_n",
            leg3.unwrap_or(5.0),
        ),
    ] {
        let study = StudyFile::from_toml(&std::fs::read_to_string(file)?)?;
        let trials = study.trials();
        let mut counts = Vec::new();
        let mut tried = Vec::new();
        for f in MIN_NORMAL_FORCES_N {
            let outcomes: Vec<(bool, bool)> = runner
                .summaries(&trials, &format!("{}-min-normal-{f}", limb.name()), |cfg| {
                    cfg.mpc.f_break_n = f;
                    cfg.safety.contact_min_normal_n = f;
                })?
                .into_iter()
                .map(|s| {
                    s.map_or((false, false), |s| {
                        let lost = matches!(
                            s.status,
                            limb_sim::TrialStatus::SafetyStop {
                                event: limb_mpc::SafetyEventKind::ContactLost { .. },
                                ..
                            }
                        );
                        (s.success, lost)
                    })
                })
                .collect();
            let ok = outcomes.iter().filter(|o| o.0).count();
            let lost = outcomes.iter().filter(|o| o.1).count();
            eprintln!("{} min normal force {f}: {ok}/{} ({lost} contact lost)", limb.name(), trials.len());
            tried.push(Tried {
                setting: f.to_string(),
                succeeded: ok,
                trials: trials.len(),
                peak: "-".into(),
                contact_lost: lost,
            });
            counts.push((f, ok));
        }
        limbs.push(choose(limb, name, tried, &counts, now, chosen));
    }
    Ok((limbs, leg3))
}

/// A light limb's settings `tried`, the rule's choice among the valued
/// ones `values` (setting, successes) by the most successes of any, and the
/// constant `name` (the code's value `now`) added to `chosen`.
fn choose(
    limb: LimbPreset,
    name: &str,
    tried: Vec<Tried>,
    values: &[(f64, usize)],
    now: f64,
    chosen: &mut Vec<Chosen>,
) -> LimbTried {
    let best = tried.iter().map(|t| t.succeeded).max().unwrap_or(0);
    let rule = largest_within_one(values, best);
    chosen.push(chosen_of(name, rule, now));
    LimbTried {
        limb: limb.name().to_string(),
        tried,
        rule: rule.map_or("none".to_string(), |v| v.to_string()),
        best,
        now: now.to_string(),
    }
}

/// The rule of every choice here: the largest setting whose successes are
/// within one trial of `best`, the most of any.
fn largest_within_one(counts: &[(f64, usize)], best: usize) -> Option<f64> {
    counts.iter().filter(|c| c.1 + 1 >= best).map(|c| c.0).reduce(f64::max)
}

/// One constant: what the rule chose and what the code has, as printed.
fn chosen_of(name: &str, rule: Option<f64>, default: f64) -> Chosen {
    Chosen {
        name: name.to_string(),
        rule: rule.map_or("none".to_string(), |v| v.to_string()),
        default: default.to_string(),
    }
}
