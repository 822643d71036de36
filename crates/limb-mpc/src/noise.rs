//! What a robot integrator states about its readings and its model, from
//! which the checks' thresholds follow ([`SensorNoise`],
//! [`ModelUncertainty`]).

use limb_model::check;
use serde::{Deserialize, Serialize};

use crate::error::MpcError;

/// The standard deviation of each reading's noise, independent from tick to
/// tick (a sensor's datasheet, or its spread at rest), and the largest bias
/// of the force and angle readings. A constant bias cancels in every check
/// that compares a reading with its own baseline, except where the limb's
/// motion turns it (the external-moment check, whose band adds it); the two
/// that compare a force with a fixed threshold are kept clear of it, and of
/// the noise: the force
/// limit by the controller's reserve
/// ([`crate::NormalForceReserve::for_sensing`]), contact lost by its own
/// band ([`crate::safety::checks::contact::lost_below_n`]).
///
/// Each check that reads a noisy statistic widens its threshold by
/// [`SensorNoise::sigmas`] standard deviations of that statistic, computed
/// from these by first-order propagation through the statistic (its doc
/// says how). At 5 sigmas a Gaussian reading exceeds the band with
/// probability 5.7e-7, so a trial of ~200 ticks and a handful of
/// statistics is stopped by noise alone with a probability below 1e-3.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorNoise {
    /// Each joint angle, rad. Default 0.01 rad: a vision-based pose
    /// estimate of a limb (the population study's realistic sensing).
    pub angle_rad: f64,
    /// Each contact-force axis, N. Default 1 N: a wrist force-torque
    /// sensor with the arm's vibration.
    pub force_n: f64,
    /// Each contact-position coordinate (and centre of pressure), m. Default
    /// 1 mm: the pads' positions from the robot's kinematics and compliance.
    pub position_m: f64,
    /// The largest constant error of each contact-force axis, N (a force
    /// sensor's offset after taring). Default 1 N, the population study's
    /// realistic sensing. Read by the controller's normal-force reserve
    /// ([`crate::NormalForceReserve::for_sensing`]), the contact check and
    /// the external-moment check.
    pub force_bias_n: f64,
    /// The largest constant error of each joint angle, rad (a pose
    /// estimate's calibration). Default 0.01 rad, the population study's
    /// realistic sensing. Read by the external-moment check, where the
    /// residual's sensitivity to the angles changes as the limb moves.
    pub angle_bias_rad: f64,
    /// Width of every noise band, in standard deviations of its statistic.
    /// Default 5 (see the type's doc).
    pub sigmas: f64,
}

impl SensorNoise {
    /// The defaults: realistic sensing of a limb by a robot (the figures of
    /// each field's doc).
    pub const REALISTIC: Self = Self {
        angle_rad: 0.01,
        force_n: 1.0,
        position_m: 0.001,
        force_bias_n: 1.0,
        angle_bias_rad: 0.01,
        sigmas: 5.0,
    };

    /// Readings without noise (a simulator's own state), still with the
    /// default band width for whatever noise the world adds.
    pub const NONE: Self = Self {
        angle_rad: 0.0,
        force_n: 0.0,
        position_m: 0.0,
        force_bias_n: 0.0,
        angle_bias_rad: 0.0,
        sigmas: 5.0,
    };

    /// Check every field: finite and non-negative.
    pub fn validate(&self) -> Result<(), MpcError> {
        Ok(check::all_non_negative(&[
            ("safety.sensor_noise.angle_rad", self.angle_rad),
            ("safety.sensor_noise.force_n", self.force_n),
            ("safety.sensor_noise.position_m", self.position_m),
            ("safety.sensor_noise.force_bias_n", self.force_bias_n),
            ("safety.sensor_noise.angle_bias_rad", self.angle_bias_rad),
            ("safety.sensor_noise.sigmas", self.sigmas),
        ])?)
    }

    /// The largest bias of a force's component along any unit direction, N:
    /// at most `force_bias_n` on each of the two axes, so at most `sqrt(2)
    /// force_bias_n` along a normal, whatever the pad's orientation to the
    /// sensor's axes.
    pub fn normal_bias_n(&self) -> f64 {
        std::f64::consts::SQRT_2 * self.force_bias_n
    }

    /// The standard deviation of a rate `(r_t - r_{t-1}) / dt` of a reading
    /// with noise `sigma`: `sqrt(2) sigma / dt`.
    pub fn rate_sigma(sigma: f64, dt_s: f64) -> f64 {
        std::f64::consts::SQRT_2 * sigma / dt_s
    }
}

impl Default for SensorNoise {
    fn default() -> Self {
        Self::REALISTIC
    }
}

/// How far the controller's limb model may be from the limb, as fractions
/// of its own values: what the person's measurements (or the anthropometric
/// table they came from) are declared good for.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModelUncertainty {
    /// Each segment's mass, fraction. Default 0.15: the paper's model
    /// error in Table I (a mass off by 15% either way).
    pub mass_fraction: f64,
    /// Each segment's length and centre-of-mass distance, fraction.
    /// Default 0.15, as the mass (Table I).
    pub length_fraction: f64,
    /// The passive joint moments `h(q)`, fraction. Default 1: a mean
    /// curve over subjects (Riener & Edrich) says little of one person's,
    /// so only its order of magnitude is trusted.
    pub passive_fraction: f64,
}

impl ModelUncertainty {
    /// The defaults (Table I's 15% on masses and lengths).
    pub const TABLE_I: Self = Self { mass_fraction: 0.15, length_fraction: 0.15, passive_fraction: 1.0 };

    /// Check every field: finite and non-negative.
    pub fn validate(&self) -> Result<(), MpcError> {
        Ok(check::all_non_negative(&[
            ("safety.model_uncertainty.mass_fraction", self.mass_fraction),
            ("safety.model_uncertainty.length_fraction", self.length_fraction),
            ("safety.model_uncertainty.passive_fraction", self.passive_fraction),
        ])?)
    }

    /// The largest relative error of a gravity moment `g_a (m_j c_j + L_j
    /// sum m_k)`: every term is a mass times a length, each off by at most
    /// its fraction, so `(1 + mass)(1 + length) - 1`.
    pub fn gravity_fraction(&self) -> f64 {
        (1.0 + self.mass_fraction) * (1.0 + self.length_fraction) - 1.0
    }
}

impl Default for ModelUncertainty {
    fn default() -> Self {
        Self::TABLE_I
    }
}
