//! Normal forces: above their contact's limit
//! ([`SafetyParams::max_normal_force_n`], or on course to pass it before the
//! next tick at the present rate), and changing faster than a tick's step
//! can change them ([`SafetyParams::max_force_rate_n_per_s`], widened by
//! the rate's noise, `sqrt(2) sigma_f / dt`).

use crate::safety::checks::Alarms;
use crate::safety::event::SafetyEventKind;
use crate::safety::noise::SensorNoise;
use crate::safety::params::SafetyParams;

/// Each contact's normal-force limit.
#[derive(Debug, Clone)]
pub struct ForceCheck {
    limits_n: Vec<f64>,
}

impl ForceCheck {
    /// With each contact's limit, N.
    pub fn new(limits_n: Vec<f64>) -> Self {
        Self { limits_n }
    }

    /// Each contact's limit, N.
    pub fn limits_n(&self) -> &[f64] {
        &self.limits_n
    }

    /// Contact `i`'s normal force `normal_n` and its rate, N/s, `dt_s` after
    /// the last sane tick (0 on the first).
    pub fn check_limit(
        &self,
        i: usize,
        normal_n: f64,
        rate_n_per_s: f64,
        dt_s: f64,
        alarms: &mut Alarms<'_>,
    ) {
        let limit_n = self.limits_n[i];
        if normal_n > limit_n || normal_n + rate_n_per_s.max(0.0) * dt_s > limit_n {
            alarms
                .raise(i, SafetyEventKind::ForceAboveLimit { contact: i, normal_force_n: normal_n, limit_n });
        }
    }

    /// Contact `i`'s normal-force rate, N/s, `dt_s` after the last sane tick
    /// (`None` on the first: no rate's noise).
    pub fn check_rate(
        &self,
        i: usize,
        rate_n_per_s: f64,
        dt_s: Option<f64>,
        p: &SafetyParams,
        alarms: &mut Alarms<'_>,
    ) {
        // A rate of two noisy readings has sqrt(2) sigma_f / dt of noise.
        let noise = dt_s
            .map_or(0.0, |dt| p.sensor_noise.sigmas * SensorNoise::rate_sigma(p.sensor_noise.force_n, dt));
        if rate_n_per_s.abs() > p.max_force_rate_n_per_s + noise {
            alarms.raise(i, SafetyEventKind::ForceRate { contact: i, rate_n_per_s });
        }
    }
}
