//! Normal forces: above their contact's limit
//! ([`SafetyParams::max_normal_force_n`], or on course to pass it before the
//! next tick at the present rate), and changing faster than a tick's step
//! can change them ([`SafetyParams::max_force_rate_n_per_s`], widened by
//! the rate's noise, `sqrt(2) sigma_f / dt`).

use crate::noise::SensorNoise;
use crate::safety::checks::Alarms;
use crate::safety::event::SafetyEventKind;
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
    ///
    /// Above the limit now, or on course to pass it before the next tick:
    /// `f + max(0, r) dt > limit`. The prediction is not widened by the
    /// rate's noise (`sqrt(2) sigma_f / dt`, 4.2 N/s at 1 N and 3 Hz), unlike
    /// the rate check: it is what stops a force that rises a few newtons a
    /// tick into its limit before the level does, and the retreat that
    /// follows a stop lets the force rise further before it falls (the
    /// physics-rate peak runs 2-5 N above the tick's reading), which the harm
    /// margin of 5 N does not cover twice. The price is that the
    /// extrapolation `2 f_t - f_{t-1}` carries `sqrt(5) sigma_f` of noise:
    /// a force held a few newtons below its limit can be predicted across
    /// it. Widened by `sigmas` of the rate's noise, the population studies'
    /// harm by force rose from 3 trials to 9 (the stops it saved were of
    /// lifts at the limit that would have stayed within the margin).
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Whether contact 0 at `normal_n` rising at `rate` one 3 Hz tick after
    /// the last trips a 150 N limit.
    fn trips(normal_n: f64, rate: f64) -> bool {
        let mut alarms = Alarms::new(&[]);
        ForceCheck::new(vec![150.0]).check_limit(0, normal_n, rate, 1.0 / 3.0, &mut alarms);
        !alarms.finish().0.is_empty()
    }

    #[test]
    fn a_force_on_course_to_pass_its_limit_before_the_next_tick_trips() {
        // 146 N rising at 15 N/s extrapolates to 151 N; at 9 N/s to 149 N.
        assert!(trips(146.0, 15.0));
        assert!(!trips(146.0, 9.0));
        // Falling or steady below the limit: no prediction.
        assert!(!trips(149.9, 0.0) && !trips(149.9, -50.0));
        // A reading above the limit trips whatever its rate.
        assert!(trips(150.5, -100.0));
        // No rate on the first tick (dt 0): the level alone.
        let mut alarms = Alarms::new(&[]);
        ForceCheck::new(vec![150.0]).check_limit(0, 149.0, 1e6, 0.0, &mut alarms);
        assert!(alarms.finish().0.is_empty());
    }
}
