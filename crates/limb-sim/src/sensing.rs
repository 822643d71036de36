//! [`SensorErrors`]: how wrong and how late a robot's readings are, drawn
//! per trial. A population study runs with
//! [`SensorErrors::realistic`] unless its file says otherwise; each trial's
//! biases and noise seed are drawn from its body's stream, and become the
//! trial's [`Faults`] sensor fields (so a saved trial replays them).

use serde::{Deserialize, Serialize};

use crate::error::{SimError, config_err};
use crate::faults::{Faults, MAX_LATENCY_TICKS};
use crate::rng::SimRng;
use limb_model::check;

/// Sensor errors of a population's trials. Unknown keys are errors;
/// missing keys take [`SensorErrors::realistic`]'s values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorErrors {
    /// Standard deviation of each force reading, per axis, N: a wrist
    /// force-torque sensor's noise with the arm's vibration (1 N).
    pub force_noise_n: f64,
    /// Each force axis's bias, drawn uniformly in `[-b, b]` per trial, N:
    /// a tare's drift over a lift (1 N).
    pub force_bias_n: f64,
    /// Standard deviation of each joint-angle reading, rad: a vision-based
    /// pose estimate's noise (0.01 rad, a camera-based pose estimate's).
    pub angle_noise_rad: f64,
    /// Each joint angle's bias, drawn uniformly in `[-b, b]` per trial, rad:
    /// a pose estimate's systematic error (0.01 rad).
    pub angle_bias_rad: f64,
    /// Standard deviation of each contact-position coordinate (and centre
    /// of pressure), m: the pads' positions from the robot's own kinematics
    /// and the pads' compliance (1 mm).
    pub contact_noise_m: f64,
    /// Controller ticks the readings are late: a pose pipeline running at
    /// the controller's 3 Hz delivers the last tick's estimate (1).
    pub latency_ticks: usize,
}

impl SensorErrors {
    /// The population study's default; each field's doc says where its
    /// figure comes from. None of them was chosen on an outcome.
    pub fn realistic() -> Self {
        Self {
            force_noise_n: 1.0,
            force_bias_n: 1.0,
            angle_noise_rad: 0.01,
            angle_bias_rad: 0.01,
            contact_noise_m: 0.001,
            latency_ticks: 1,
        }
    }

    /// Readings exactly as the simulator knows them.
    pub fn perfect() -> Self {
        Self {
            force_noise_n: 0.0,
            force_bias_n: 0.0,
            angle_noise_rad: 0.0,
            angle_bias_rad: 0.0,
            contact_noise_m: 0.0,
            latency_ticks: 0,
        }
    }

    /// Check every field: finite and non-negative, the latency within
    /// [`MAX_LATENCY_TICKS`].
    pub fn validate(&self) -> Result<(), SimError> {
        check::all_non_negative(&[
            ("sensing.force_noise_n", self.force_noise_n),
            ("sensing.force_bias_n", self.force_bias_n),
            ("sensing.angle_noise_rad", self.angle_noise_rad),
            ("sensing.angle_bias_rad", self.angle_bias_rad),
            ("sensing.contact_noise_m", self.contact_noise_m),
        ])?;
        if self.latency_ticks > MAX_LATENCY_TICKS {
            return Err(config_err(
                "sensing.latency_ticks",
                format!("at most {MAX_LATENCY_TICKS}, got {}", self.latency_ticks),
            ));
        }
        Ok(())
    }

    /// The noise these errors add and their biases' bounds, as the
    /// supervisor is told them (a robot integrator knows its sensors' spread
    /// and offset; each trial's biases themselves are unknown to it).
    pub fn noise(&self) -> limb_mpc::SensorNoise {
        limb_mpc::SensorNoise {
            angle_rad: self.angle_noise_rad,
            force_n: self.force_noise_n,
            position_m: self.contact_noise_m,
            force_bias_n: self.force_bias_n,
            angle_bias_rad: self.angle_bias_rad,
            ..limb_mpc::SensorNoise::REALISTIC
        }
    }

    /// Set `faults`' sensor fields to one draw of these errors from `rng`
    /// (the biases and the noise seed), leaving its other faults alone.
    pub(crate) fn apply(&self, faults: &mut Faults, rng: &mut SimRng) {
        let mut sym = |b: f64| b * (2.0 * rng.unit() - 1.0);
        // The leg's two effectors and two links (a population is of legs).
        let fb: Vec<f64> = (0..4).map(|_| sym(self.force_bias_n)).collect();
        faults.force_bias_n = (self.force_bias_n > 0.0).then_some(fb);
        faults.angle_bias_rad = (0..2).map(|_| sym(self.angle_bias_rad)).collect();
        faults.force_noise_n = [self.force_noise_n; 2];
        faults.angle_noise_rad = self.angle_noise_rad;
        faults.contact_noise_m = self.contact_noise_m;
        faults.latency_ticks = self.latency_ticks;
        faults.seed = rng.next_u64();
    }
}

impl Default for SensorErrors {
    fn default() -> Self {
        Self::realistic()
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

    use super::*;

    #[test]
    fn a_draw_is_within_the_bounds_and_reproducible() {
        let e = SensorErrors::realistic();
        let draw = |seed| {
            let mut f = Faults::default();
            e.apply(&mut f, &mut SimRng::new(seed, crate::rng::Stream::SensorErrors));
            f
        };
        let f = draw(7);
        assert_eq!(f, draw(7));
        assert_ne!(f, draw(8));
        assert!(f.force_bias_n.unwrap().iter().all(|b| b.abs() <= 1.0));
        assert!(f.angle_bias_rad.iter().all(|b| b.abs() <= 0.01));
        assert_eq!((f.force_noise_n, f.angle_noise_rad, f.latency_ticks), ([1.0, 1.0], 0.01, 1));
        let mut p = Faults::default();
        SensorErrors::perfect().apply(&mut p, &mut SimRng::new(7, crate::rng::Stream::SensorErrors));
        assert_eq!(Faults { seed: p.seed, ..Faults::default() }, p, "perfect sensing injects nothing");
    }

    #[test]
    fn bad_fields_are_named() {
        let bad = SensorErrors { angle_noise_rad: f64::NAN, ..SensorErrors::realistic() };
        assert!(bad.validate().unwrap_err().to_string().contains("sensing.angle_noise_rad"));
        let late = SensorErrors { latency_ticks: MAX_LATENCY_TICKS + 1, ..SensorErrors::realistic() };
        assert!(late.validate().unwrap_err().to_string().contains("sensing.latency_ticks"));
    }
}
