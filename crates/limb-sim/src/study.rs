//! Studies: many trials from a TOML file, run in parallel (rayon), each
//! finished trial appended at once to a JSON-lines file so that a killed run
//! loses nothing and a re-run does only what is missing.

use std::collections::HashSet;
use std::io::{BufRead, Write};
use std::path::Path;
use std::sync::Mutex;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{SimError, config_err};
use crate::trial::{Stiffness, TrialConfig, TrialSummary, run_trial};

/// How a study combines its factors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Design {
    /// Every goal with every combination of stiffness, mass and length.
    #[default]
    Grid,
    /// Section V-B: per goal, vary one factor at a time with the other two
    /// nominal (3 stiffness + 3 mass + 3 length = 9 trials per goal;
    /// method-notes item 7).
    OneAtATime,
}

/// A study as a file (`examples/studies/*.toml`). Unknown keys are errors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    /// Name, used in trial ids and records.
    pub name: String,
    /// Goals `[q_t, q_s]`, rad.
    pub goals: Vec<[f64; 2]>,
    /// Optional labels for goals (same length as `goals`), e.g. "goal1".
    #[serde(default)]
    pub goal_labels: Vec<String>,
    /// Stiffness settings.
    #[serde(default = "default_stiffness")]
    pub stiffness: Vec<Stiffness>,
    /// Modelled mass factors.
    #[serde(default = "default_one")]
    pub mass_factors: Vec<f64>,
    /// Modelled length factors.
    #[serde(default = "default_one")]
    pub length_factors: Vec<f64>,
    /// How the factors combine.
    #[serde(default)]
    pub design: Design,
    /// Settings shared by every trial (goal, stiffness and model factors are
    /// overridden per trial).
    #[serde(default)]
    pub base: TrialConfig,
    /// Named variants of the base (the fault study): when present, each goal
    /// is run once per variant at nominal stiffness and model, instead of the
    /// factor design.
    #[serde(default)]
    pub variants: Vec<Variant>,
}

/// One named variant of a study's base configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Variant {
    /// Name, used in the trial id.
    pub name: String,
    /// Its own goal, rad (default: each of the study's goals).
    #[serde(default)]
    pub goal_rad: Option<[f64; 2]>,
    /// Modelled mass / true mass (default 1: a leg heavier than the model
    /// is a factor below 1).
    #[serde(default)]
    pub model_mass_factor: Option<f64>,
    /// The injected faults.
    #[serde(default)]
    pub faults: crate::faults::Faults,
}

fn default_stiffness() -> Vec<Stiffness> {
    vec![Stiffness::Medium]
}

fn default_one() -> Vec<f64> {
    vec![1.0]
}

/// One trial of a study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyTrial {
    /// The study's name.
    pub study: String,
    /// Unique id within the study.
    pub id: String,
    /// The goal's label, if any.
    pub goal_label: Option<String>,
    /// The factor that varies (`stiffness`, `mass`, `length`) in a one-at-a-time design.
    pub factor: Option<String>,
    /// The stiffness setting.
    pub stiffness: Stiffness,
    /// The configuration.
    pub config: TrialConfig,
}

/// One line of `trials.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialRecord {
    /// The trial (its fields appear at the top level of the JSON line).
    #[serde(flatten)]
    pub trial: StudyTrial,
    /// The metrics (or the error).
    pub summary: Result<TrialSummary, String>,
    /// Wall time of the trial, s.
    pub wall_s: f64,
}

impl StudyFile {
    /// Read and check a study file.
    pub fn from_toml(text: &str) -> Result<Self, SimError> {
        let s: Self = toml::from_str(text).map_err(|e| SimError::Parse(e.to_string()))?;
        s.validate()?;
        Ok(s)
    }

    /// Check sizes and values.
    pub fn validate(&self) -> Result<(), SimError> {
        if self.goals.is_empty() {
            return Err(config_err("goals", "at least one goal is required"));
        }
        if !self.goal_labels.is_empty() && self.goal_labels.len() != self.goals.len() {
            return Err(config_err("goal_labels", "needs one label per goal"));
        }
        if self.stiffness.is_empty() || self.mass_factors.is_empty() || self.length_factors.is_empty() {
            return Err(config_err("stiffness", "factor lists must not be empty"));
        }
        for t in self.trials() {
            t.config.validate().map_err(|e| config_err(format!("trial {}", t.id), e.to_string()))?;
        }
        Ok(())
    }

