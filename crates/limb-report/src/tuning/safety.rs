//! docs/safety_tuning.md: what the supervisor's checks read on the tuning
//! sets' healthy lifts, the MuJoCo tuning set's readings, the slip limit's
//! inward rule on the enforcing runs, and every measured default against
//! the rule's value.

use minijinja::context;
use serde::Serialize;

use super::controller::Chosen;
use crate::ReportError;
use crate::templates::render;

/// A tuning set's trials and those counted.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TuningSet {
    /// Trials run.
    pub trials: usize,
    /// Trials counted (succeeded, or succeeded without harm).
    pub counted: usize,
    /// Trials with a sensor event.
    pub sensor_events: usize,
}

/// One reading of the checks on the counted trials, beside its default
/// limit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Reading {
    /// What is read.
    pub what: String,
    /// Its extreme on the tuning set.
    pub set: String,
    /// Its extreme on the tuning population.
    pub population: String,
    /// The default limit it is held against.
    pub limit: String,
}

/// The MuJoCo tuning set's readings, from its records.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MujocoSet {
    /// The world's fingerprint.
    pub world: String,
    /// Its successful trials.
    pub trials: usize,
    /// The largest mismatch statistic, rad.
    pub mismatch: String,
    /// The longest time without progress, s.
    pub stall: String,
}

/// One enforcing run of a tuning set at a slip limit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SlipRun {
    /// The slip limit, m.
    pub limit: String,
    /// Which set, in which world.
    pub set: String,
    /// Trials counted.
    pub trials: usize,
    /// Trials stopped by the slip check.
    pub stops: usize,
    /// The largest overshoot of the true slip past the limit, m.
    pub overshoot: String,
}

/// What the tuning runs counted for the page.
#[derive(Debug, Clone, PartialEq)]
pub struct SafetyTuning {
    /// The tuning set.
    pub set: TuningSet,
    /// The tuning population.
    pub population: TuningSet,
    /// The checks' readings.
    pub readings: Vec<Reading>,
    /// The MuJoCo tuning set's (none: no records of this build).
    pub mujoco: Option<MujocoSet>,
    /// The enforcing runs at the default slip limit and one step above.
    pub slip: Vec<SlipRun>,
    /// Whether the MuJoCo tuning set's enforcing records are among them.
    pub mujoco_enforced: bool,
    /// The slip rule's step, mm.
    pub slip_step_mm: String,
    /// Every measured default against the rule.
    pub chosen: Vec<Chosen>,
    /// The external-moment default, set by a principle, N m.
    pub moment_default: String,
    /// The tuning population's reachable goals reached with the defaults.
    pub reached: usize,
    /// Its reachable goals.
    pub reachable: usize,
}

/// The page (docs/safety_tuning.md), of build `build`.
pub fn safety_page(t: &SafetyTuning, build: &str) -> Result<String, ReportError> {
    render(
        "tuning/safety.md",
        context! {
            build => build,
            slip_cm => format!("{}", 100.0 * limb_sim::trial::MAX_SLIP_M),
            criterion => limb_sim::trial::MAX_SLIP_M.to_string(),
            rule => limb_mpc::safety::MEASURED_LIMITS_RULE,
            set => t.set,
            population => t.population,
            readings => t.readings,
            mujoco => t.mujoco,
            slip => t.slip,
            mujoco_enforced => t.mujoco_enforced,
            slip_step_mm => t.slip_step_mm,
            chosen => t.chosen,
            moment_default => t.moment_default,
            reached => t.reached,
            reachable => t.reachable,
        },
    )
}
