//! A contact failing: its compressive normal force read below
//! [`SafetyParams::contact_min_normal_n`], less the sensing's band
//! ([`lost_below_n`]), for [`SafetyParams::contact_lost_ticks`] ticks in a
//! row.

use crate::safety::checks::Alarms;
use crate::safety::checks::streak::Streak;
use crate::safety::event::SafetyEventKind;
use crate::safety::params::SafetyParams;

/// The reading below which a contact counts as failing, N:
/// `contact_min_normal_n - min(band, contact_min_normal_n / 2)`, with the
/// band `sqrt(2) b + sigmas sigma / sqrt(k)` of the stated sensing
/// ([`SafetyParams::sensor_noise`]: noise `sigma` and bias at most `b` on
/// each force axis, `k = contact_lost_ticks`).
///
/// The controller holds every predicted normal force at or above
/// `f_break` (Eq. 13), which is `contact_min_normal_n` by default, so a
/// healthy lift runs with forces *at* the threshold whenever that bound is
/// active. Read along the normal, the bias is at most `sqrt(2) b` (any pad
/// orientation to the sensor's axes) and the noise `sigma`; `k` readings
/// in a row each below the threshold less `sqrt(2) b + sigmas sigma /
/// sqrt(k)` imply that their mean is, which noise alone does with the
/// probability of one reading beyond `sigmas` standard deviations
/// ([`crate::SensorNoise`]). With exact readings the band is 0 and the
/// check is the paper's `f_break` itself.
///
/// A separated pad (true force 0) is read at most `sqrt(2) b` plus noise,
/// so the band cannot be wider than the gap between the two: where it
/// would exceed half the threshold (the realistic sensing: 4.95 N against
/// 5 N), the sensing cannot tell a separated pad from one held at the
/// threshold at `sigmas`, and the threshold is the midpoint between the
/// two, `contact_min_normal_n / 2`, which makes the worse of the two error
/// rates the smallest it can be: per tick `Phi(-(t/2 - sqrt(2) b) /
/// sigma)` with the worst bias (13.9% at the realistic sensing, 0.6% with
/// none), to the power `k` for a stop (1.9%, 3.9e-5) or for a separated
/// pad's `k` ticks not all read as such. An integrator whose sensing is
/// that coarse against `f_break` raises `contact_lost_ticks` or lowers the
/// noise.
pub fn lost_below_n(p: &SafetyParams) -> f64 {
    let n = &p.sensor_noise;
    let ticks = p.contact_lost_ticks.max(1) as f64;
    let band = n.normal_bias_n() + n.sigmas * n.force_n / ticks.sqrt();
    p.contact_min_normal_n - band.min(p.contact_min_normal_n / 2.0)
}

/// Each contact's count of ticks in a row below the smallest normal force.
#[derive(Debug, Clone)]
pub struct ContactCheck {
    low: Vec<Streak>,
}

impl ContactCheck {
    /// For `n` contacts.
    pub fn new(n: usize) -> Self {
        Self { low: vec![Streak::default(); n] }
    }

    /// Forget the history.
    pub fn reset(&mut self) {
        self.low.iter_mut().for_each(Streak::reset);
    }

    /// Contact `i`'s compressive normal force this tick, N.
    pub fn check(&mut self, i: usize, normal_n: f64, p: &SafetyParams, alarms: &mut Alarms<'_>) {
        if self.low[i].count(normal_n < lost_below_n(p), p.contact_lost_ticks) {
            alarms.raise(i, SafetyEventKind::ContactLost { contact: i, normal_force_n: normal_n });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::safety::SensorNoise;
    use approx::assert_abs_diff_eq;

    fn params(noise: SensorNoise) -> SafetyParams {
        SafetyParams { sensor_noise: noise, ..SafetyParams::default() }
    }

    #[test]
    fn exact_readings_keep_the_threshold_itself() {
        let p = params(SensorNoise::NONE);
        assert_eq!(lost_below_n(&p), p.contact_min_normal_n);
    }

    #[test]
    fn a_narrow_band_moves_the_threshold_by_the_band() {
        // sqrt(2) * 0.1 + 5 * 0.2 / sqrt(2) = 0.849 N, under half of 5 N.
        let noise = SensorNoise { force_n: 0.2, force_bias_n: 0.1, ..SensorNoise::REALISTIC };
        let p = params(noise);
        let band = 2f64.sqrt() * 0.1 + 5.0 * 0.2 / 2f64.sqrt();
        assert_abs_diff_eq!(lost_below_n(&p), p.contact_min_normal_n - band, epsilon = 1e-12);
    }

    #[test]
    fn coarse_sensing_takes_the_midpoint_between_separated_and_held() {
        let p = params(SensorNoise::REALISTIC);
        assert_eq!(lost_below_n(&p), p.contact_min_normal_n / 2.0);
    }
}
