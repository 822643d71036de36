//! Normal forces: above their contact's limit
//! ([`SafetyParams::max_normal_force_n`], or on course to pass it before the
//! next tick at the present rate beyond its noise), and changing faster than a tick's step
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
    /// the last sane tick (`None` on the first: no rate to go by).
    ///
    /// Above the limit now, or on course to pass it before the next tick:
    /// `f + max(0, r - k sigma_r) dt > limit`, with `sigma_r = sqrt(2)
    /// sigma_f / dt` the noise of a rate of two readings and `k` the
    /// monitor's `sigmas`. Only a rise beyond the rate's noise predicts a
    /// crossing: at 1 N of force noise and 3 Hz the rate's noise is 4.2 N/s,
    /// and the plain extrapolation `f + r dt = 2 f_t - f_{t-1}` carries
    /// `sqrt(5) sigma_f` of noise (2.2 N): a force held steady 4 N below its
    /// limit is predicted across it once in ~27 ticks, while the reading
    /// itself stays below. A rise hidden by the band (up to `k sqrt(2) sigma_f`, 7
    /// N at the defaults, in one tick) is caught by the level the tick after.
    pub fn check_limit(
        &self,
        i: usize,
        normal_n: f64,
        rate_n_per_s: f64,
        dt_s: Option<f64>,
        p: &SafetyParams,
        alarms: &mut Alarms<'_>,
    ) {
        let limit_n = self.limits_n[i];
        let ahead_n = dt_s.map_or(0.0, |dt| {
            let noise = p.sensor_noise.sigmas * SensorNoise::rate_sigma(p.sensor_noise.force_n, dt);
            (rate_n_per_s - noise).max(0.0) * dt
        });
        if normal_n > limit_n || normal_n + ahead_n > limit_n {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Whether contact 0 at `normal_n` rising at `rate` one 3 Hz tick after
    /// the last trips a 150 N limit, with the monitor told `noise`.
    fn trips(normal_n: f64, rate: f64, noise: SensorNoise) -> bool {
        let p = SafetyParams { sensor_noise: noise, ..SafetyParams::default() };
        let mut alarms = Alarms::new(&[]);
        ForceCheck::new(vec![150.0]).check_limit(0, normal_n, rate, Some(1.0 / 3.0), &p, &mut alarms);
        !alarms.finish().0.is_empty()
    }

    #[test]
    fn a_crossing_is_predicted_only_from_a_rise_beyond_the_rates_noise() {
        // 146 N rising at 15 N/s extrapolates to 151 N: with exact readings
        // that is a crossing; at 1 N of noise the rate's band is
        // 5 sqrt(2) 3 = 21.2 N/s, and a rise within it predicts nothing.
        assert!(trips(146.0, 15.0, SensorNoise::NONE));
        assert!(!trips(146.0, 15.0, SensorNoise::REALISTIC));
        // 140 N rising at 60 N/s: (60 - 21.2) / 3 = 12.9 N more, past 150.
        assert!(trips(140.0, 60.0, SensorNoise::REALISTIC));
        assert!(!trips(140.0, 50.0, SensorNoise::REALISTIC), "(50 - 21.2) / 3 = 9.6 N: 149.6 N");
        // A reading above the limit trips whatever its rate.
        assert!(trips(150.5, -100.0, SensorNoise::REALISTIC));
        // No rate on the first tick: the level alone.
        let mut alarms = Alarms::new(&[]);
        ForceCheck::new(vec![150.0]).check_limit(0, 149.0, 1e6, None, &SafetyParams::default(), &mut alarms);
        assert!(alarms.finish().0.is_empty());
    }
}
