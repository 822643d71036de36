//! The external-moment checks' quasi-static gate, for the planar check and
//! the 3D one ([`crate::spatial`]): a tick is quasi-static when every
//! joint coordinate moves slower than
//! [`SafetyParams::quasi_static_speed_rad_per_s`] and every normal force
//! changes slower than [`SafetyParams::quasi_static_force_rate_n_per_s`],
//! each widened by `sigmas` of its rate's noise
//! ([`SensorNoise::rate_sigma`]: a rate is a difference of two readings
//! over `dt`). The first reading, and the first after one forgotten,
//! counts as not quasi-static.

use crate::Vector;
use crate::distance::max_abs_diff;
use crate::noise::SensorNoise;
use crate::safety::params::SafetyParams;

/// The last reading, and the speed bound of the last quasi-static tick.
#[derive(Debug, Clone, Default)]
pub(crate) struct QuasiStaticGate {
    /// Time, joint coordinates and normal forces of the last reading.
    prev: Option<(f64, Vector, Vec<f64>)>,
    /// The largest joint speed the latest quasi-static tick's reading
    /// allows (its measured speed plus its noise band, within the gate),
    /// rad/s.
    speed_bound: f64,
}

impl QuasiStaticGate {
    /// Forget everything (a new task).
    pub(crate) fn reset(&mut self) {
        self.prev = None;
        self.speed_bound = 0.0;
    }

    /// Forget the last reading (an insane tick): the next rate is measured
    /// from the next reading.
    pub(crate) fn forget_last(&mut self) {
        self.prev = None;
    }

    /// The largest joint speed the latest quasi-static tick allows, rad/s.
    pub(crate) fn speed_bound(&self) -> f64 {
        self.speed_bound
    }

    /// Read the tick at `t_s` with joint coordinates `q` and normal forces
    /// `normal`: whether it is quasi-static, from the last reading. The
    /// reading becomes the last.
    pub(crate) fn read(&mut self, params: &SafetyParams, t_s: f64, q: &Vector, normal: &[f64]) -> bool {
        let quasi = self.quasi_static(params, t_s, q, normal);
        match &mut self.prev {
            Some((t0, q0, n0)) if q0.len() == q.len() => {
                *t0 = t_s;
                q0.copy_from(q);
                n0.clear();
                n0.extend_from_slice(normal);
            }
            _ => self.prev = Some((t_s, q.clone(), normal.to_vec())),
        }
        quasi
    }

    fn quasi_static(&mut self, params: &SafetyParams, t_s: f64, q: &Vector, normal: &[f64]) -> bool {
        let Some((t0, q0, n0)) = &self.prev else { return false };
        let dt = t_s - t0;
        if dt <= 0.0 {
            return false;
        }
        let noise = &params.sensor_noise;
        let angle_band = noise.sigmas * SensorNoise::rate_sigma(noise.angle_rad, dt);
        let speed_gate = params.quasi_static_speed_rad_per_s + angle_band;
        let rate_gate = params.quasi_static_force_rate_n_per_s
            + noise.sigmas * SensorNoise::rate_sigma(noise.force_n, dt);
        let speed = max_abs_diff(q.as_slice(), q0.as_slice()) / dt;
        let rate = max_abs_diff(normal, n0) / dt;
        let quasi = speed <= speed_gate && rate <= rate_gate;
        if quasi {
            self.speed_bound = (speed + angle_band).min(speed_gate);
        }
        quasi
    }
}
