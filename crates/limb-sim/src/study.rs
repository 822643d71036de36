//! Studies: many trials from a TOML file, run in parallel (rayon), each
//! finished trial appended at once to a JSON-lines file so that a killed run
//! loses nothing and a re-run does only what is missing.
//!
//! What an output folder guarantees ([`run_missing`]):
//! - **Nothing finished is lost.** Each record is one `write` of its line
//!   and newline, handed to the disk (`fsync`) before its trial is reported
//!   done; a killed process or a power loss leaves at most one torn last
//!   line. A repaired file is written to a temporary file, synced, renamed
//!   over the old one and the folder synced, so that either survives.
//! - **Tied to the code that made it.** Each record carries the schema of
//!   its line ([`RECORD_SCHEMA`]) and the [`FINGERPRINT`] of the code and
//!   data that ran it (and of the world, for a study in another world).
//! - **Resumable.** A record is keyed by [`StudyTrial::key`], a hash of the
//!   study, the trial's id and its whole configuration: a re-run does the
//!   trials without a current record, and an edited configuration runs
//!   again (its old record stays in the file but no longer counts). A
//!   record is current when its fingerprints are this build's and it holds
//!   metrics or a refusal of its configuration; any other error (a world
//!   that failed, an interrupted write) runs again.
//! - **Never wedged.** A torn or corrupt line is reported with its line
//!   number, moved to `trials.jsonl.rejected` and its trial re-run; a record
//!   repeated (two runs of old) counts once.
//! - **One run at a time.** A run holds an exclusive lock on
//!   `trials.jsonl.lock`; a second run on the same file is refused at once
//!   (the lock dies with its process, so a killed run never leaves it).

use std::collections::HashSet;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{SimError, config_err, encode_err, io_err};
use limb_model::check;
use limb_mpc::Preset;

use crate::trial::{Stiffness, TrialConfig, TrialSummary, run_trial_until};

/// The version of a record line's shape. Lines without one are of
/// schema 1 (before records carried fingerprints); a line of a newer schema
/// than this build's is set aside as unreadable.
pub const RECORD_SCHEMA: u32 = 2;

/// What made a record: the crate's version and a hash of the sources that
/// define a trial (the model, the controller, the simulator, the limb files
/// compiled in, `Cargo.lock`; computed by `build.rs`).
pub const FINGERPRINT: &str = concat!(env!("CARGO_PKG_VERSION"), "+", env!("LIMB_SIM_SOURCE_HASH"));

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
    /// Goals (the leg's `[q_t, q_s]`; one angle per link), rad.
    pub goals: Vec<Vec<f64>>,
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
    /// Heights of the leg's platform top to run each trial at, m (world y;
    /// empty: the base's). A factor of its own, crossed with the others.
    #[serde(default)]
    pub platform_tops_m: Vec<f64>,
    /// How the factors combine.
    #[serde(default)]
    pub design: Design,
    /// Settings shared by every trial (goal, stiffness and model factors are
    /// overridden per trial).
    #[serde(default)]
    pub base: TrialConfig,
    /// The controller and follower preset of every trial (default
    /// `recommended`); `[base]` is read on top of it, and `evaluate
    /// --preset` overrides it.
    #[serde(default)]
    pub preset: Preset,
    /// The limb of every trial (default the ragdoll's `leg`): its world,
    /// poses and controller limits ([`crate::LimbPreset::trial`]) under
    /// `[base]`. Omitted from records when the leg.
    #[serde(default, skip_serializing_if = "is_leg")]
    pub limb: crate::LimbPreset,
    /// Named variants of the base (the fault study): when present, each goal
    /// is run once per variant at nominal stiffness and model, instead of the
    /// factor design.
    #[serde(default)]
    pub variants: Vec<Variant>,
    /// A population of drawn bodies: when present, each body is
    /// run at each of the study's goals (and its own random goals), with
    /// the controller's model from perturbed knowledge of the person.
    #[serde(default)]
    pub population: Option<Population>,
}

