//! The controller's normal-force reserve ([`NormalForceReserve`]): how far
//! the QP's bounds of Eq. 13 stay inside the supervisor's limits, so that
//! the sensing's noise and bias alone do not carry the reading of a force
//! the controller holds at a bound across a limit; and where it comes from
//! ([`ForceReserve`]).

use limb_model::check;
use serde::{Deserialize, Serialize};

use crate::error::MpcError;
use crate::noise::SensorNoise;

/// Newtons kept between the QP's normal-force bounds (Eq. 13) and the
/// supervisor's thresholds on the same forces: the QP holds the predicted
/// compressive force `-N` within `[f_break + above_break_n, f_discomfort -
/// below_discomfort_n]` (not in the paper, whose bounds are the limits
/// themselves; zero in [`crate::MpcParams::default`]).
///
/// Without it a force the QP holds at a bound sits exactly on the
/// supervisor's threshold (`SafetyParams::contact_min_normal_n` is the
/// paper's `f_break`, the force limit its `f_discomfort`), so every other
/// noisy reading crosses it and the supervisor stops a lift the controller
/// is executing as planned. The reserve is a margin on the *readings* of
/// forces, as [`crate::MpcParams::friction_reserve`] is on the predicted
/// friction ratio: whether a pose can be held at all is still asked of
/// the pose itself with the limits ([`crate::Reachability`] does not apply
/// it).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NormalForceReserve {
    /// Kept above `f_break` (the contact-lost threshold), N.
    pub above_break_n: f64,
    /// Kept below `f_discomfort` (the force limit), N.
    pub below_discomfort_n: f64,
}

impl NormalForceReserve {
    /// No reserve: the QP's bounds are the limits (the paper's QP).
    pub const NONE: Self = Self { above_break_n: 0.0, below_discomfort_n: 0.0 };

    /// The reserve that readings with `noise` need under a supervisor whose
    /// contact check counts `contact_lost_ticks` ticks in a row
    /// (`SafetyParams::contact_lost_ticks`).
    ///
    /// Below `f_discomfort`: a normal force `n . f` is read with the
    /// sensor's noise (`sigma = noise.force_n` on each axis, independent
    /// from tick to tick, so `sigma` along any unit normal) and its bias (at
    /// most `b = noise.force_bias_n` on each axis, so at most `sqrt(2) b`
    /// along the normal, [`SensorNoise::normal_bias_n`]). The force limit
    /// trips on one tick, on the reading or on its extrapolation to the
    /// next tick `2 f_t - f_{t-1}` (`checks::force`),
    /// whose noise is `sqrt(5) sigma`. A force held at the QP's bound is
    /// read across the limit with at most the probability of one reading
    /// beyond `noise.sigmas` standard deviations when the bound is
    /// `sqrt(2) b + sigmas sqrt(5) sigma` below it: 12.6 N at the realistic
    /// sensing ([`SensorNoise::REALISTIC`]: 1 N of noise, 1 N of bias, 5
    /// sigmas).
    ///
    /// Above `f_break`: none; the contact check widens its own threshold by
    /// the same band instead ([`crate::safety::checks::contact::lost_below_n`]). The
    /// same rule here would keep `sqrt(2) b + sigmas sigma / sqrt(k)`
    /// (4.95 N at the realistic sensing and two ticks: `k` readings in a
    /// row `sigmas sigma / sqrt(k)` low are no likelier than one `sigmas
    /// sigma` low); on the tuning population
    /// (`examples/studies/population_tuning.toml`, realistic sensing) that
    /// turned 73 of its 95 contact-lost stops into 20 trials whose limb
    /// could not be placed at the start (the five lightest bodies, 47-58
    /// kg: a light limb's weight, shared by its pads as statics dictates,
    /// cannot load each of them that far above `f_break`), 21 more solver
    /// failures and 11 more move time-outs, for 5 more lifts reached.
    /// `contact_lost_ticks` is kept so that the reserve's signature does
    /// not change if a lower side is added.
    pub fn for_sensing(noise: &SensorNoise, contact_lost_ticks: usize) -> Self {
        let _ = contact_lost_ticks;
        Self {
            above_break_n: 0.0,
            below_discomfort_n: noise.normal_bias_n() + noise.sigmas * 5f64.sqrt() * noise.force_n,
        }
    }

    /// The QP's bounds on the compressive normal force, N: `[f_break +
    /// above, f_discomfort - below]`.
    pub fn bounds_n(&self, f_break_n: f64, f_discomfort_n: f64) -> (f64, f64) {
        (f_break_n + self.above_break_n, f_discomfort_n - self.below_discomfort_n)
    }

