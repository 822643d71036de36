//! A study file's schema ([`StudyFile`]), read from TOML or a JSON value
//! and checked, and one trial of it ([`StudyTrial`]).

use std::collections::HashSet;

use serde::{Deserialize, Serialize};

use crate::error::{SimError, config_err, encode_err};
use limb_model::check;
use limb_mpc::Preset;

use crate::trial::{Stiffness, TrialConfig};

/// How a study combines its factors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Design {
    /// Every goal with every combination of stiffness, mass and length.
    #[default]
    Grid,
    /// Section V-B: per goal, vary one factor at a time with the other two
    /// nominal (3 stiffness + 3 mass + 3 length = 9 trials per goal: Table
    /// I's 9 trials per goal read as three groups of three).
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

/// What a trial of a study varies ([`StudyTrial::factor`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Factor {
    /// The effectors' stiffness (one at a time).
    Stiffness,
    /// The modelled mass (one at a time).
    Mass,
    /// The modelled lengths (one at a time).
    Length,
    /// A variant's injected faults.
    Fault,
    /// A population's drawn body.
    Body,
}

impl Factor {
    /// The factor's name in ids and reports (as serialised).
    pub fn name(self) -> &'static str {
        match self {
            Factor::Stiffness => "stiffness",
            Factor::Mass => "mass",
            Factor::Length => "length",
            Factor::Fault => "fault",
            Factor::Body => "body",
        }
    }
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
    /// What varies in this trial: the factor of a one-at-a-time design, a
    /// variant's fault, a population's body; `None` in a grid.
    pub factor: Option<Factor>,
    /// The stiffness setting; `None` when the trial's stiffness is none of
    /// the paper's settings (a sweep's configuration).
    #[serde(default)]
    pub stiffness: Option<Stiffness>,
    /// The preset its configuration was made from (missing in records
    /// written before presets: `recommended`).
    #[serde(default)]
    pub preset: Preset,
    /// The configuration.
    pub config: TrialConfig,
    /// In a population study, who the drawn body truly is (the controller
    /// knows only the caregiver's estimate in `config.model`); `None`
    /// otherwise and in records written before studies recorded it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub person: Option<crate::body::Person>,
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
}