/// A population of bodies for a study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Population {
    /// Where the bodies come from.
    #[serde(default)]
    pub distribution: crate::body::BodyDistribution,
    /// The population's seed (tune on one, report on another).
    pub seed: u64,
    /// How many bodies.
    pub bodies: u64,
    /// Random goals per body, drawn across the goal study's range inside
    /// the joint limits, besides the study's goals.
    #[serde(default)]
    pub random_goals: usize,
    /// The caregiver's error on body mass, as a fraction (uniform in
    /// `[-e, e]`).
    #[serde(default)]
    pub mass_error: f64,
    /// The caregiver's error on height, m (uniform in `[-e, e]`).
    #[serde(default)]
    pub height_error_m: f64,
    /// The passive joint moments the controller's model assumes (a
    /// population's mean fit; the bodies' own are drawn by the
    /// distribution). Default none.
    #[serde(default)]
    pub model_passive: limb_model::PassiveModel,
    /// The robot's sensor errors, drawn per trial (its biases and noise
    /// seed from the body's stream). Default [`crate::SensorErrors::realistic`]
    /// (`crate::SensorErrors`); `SensorErrors::perfect()` is all zeros.
    #[serde(default)]
    pub sensing: crate::SensorErrors,
}

/// One named variant of a study's base configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Variant {
    /// Name, used in the trial id.
    pub name: String,
    /// Its own goal, rad (default: each of the study's goals).
    #[serde(default)]
    pub goal_rad: Option<Vec<f64>>,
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
    /// Unique id within the study (for people; records are matched by
    /// [`StudyTrial::key`]).
    pub id: String,
    /// The goal's label, if any.
    pub goal_label: Option<String>,
    /// The factor that varies (`stiffness`, `mass`, `length`) in a one-at-a-time design.
    pub factor: Option<String>,
    /// The stiffness setting.
    pub stiffness: Stiffness,
    /// The preset its configuration was made from (missing in records
    /// written before presets: `recommended`).
    #[serde(default)]
    pub preset: Preset,
    /// The configuration.
    pub config: TrialConfig,
    /// In a population study, who the drawn body truly is (the controller
    /// knows only the caregiver's estimate in `config.model`); `None`
    /// otherwise and in records written before 2026-12-14's third session.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub person: Option<crate::body::Person>,
}