    /// The trials, in a stable order with stable ids.
    pub fn trials(&self) -> Vec<StudyTrial> {
        if !self.variants.is_empty() {
            return self
                .variants
                .iter()
                .map(|var| {
                    let mut config = self.base.clone();
                    config.goal_rad = var.goal_rad.unwrap_or(self.goals[0]);
                    config.model_mass_factor = var.model_mass_factor.unwrap_or(1.0);
                    config.faults = var.faults.clone();
                    StudyTrial {
                        study: self.name.clone(),
                        id: var.name.clone(),
                        goal_label: None,
                        factor: Some("fault".into()),
                        stiffness: Stiffness::Medium,
                        config,
                    }
                })
                .collect();
        }
        let mut out = Vec::new();
        for (g, goal) in self.goals.iter().enumerate() {
            let label = self.goal_labels.get(g).cloned();
            let gname = label.clone().unwrap_or_else(|| format!("g{g:02}"));
            let mut push = |factor: Option<&str>, s: Stiffness, m: f64, l: f64| {
                let mut config = self.base.clone().with_stiffness(s);
                config.goal_rad = *goal;
                config.model_mass_factor = m;
                config.model_length_factor = l;
                let f = factor.map_or(String::new(), |f| format!("-{f}"));
                let id = format!("{gname}{f}-k{:?}-m{m:.2}-l{l:.2}", s).to_lowercase();
                out.push(StudyTrial {
                    study: self.name.clone(),
                    id,
                    goal_label: label.clone(),
                    factor: factor.map(str::to_string),
                    stiffness: s,
                    config,
                });
            };
            match self.design {
                Design::Grid => {
                    for &s in &self.stiffness {
                        for &m in &self.mass_factors {
                            for &l in &self.length_factors {
                                push(None, s, m, l);
                            }
                        }
                    }
                }
                Design::OneAtATime => {
                    for &s in &self.stiffness {
                        push(Some("stiffness"), s, 1.0, 1.0);
                    }
                    for &m in &self.mass_factors {
                        push(Some("mass"), Stiffness::Medium, m, 1.0);
                    }
                    for &l in &self.length_factors {
                        push(Some("length"), Stiffness::Medium, 1.0, l);
                    }
                }
            }
        }
        out
    }
}

/// Read the records already in `jsonl` (a missing file is empty). A
/// truncated last line (a run killed mid-write) is ignored.
pub fn read_records(jsonl: &Path) -> Result<Vec<TrialRecord>, SimError> {
    let f = match std::fs::File::open(jsonl) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(SimError::Io(e.to_string())),
    };
    let lines: Vec<String> = std::io::BufReader::new(f)
        .lines()
        .collect::<Result<_, _>>()
        .map_err(|e| SimError::Io(e.to_string()))?;
    let mut out = Vec::new();
    for (k, line) in lines.iter().enumerate() {
        match serde_json::from_str::<TrialRecord>(line) {
            Ok(r) => out.push(r),
            // Only the last line may be cut short by a killed run.
            Err(_) if k + 1 == lines.len() => {}
            Err(e) => {
                return Err(SimError::Parse(format!("{} line {}: {e}", jsonl.display(), k + 1)));
            }
        }
    }
    Ok(out)
}

/// Run every trial of `trials` that has no record in `jsonl` yet, on
/// `threads` threads, appending each record to `jsonl` as soon as it is
/// finished. `on_done` is called after each. Returns the records of the
/// trials run by this call.
pub fn run_missing(
    trials: &[StudyTrial],
    jsonl: &Path,
    threads: usize,
    on_done: impl Fn(&TrialRecord) + Sync,
) -> Result<Vec<TrialRecord>, SimError> {
    let done: HashSet<(String, String)> =
        read_records(jsonl)?.into_iter().map(|r| (r.trial.study, r.trial.id)).collect();
    let todo: Vec<&StudyTrial> =
        trials.iter().filter(|t| !done.contains(&(t.study.clone(), t.id.clone()))).collect();
    if let Some(dir) = jsonl.parent() {
        std::fs::create_dir_all(dir).map_err(|e| SimError::Io(e.to_string()))?;
    }
    // Repair a truncated last line before appending.
    if let Ok(text) = std::fs::read_to_string(jsonl) {
        if !text.is_empty() && !text.ends_with('\n') {
            let keep = text.rfind('\n').map_or(0, |i| i + 1);
            std::fs::write(jsonl, &text[..keep]).map_err(|e| SimError::Io(e.to_string()))?;
        }
    }
    let file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(jsonl)
        .map_err(|e| SimError::Io(e.to_string()))?;
    let file = Mutex::new(file);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .map_err(|e| SimError::Simulation(e.to_string()))?;
    let results: Vec<Result<TrialRecord, SimError>> = pool.install(|| {
        todo.par_iter()
            .map(|t| {
                let start = std::time::Instant::now();
                let summary = run_trial(&t.config).map(|r| r.summary).map_err(|e| e.to_string());
                let rec = TrialRecord { trial: (*t).clone(), summary, wall_s: start.elapsed().as_secs_f64() };
                let line = serde_json::to_string(&rec).map_err(|e| SimError::Io(e.to_string()))?;
                {
                    let mut f = file.lock().map_err(|_| SimError::Io("poisoned lock".into()))?;
                    writeln!(f, "{line}").and_then(|_| f.flush()).map_err(|e| SimError::Io(e.to_string()))?;
                }
                on_done(&rec);
                Ok(rec)
            })
            .collect()
    });
    results.into_iter().collect()
}
