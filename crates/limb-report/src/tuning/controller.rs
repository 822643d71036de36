//! docs/controller_tuning.md: the recommended controller's measured
//! settings (the leg's stability margin and friction reserve, the light
//! limbs' margins and smallest pad forces), each setting tried on its tuning
//! set and the value the rule chose against the code's.

use minijinja::context;
use serde::Serialize;

use crate::ReportError;
use crate::templates::render;

/// One setting tried on a tuning set, and how its trials ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Tried {
    /// The setting as the page shows it (`none`, `0.5`).
    pub setting: String,
    /// Trials that succeeded by the paper's criteria.
    pub succeeded: usize,
    /// Trials run.
    pub trials: usize,
    /// The largest normal force of any trial, N (`-` when none ran).
    pub peak: String,
    /// Trials stopped by the supervisor's contact check.
    pub contact_lost: usize,
}

/// One light limb's settings tried on its tuning set and the rule's choice.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LimbTried {
    /// The limb (`limb_sim::LimbPreset::name`).
    pub limb: String,
    /// Each setting, in the order tried.
    pub tried: Vec<Tried>,
    /// What the rule chose (`none` when nothing ran).
    pub rule: String,
    /// The most successes of any setting.
    pub best: usize,
    /// The code's value.
    pub now: String,
}

/// A constant: the rule's value and the code's, as the page prints them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Chosen {
    /// The constant's name in the code.
    pub name: String,
    /// What the rule chose.
    pub rule: String,
    /// The code's value.
    pub default: String,
}

/// The light limbs' sections: their stability margins and smallest pad
/// forces tried, and the code's values of the latter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Light {
    /// The light limbs' stability margins.
    pub light_margins: Vec<LimbTried>,
    /// The light limbs' smallest pad forces.
    pub light_pads: Vec<LimbTried>,
    /// The arm's smallest pad force in the code, N.
    pub arm_now: String,
    /// Leg3's, N (none: the paper's 5 N).
    pub leg3_now: Option<String>,
}

/// What the tuning runs counted for the page.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerTuning {
    /// The leg's stability margins tried.
    pub margins: Vec<Tried>,
    /// The leg's friction reserves tried.
    pub reserves: Vec<Tried>,
    /// The light limbs'.
    pub light: Light,
    /// Every constant the page chooses.
    pub chosen: Vec<Chosen>,
}

/// The page (docs/controller_tuning.md), of build `build` (the planar
/// fingerprint the tuning runs were made by).
pub fn controller_page(t: &ControllerTuning, build: &str) -> Result<String, ReportError> {
    render(
        "tuning/controller.md",
        context! {
            build => build,
            margins => t.margins,
            reserves => t.reserves,
            chosen => t.chosen,
            ..minijinja::Value::from_serialize(&t.light)
        },
    )
}

/// The light limbs' sections alone (what `tune_controller --light-pads`
/// prints).
pub fn light_sections(light: &Light) -> Result<String, ReportError> {
    render("tuning/light.md", light)
}