impl StudyTrial {
    /// The record key: FNV-1a (64 bit) of the study's name, the id and the
    /// whole configuration as JSON (field order and number formatting are
    /// deterministic), in hex. Any edit of the configuration changes it.
    pub fn key(&self) -> String {
        let config = serde_json::to_string(&self.config).unwrap_or_default();
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in self.study.bytes().chain([0]).chain(self.id.bytes()).chain([0]).chain(config.bytes()) {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
        format!("{h:016x}")
    }
}

/// One line of `trials.jsonl`. On file it is one shape for every reader
/// (`limb_mpc.sweep`'s records too): the trial's fields (`id`, `config`,
/// ...) at the top level, `summary` (the metrics, or `null`) and `error`
/// (the reason a trial could not run, or `null`). Lines written before that
/// shape, `"summary": {"Ok": ...}` / `{"Err": ...}`, still read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(into = "RecordLine", try_from = "RecordLine")]
pub struct TrialRecord {
    /// [`StudyTrial::key`] of the trial when it ran (empty in records
    /// written before keys existed: those trials run again).
    pub key: String,
    /// The trial (its fields appear at the top level of the JSON line).
    pub trial: StudyTrial,
    /// The metrics (or the error).
    pub summary: Result<TrialSummary, String>,
    /// Wall time of the trial, s.
    pub wall_s: f64,
    /// The schema of its line ([`RECORD_SCHEMA`]; 1 for lines without one).
    pub schema: u32,
    /// [`FINGERPRINT`] of the build that ran it (empty in schema 1).
    pub fingerprint: String,
    /// The fingerprint of the world it ran in, when not this crate's
    /// Rapier world (whose code [`FINGERPRINT`] covers): a Python world's
    /// `fingerprint` (its source and engine version). Empty otherwise.
    pub world: String,
    /// Whether the error is a refusal of the trial's configuration (a
    /// value out of range, a model or controller parameter rejected), which
    /// a re-run would repeat; other errors run again on resume.
    pub refused: bool,
}

impl TrialRecord {
    /// Whether this record stands for its trial (the one of its key) in a
    /// run of this build in the world `world` (see the module doc): this
    /// build's fingerprints, and metrics or a refusal.
    pub fn is_current(&self, world: &str) -> bool {
        self.fingerprint == FINGERPRINT && self.world == world && (self.summary.is_ok() || self.refused)
    }
}

/// [`TrialRecord`] as it is on file.
#[derive(Serialize, Deserialize)]
struct RecordLine {
    #[serde(default = "schema_1")]
    schema: u32,
    #[serde(default)]
    fingerprint: String,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    world: String,
    #[serde(default)]
    key: String,
    #[serde(flatten)]
    trial: StudyTrial,
    summary: Option<SummaryField>,
    #[serde(default)]
    error: Option<String>,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    refused: bool,
    wall_s: f64,
}

fn schema_1() -> u32 {
    1
}

/// A record's `summary`: the metrics, or (older files) serde's encoding of
/// a `Result`.
#[derive(Serialize, Deserialize)]
#[serde(untagged)]
enum SummaryField {
    Legacy(Result<Box<TrialSummary>, String>),
    Summary(Box<TrialSummary>),
}

impl From<TrialRecord> for RecordLine {
    fn from(r: TrialRecord) -> Self {
        let (summary, error) = match r.summary {
            Ok(s) => (Some(SummaryField::Summary(Box::new(s))), None),
            Err(e) => (None, Some(e)),
        };
        Self {
            schema: r.schema,
            fingerprint: r.fingerprint,
            world: r.world,
            key: r.key,
            trial: r.trial,
            summary,
            error,
            refused: r.refused,
            wall_s: r.wall_s,
        }
    }
}

impl TryFrom<RecordLine> for TrialRecord {
    type Error = String;
    fn try_from(l: RecordLine) -> Result<Self, String> {
        if l.schema > RECORD_SCHEMA {
            return Err(format!(
                "a record of schema {} (this build reads up to {RECORD_SCHEMA}): written by a newer version",
                l.schema
            ));
        }
        let summary = match (l.summary, l.error) {
            (Some(SummaryField::Summary(s)), None) => Ok(*s),
            (Some(SummaryField::Legacy(r)), None) => r.map(|s| *s),
            (None, Some(e)) => Err(e),
            (Some(_), Some(_)) => return Err("a record has both `summary` and `error`".into()),
            (None, None) => return Err("a record needs `summary` or `error`".into()),
        };
        Ok(Self {
            key: l.key,
            trial: l.trial,
            summary,
            wall_s: l.wall_s,
            schema: l.schema,
            fingerprint: l.fingerprint,
            world: l.world,
            refused: l.refused,
        })
    }
}

fn is_leg(l: &crate::LimbPreset) -> bool {
    *l == crate::LimbPreset::Leg
}

impl StudyFile {
    /// Read and check a study file, its `[base]` on top of its `preset`.
    pub fn from_toml(text: &str) -> Result<Self, SimError> {
        Self::from_toml_with_preset(text, None)
    }

    /// [`StudyFile::from_toml`] with the preset `preset` instead of the
    /// file's (`evaluate --preset`).
    pub fn from_toml_with_preset(text: &str, preset: Option<Preset>) -> Result<Self, SimError> {
        Self::from_value_with_preset(crate::parse::toml_value(text)?, preset)
    }

    /// A study from a document as a JSON value (a parsed TOML file or a
    /// Python dict), its `base` read on top of its preset.
    pub fn from_value_with_preset(
        mut doc: serde_json::Value,
        preset: Option<Preset>,
    ) -> Result<Self, SimError> {
        let file_preset: Preset = match doc.get("preset") {
            Some(p) => crate::parse::from_value(p.clone())?,
            None => Preset::default(),
        };
        let preset = preset.unwrap_or(file_preset);
        let limb: crate::LimbPreset = match doc.get("limb") {
            Some(l) => crate::parse::from_value(l.clone()).map_err(|e| config_err("limb", e.to_string()))?,
            None => crate::LimbPreset::default(),
        };
        let overrides = doc.get("base").cloned().unwrap_or_else(|| serde_json::json!({}));
        let base = TrialConfig::over_limb_preset(limb, preset, overrides)
            .map_err(|e| config_err("base", e.to_string()))?;
        if let Some(obj) = doc.as_object_mut() {
            obj.insert("base".into(), serde_json::to_value(base).map_err(encode_err("a study's base"))?);
            obj.insert("preset".into(), serde_json::to_value(preset).map_err(encode_err("a preset"))?);
        }
        let s: Self = crate::parse::from_value(doc)?;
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
        if let Some(pop) = &self.population {
            if self.limb != crate::LimbPreset::Leg {
                return Err(config_err(
                    "population",
                    "draws legs (de Leva's leg tables); the study's limb must be the leg",
                ));
            }
            pop.distribution.validate()?;
            pop.sensing.validate()?;
            check::all_non_negative(&[
                ("population.mass_error", pop.mass_error),
                ("population.height_error_m", pop.height_error_m),
            ])?;
        }
        let mut ids = HashSet::new();
        for t in self.trials() {
            if !ids.insert(t.id.clone()) {
                return Err(config_err(
                    format!("trial {}", t.id),
                    "two trials of the study have this id (factors equal to two decimals, or a repeated \
                     variant name)",
                ));
            }
            t.config.validate().map_err(|e| config_err(format!("trial {}", t.id), e.to_string()))?;
        }
        Ok(())
    }

