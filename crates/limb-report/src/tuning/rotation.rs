//! docs/effector_rotation.md: the effectors' rotation, passive against
//! servoed, on the whole evaluation, each world with the default limits and
//! with its own (re-derived on the tuning set by `tune_safety`'s rule), and
//! which the default should be.

use minijinja::context;
use serde::Serialize;

use crate::ReportError;
use crate::templates::render;

/// The limits re-derived on the tuning set in one world.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WorldLimits {
    /// The effectors' rotation (`passive`, `servo`).
    pub rotation: String,
    /// The mismatch limit, rad.
    pub mismatch: String,
    /// The external-moment limit, N m.
    pub moment: String,
    /// The stall limit, s.
    pub stall: String,
}

/// One preset's evaluation in one world with one set of limits.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// Which limits (`default`, `own world's`).
    pub limits: String,
    /// The preset (`limb_mpc::Preset::name`).
    pub preset: String,
    /// The effectors' rotation.
    pub rotation: String,
    /// The goal study's successes, `n/N`.
    pub goals: String,
    /// Table I's, over the rows, `n/N`.
    pub table: String,
    /// The trials' mean slip, cm.
    pub mean_slip: String,
    /// The largest slip of any trial, cm.
    pub largest_slip: String,
    /// The trials' mean largest force, N.
    pub mean_force: String,
}

/// What the comparison counted.
#[derive(Debug, Clone, PartialEq)]
pub struct RotationComparison {
    /// Each world's own limits.
    pub limits: Vec<WorldLimits>,
    /// Every preset, world and set of limits.
    pub rows: Vec<Row>,
    /// Successes over both presets, `[limits][rotation]`: limits 0 the
    /// defaults, 1 each world's own; rotation 0 passive, 1 servo.
    pub totals: [[usize; 2]; 2],
    /// The default rotation (`limb_sim::EffectorConfig`'s), as the page
    /// names it.
    pub current: String,
    /// The rotation with more successes, each world with its own limits
    /// (none: a tie), and whether it is the default.
    pub better: Option<(String, bool)>,
}

/// The page (docs/effector_rotation.md).
pub fn rotation_page(c: &RotationComparison) -> Result<String, ReportError> {
    render(
        "tuning/rotation.md",
        context! {
            limits => c.limits,
            rows => c.rows,
            totals => c.totals,
            current => c.current,
            better => c.better.as_ref().map(|b| &b.0),
            better_is_current => c.better.as_ref().is_some_and(|b| b.1),
        },
    )
}
