//! What the 3D monitor reads each tick ([`SpatialReading`]) and what its
//! checks read on the last sane one ([`SpatialReadings`]).

use serde::{Deserialize, Serialize};

use crate::Vector;
use crate::safety::monitor::Prediction;

/// The measured state of one tick.
#[derive(Debug, Clone, Copy)]
pub struct SpatialReading<'a> {
    /// Its time, s (advancing from tick to tick: the force rates'
    /// interval).
    pub t_s: f64,
    /// What the controller predicted of its last command (the angles
    /// `q + dq_pred` of that step), or that there is nothing to compare.
    pub prediction: Prediction<'a>,
    /// Joint coordinates, rad.
    pub q: &'a Vector,
    /// The contact points' forces on the limb (stacked `3n`), N.
    pub forces_n: &'a Vector,
    /// The centre of each effector's pad face (stacked `3E`), m.
    pub pads_m: &'a Vector,
    /// Where along its face each pad's force acts (from the face's centre,
    /// along its link towards the tip), m, when an F/T sensor gives it (a
    /// non-finite value: not measured that tick).
    pub pressure_along_m: Option<&'a [f64]>,
}

/// What the checks read on the last sane tick, each the statistic its
/// limit is compared with (for the largest readings a trial sees, and a
/// rule that sets a limit from them).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SpatialReadings {
    /// The mismatch window's largest change, rad (none: no prediction to
    /// compare).
    pub mismatch_rad: Option<f64>,
    /// The largest pad's drift from where the model holds it, m.
    pub slip_m: f64,
    /// The largest rate of change of a pad's normal force, N/s.
    pub force_rate_n_per_s: f64,
    /// The largest `|f_t| / N` of a pad in contact (its normal force above
    /// the contact check's floor).
    pub friction_ratio: f64,
    /// The measured state's stability, N m/rad (none: not checked).
    pub stability_nm_per_rad: Option<f64>,
    /// The external-moment check's change over its bound (none: not
    /// compared this tick).
    pub external_moment_ratio: Option<f64>,
}