    /// The trials, in a stable order with stable ids.
    pub fn trials(&self) -> Vec<StudyTrial> {
        if let Some(pop) = &self.population {
            return self.population_trials(pop);
        }
        if !self.variants.is_empty() {
            return self
                .variants
                .iter()
                .map(|var| {
                    let mut config = self.base.clone();
                    config.goal_rad = var.goal_rad.clone().unwrap_or_else(|| self.goals[0].clone());
                    config.model_mass_factor = var.model_mass_factor.unwrap_or(1.0);
                    config.faults = var.faults.clone();
                    StudyTrial {
                        study: self.name.clone(),
                        id: var.name.clone(),
                        goal_label: None,
                        factor: Some("fault".into()),
                        stiffness: Stiffness::Medium,
                        preset: self.preset,
                        config,
                        person: None,
                    }
                })
                .collect();
        }
        let mut out = Vec::new();
        let heights: Vec<Option<f64>> = if self.platform_tops_m.is_empty() {
            vec![None]
        } else {
            self.platform_tops_m.iter().copied().map(Some).collect()
        };
        for height in heights {
            self.trials_at(height, &mut out);
        }
        out
    }

    fn population_trials(&self, pop: &Population) -> Vec<StudyTrial> {
        let mut out = Vec::new();
        for i in 0..pop.bodies {
            let Ok(body) = pop.distribution.draw(pop.seed, i) else { continue };
            // The caregiver's knowledge and the random goals, from the body's
            // own stream (splitmix64 of seed and index).
            let mut rng =
                crate::rng::SplitMix64::new(pop.seed ^ i.wrapping_mul(0x2545_f491_4f6c_dd1d) ^ 0x5151);
            let mut unit = || rng.unit();
            let mass = body.body_mass_kg * (1.0 + pop.mass_error * (2.0 * unit() - 1.0));
            let height = body.height_m + pop.height_error_m * (2.0 * unit() - 1.0);
            let mut goals: Vec<(String, Vec<f64>)> = self
                .goals
                .iter()
                .enumerate()
                .map(|(g, q)| {
                    (self.goal_labels.get(g).cloned().unwrap_or_else(|| format!("g{g}")), q.clone())
                })
                .collect();
            for r in 0..pop.random_goals {
                // The goal study's range: thigh 0.157-0.785, shank from -0.6
                // to just below the knee limit.
                let qt = 0.157 + (0.785 - 0.157) * unit();
                let qs = -0.6 + (qt - 0.01 - -0.6) * unit();
                goals.push((format!("r{r}"), vec![qt, qs]));
            }
            for (label, goal) in goals {
                let mut config = body.trial(&self.base);
                config.goal_rad = goal;
                // Drawn after the goals, so that they are what they were
                // before sensor errors were drawn.
                pop.sensing.apply(&mut config.faults, &mut rng);
                config.safety.sensor_noise = pop.sensing.noise();
                let ([m_lo, m_hi], [h_lo, h_hi]) = (
                    limb_model::anthropometry::BODY_MASS_RANGE_KG,
                    limb_model::anthropometry::HEIGHT_RANGE_M,
                );
                config.model = Some(crate::trial::ModelSource::Body {
                    body_mass_kg: mass.clamp(m_lo, m_hi),
                    height_m: height.clamp(h_lo, h_hi),
                    sex: body.sex,
                    passive: pop.model_passive,
                });
                out.push(StudyTrial {
                    study: self.name.clone(),
                    id: format!("b{i:04}-{label}"),
                    goal_label: Some(label),
                    factor: Some("body".into()),
                    stiffness: Stiffness::Medium,
                    preset: self.preset,
                    config,
                    person: Some(body.person()),
                });
            }
        }
        out
    }