    /// Check both fields (finite, non-negative) and that the bounds they
    /// leave are not empty.
    pub fn validate(&self, f_break_n: f64, f_discomfort_n: f64) -> Result<(), MpcError> {
        check::all_non_negative(&[
            ("normal_force_reserve.above_break_n", self.above_break_n),
            ("normal_force_reserve.below_discomfort_n", self.below_discomfort_n),
        ])?;
        let (low, high) = self.bounds_n(f_break_n, f_discomfort_n);
        if low >= high {
            return Err(MpcError::InvalidParameter {
                field: "normal_force_reserve".into(),
                reason: format!(
                    "leaves no normal force between f_break_n + above_break_n ({low} N) and \
                     f_discomfort_n - below_discomfort_n ({high} N)"
                ),
            });
        }
        Ok(())
    }
}

/// Where the controller's [`NormalForceReserve`] comes from
/// ([`crate::MpcParams::normal_force_reserve`]).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ForceReserve {
    /// None: the QP's bounds are `f_break` and `f_discomfort` (the paper's
    /// QP; the default).
    #[default]
    None,
    /// From the sensing the supervisor is told
    /// ([`crate::SafetyParams::sensor_noise`]): [`NormalForceReserve::for_sensing`]
    /// with its noise and contact count, set when a
    /// [`crate::Supervisor`] takes the controller; a controller run on its
    /// own takes the supervisor's default sensing
    /// ([`SensorNoise::REALISTIC`], two ticks). Exact readings need none.
    FromSensing,
    /// These newtons, whatever the sensing.
    Fixed(NormalForceReserve),
}

impl ForceReserve {
    /// The reserve for readings with `noise` and a contact check of
    /// `contact_lost_ticks` ticks.
    pub fn resolve(&self, noise: &SensorNoise, contact_lost_ticks: usize) -> NormalForceReserve {
        match self {
            ForceReserve::None => NormalForceReserve::NONE,
            ForceReserve::FromSensing => NormalForceReserve::for_sensing(noise, contact_lost_ticks),
            ForceReserve::Fixed(r) => *r,
        }
    }

    /// The reserve of a controller run without a supervisor (its default
    /// sensing for [`ForceReserve::FromSensing`]).
    pub fn standalone(&self) -> NormalForceReserve {
        self.resolve(&SensorNoise::REALISTIC, DEFAULT_CONTACT_LOST_TICKS)
    }
}

/// The contact check's default count of ticks in a row,
/// [`crate::SafetyParams::contact_lost_ticks`] (its derivation is there).
pub const DEFAULT_CONTACT_LOST_TICKS: usize = 2;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn without_noise_or_bias_there_is_no_reserve() {
        let r = NormalForceReserve::for_sensing(&SensorNoise::NONE, 2);
        assert_eq!(r, NormalForceReserve::NONE);
    }

    #[test]
    fn the_reserve_keeps_a_held_force_inside_at_the_stated_band() {
        let noise = SensorNoise::REALISTIC;
        let r = NormalForceReserve::for_sensing(&noise, 2);
        // The worst-case bias along the normal plus the noise band of the
        // extrapolated reading, recomputed from the derivation's terms.
        let bias = (2.0f64).sqrt() * noise.force_bias_n;
        assert!((r.below_discomfort_n - bias - noise.sigmas * (5.0f64).sqrt() * noise.force_n).abs() < 1e-12);
        assert_eq!(r.above_break_n, 0.0);
        // Noisier sensors, a wider reserve.
        let noisy = SensorNoise { force_n: 2.0, ..noise };
        assert!(NormalForceReserve::for_sensing(&noisy, 2).below_discomfort_n > r.below_discomfort_n);
    }

    #[test]
    fn a_reserve_that_leaves_no_force_is_refused_by_name() {
        let r = NormalForceReserve { above_break_n: 80.0, below_discomfort_n: 70.0 };
        let err = r.validate(5.0, 150.0).unwrap_err().to_string();
        assert!(err.contains("normal_force_reserve"), "{err}");
        let neg = NormalForceReserve { above_break_n: -1.0, below_discomfort_n: 0.0 };
        assert!(neg.validate(5.0, 150.0).unwrap_err().to_string().contains("above_break_n"));
        assert!(NormalForceReserve::NONE.validate(5.0, 150.0).is_ok());
    }
}