    fn trials_at(&self, platform_top_m: Option<f64>, out: &mut Vec<StudyTrial>) {
        for (g, goal) in self.goals.iter().enumerate() {
            let label = self.goal_labels.get(g).cloned();
            let gname = label.clone().unwrap_or_else(|| format!("g{g:02}"));
            let mut push = |factor: Option<&str>, s: Stiffness, m: f64, l: f64| {
                let mut config = self.base.clone().with_stiffness(s);
                config.goal_rad = goal.clone();
                config.model_mass_factor = m;
                config.model_length_factor = l;
                let f = factor.map_or(String::new(), |f| format!("-{f}"));
                let mut id = format!("{gname}{f}-k{:?}-m{m:.2}-l{l:.2}", s).to_lowercase();
                if let Some(h) = platform_top_m {
                    config.world.leg_platform_top_m = h;
                    id.push_str(&format!("-p{h:.3}"));
                }
                out.push(StudyTrial {
                    study: self.name.clone(),
                    id,
                    goal_label: label.clone(),
                    factor: factor.map(str::to_string),
                    stiffness: s,
                    preset: self.preset,
                    config,
                    person: None,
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
    }
}

/// What reading a record file found.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RecordFile {
    /// The records, each key once per build and world: the first of
    /// repeats, or the first with metrics or a refusal after an error that
    /// ran again.
    pub records: Vec<TrialRecord>,
    /// Lines that are not records: `(line number from 1, error)`.
    pub rejected: Vec<(usize, String)>,
    /// Records repeated (same key, build and world) after their first.
    pub repeats: usize,
    /// The file does not end with a newline (a run killed in its last write).
    pub torn_end: bool,
}

/// Read the records in `jsonl` (a missing file is empty), keeping what can
/// be read and reporting the rest.
pub fn read_record_file(jsonl: &Path) -> Result<RecordFile, SimError> {
    let io = io_err(jsonl);
    let text = match std::fs::read(jsonl) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(RecordFile::default()),
        Err(e) => return Err(io(e)),
    };
    let mut out =
        RecordFile { torn_end: !text.is_empty() && !text.ends_with(b"\n"), ..RecordFile::default() };
    let mut index: std::collections::HashMap<(String, String, String, String, String), usize> =
        std::collections::HashMap::new();
    for (k, line) in text.split(|&b| b == b'\n').enumerate() {
        if line.iter().all(u8::is_ascii_whitespace) {
            continue;
        }
        let parsed = std::str::from_utf8(line)
            .map_err(|e| e.to_string())
            .and_then(|l| serde_json::from_str::<TrialRecord>(l).map_err(|e| e.to_string()));
        match parsed {
            Ok(r) => {
                let id = (
                    r.trial.study.clone(),
                    r.key.clone(),
                    r.trial.id.clone(),
                    r.fingerprint.clone(),
                    r.world.clone(),
                );
                match index.get(&id) {
                    None => {
                        index.insert(id, out.records.len());
                        out.records.push(r);
                    }
                    Some(&at) => {
                        // A trial that ended in an error other than a
                        // refusal was run again: its result replaces it.
                        let first = &out.records[at];
                        if first.summary.is_err() && !first.refused && (r.summary.is_ok() || r.refused) {
                            out.records[at] = r;
                        }
                        out.repeats += 1;
                    }
                }
            }
            Err(e) => out.rejected.push((k + 1, e)),
        }
    }
    Ok(out)
}

/// The records in `jsonl` (see [`read_record_file`]; unreadable lines are
/// left out).
pub fn read_records(jsonl: &Path) -> Result<Vec<TrialRecord>, SimError> {
    Ok(read_record_file(jsonl)?.records)
}

/// The records of `jsonl` that this build made (see [`FINGERPRINT`]), in
/// the world of the last of them (a folder's world is the one it was last
/// run in), for a report. A record of another build or world is left out
/// when one of this build and world stands for the same trial, and
/// otherwise refused, so that a report never mixes the numbers of two
/// builds or two worlds. Returns the records and their world's fingerprint.
pub fn records_of_this_build(jsonl: &Path) -> Result<(Vec<TrialRecord>, String), SimError> {
    let all = read_records(jsonl)?;
    let world =
        all.iter().rev().find(|r| r.fingerprint == FINGERPRINT).map_or(String::new(), |r| r.world.clone());
    let ours = |r: &TrialRecord| r.fingerprint == FINGERPRINT && r.world == world;
    let covered: HashSet<(String, String)> =
        all.iter().filter(|r| ours(r)).map(|r| (r.trial.study.clone(), r.trial.id.clone())).collect();
    if let Some(old) =
        all.iter().find(|r| !ours(r) && !covered.contains(&(r.trial.study.clone(), r.trial.id.clone())))
    {
        let made_by = if old.fingerprint.is_empty() { "(none: schema 1)" } else { old.fingerprint.as_str() };
        return Err(SimError::Config {
            field: jsonl.display().to_string(),
            reason: format!(
                "trial {}/{} has a record of build {made_by:?} in world {:?} only, not of this build \
                 {FINGERPRINT:?} in world {world:?}: run the study again before reporting it",
                old.trial.study, old.trial.id, old.world
            ),
        });
    }
    Ok((all.into_iter().filter(|r| ours(r)).collect(), world))
}

/// Most worker threads a study accepts: far more than any machine's cores
/// (each trial is one thread's work), few enough to start at once.
pub const MAX_THREADS: usize = 1024;

/// The lock file of a record file.
pub fn lock_path(jsonl: &Path) -> PathBuf {
    let mut p = jsonl.as_os_str().to_owned();
    p.push(".lock");
    PathBuf::from(p)
}

/// Rewrite `jsonl` with only its readable records, each once, and move the
/// rest to `<jsonl>.rejected` (appended, with their line numbers), through a
/// temporary file and a rename so that a kill leaves the old or the new
/// file, never half of one.
fn repair(jsonl: &Path, found: &RecordFile) -> Result<(), SimError> {
    let io = io_err(jsonl);
    let text = std::fs::read(jsonl).map_err(io)?;
    if !found.rejected.is_empty() {
        let mut rej = jsonl.as_os_str().to_owned();
        rej.push(".rejected");
        let mut f =
            std::fs::OpenOptions::new().create(true).append(true).open(PathBuf::from(rej)).map_err(io)?;
        let lines: Vec<&[u8]> = text.split(|&b| b == b'\n').collect();
        for (n, err) in &found.rejected {
            let mut entry = format!("# line {n}: {err}\n").into_bytes();
            entry.extend_from_slice(lines.get(n - 1).copied().unwrap_or_default());
            entry.push(b'\n');
            f.write_all(&entry).map_err(io)?;
        }
        f.sync_all().map_err(io)?;
    }
    let mut body = String::new();
    for r in &found.records {
        body.push_str(&serde_json::to_string(r).map_err(encode_err("a record"))?);
        body.push('\n');
    }
    let mut tmp = jsonl.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    let mut f = std::fs::File::create(&tmp).map_err(io)?;
    f.write_all(body.as_bytes()).and_then(|_| f.sync_all()).map_err(io)?;
    std::fs::rename(&tmp, jsonl).map_err(io)?;
    sync_folder(jsonl)
}

/// Sync the folder holding `path`, so that a rename in it survives a power
/// loss (on systems where a folder cannot be opened for that, a no-op).
fn sync_folder(path: &Path) -> Result<(), SimError> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    match std::fs::File::open(dir) {
        Ok(d) => match d.sync_all() {
            // Some systems refuse to sync a folder handle: nothing more
            // can be done there.
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::PermissionDenied | std::io::ErrorKind::InvalidInput
                ) =>
            {
                Ok(())
            }
            r => r.map_err(io_err(dir)),
        },
        Err(_) => Ok(()),
    }
}

/// Run every trial of `trials` that has no record in `jsonl` yet, on
/// `threads` threads (1 to [`MAX_THREADS`]), appending each record to
/// `jsonl` as soon as it is finished (see the module docs for what the
/// folder guarantees). `on_done` is called after each. Returns the records
/// of the trials run by this call. Torn or corrupt lines are reported on
/// stderr with their line numbers, and set aside.
pub fn run_missing(
    trials: &[StudyTrial],
    jsonl: &Path,
    threads: usize,
    on_done: impl Fn(&TrialRecord) + Sync,
) -> Result<Vec<TrialRecord>, SimError> {
    run_missing_until(trials, jsonl, threads, on_done, &AtomicBool::new(false))
}

/// As [`run_missing`], checking `stop` before each trial and at every tick
/// of the trials running: once it is set, no trial starts, the running ones
/// end without a record, the records already written stay, and the call
/// returns [`SimError::Interrupted`].
pub fn run_missing_until(
    trials: &[StudyTrial],
    jsonl: &Path,
    threads: usize,
    on_done: impl Fn(&TrialRecord) + Sync,
    stop: &AtomicBool,
) -> Result<Vec<TrialRecord>, SimError> {
    run_missing_with(trials, jsonl, threads, on_done, stop, "", run_trial_until)
}

/// As [`run_missing_until`], each trial run by `run` (for a study in
/// another world: `run` builds it and calls [`crate::run_trial_in_until`])
/// in a world whose fingerprint is `world` (see [`TrialRecord::world`]; a
/// record of another world's fingerprint runs again). The records are the
/// same; a folder holds the records of one world.
pub fn run_missing_with(
    trials: &[StudyTrial],
    jsonl: &Path,
    threads: usize,
    on_done: impl Fn(&TrialRecord) + Sync,
    stop: &AtomicBool,
    world: &str,
    run: impl Fn(&TrialConfig, &AtomicBool) -> Result<crate::TrialResult, SimError> + Sync,
) -> Result<Vec<TrialRecord>, SimError> {
    if !(1..=MAX_THREADS).contains(&threads) {
        return Err(config_err("threads", format!("must be 1 to {MAX_THREADS}, got {threads}")));
    }
    let mut seen = HashSet::new();
    for t in trials {
        if !seen.insert((t.study.clone(), t.preset, t.id.clone())) {
            return Err(config_err(
                format!("trial {}/{} ({})", t.study, t.id, t.preset.name()),
                "two trials have this id",
            ));
        }
    }
    let io = io_err(jsonl);
    if let Some(dir) = jsonl.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    }
    // One run at a time: the lock is released when this function returns
    // or the process dies.
    let lock = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(lock_path(jsonl))
        .map_err(io)?;
    match lock.try_lock() {
        Ok(()) => {}
        Err(std::fs::TryLockError::WouldBlock) => {
            return Err(SimError::Locked { path: jsonl.to_path_buf(), lock: lock_path(jsonl) });
        }
        Err(std::fs::TryLockError::Error(e)) => return Err(io(e)),
    }
    let found = read_record_file(jsonl)?;
    for (n, e) in &found.rejected {
        eprintln!("{}: line {n} is not a record ({e}); set aside, its trial runs again", jsonl.display());
    }
    if !found.rejected.is_empty() || found.repeats > 0 || found.torn_end {
        repair(jsonl, &found)?;
    }
    let done: HashSet<String> =
        found.records.iter().filter(|r| r.is_current(world)).map(|r| r.key.clone()).collect();
    let todo: Vec<&StudyTrial> = trials.iter().filter(|t| !done.contains(&t.key())).collect();
    let existed = jsonl.exists();
    let file = std::fs::OpenOptions::new().create(true).append(true).open(jsonl).map_err(io)?;
    if !existed {
        sync_folder(jsonl)?;
    }
    let file = Mutex::new(file);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| SimError::Threads { source: std::sync::Arc::new(e) })?;
    let results: Vec<Result<TrialRecord, SimError>> = pool.install(|| {
        todo.par_iter()
            .map(|t| {
                if stop.load(Ordering::Relaxed) {
                    return Err(SimError::Interrupted);
                }
                let start = std::time::Instant::now();
                let (summary, refused) = match run(&t.config, stop) {
                    Ok(r) => (Ok(r.summary), false),
                    Err(SimError::Interrupted) => return Err(SimError::Interrupted),
                    Err(e) => (Err(e.to_string()), e.is_refusal()),
                };
                let rec = TrialRecord {
                    key: t.key(),
                    trial: (*t).clone(),
                    summary,
                    wall_s: start.elapsed().as_secs_f64(),
                    schema: RECORD_SCHEMA,
                    fingerprint: FINGERPRINT.to_string(),
                    world: world.to_string(),
                    refused,
                };
                let mut line = serde_json::to_string(&rec).map_err(encode_err("a record"))?;
                line.push('\n');
                {
                    // One write of the whole line, then handed to the disk.
                    let mut f = file
                        .lock()
                        .map_err(|_| SimError::Simulation("a worker failed while writing a record".into()))?;
                    f.write_all(line.as_bytes()).and_then(|_| f.sync_data()).map_err(io)?;
                }
                on_done(&rec);
                Ok(rec)
            })
            .collect()
    });
    drop(lock);
    results.into_iter().collect()
}
