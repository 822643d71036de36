//! A contact failing: its compressive normal force read below
//! [`SafetyParams::contact_min_normal_n`], less the sensing's band
//! ([`lost_below_n`]), for [`lost_ticks`] ticks in a row (at least
//! [`SafetyParams::contact_lost_ticks`], more where the stated sensing needs
//! them).

use crate::safety::checks::Alarms;
use crate::safety::checks::streak::Streak;
use crate::safety::event::SafetyEventKind;
use crate::safety::params::SafetyParams;

/// The reading below which a contact counts as failing, N:
/// `contact_min_normal_n - min(band, contact_min_normal_n / 2)`, with the
/// band `sqrt(2) b + sigmas sigma / sqrt(k)` of the stated sensing
/// ([`SafetyParams::sensor_noise`]: noise `sigma` and bias at most `b` on
/// each force axis, `k` = [`lost_ticks`]).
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
/// would exceed half the threshold (the realistic sensing: 3.18 N against
/// 5 N at its 8 ticks), the threshold is the midpoint between the two,
/// `contact_min_normal_n / 2`, which makes the worse of the two error
/// rates the smallest it can be, and [`lost_ticks`] counts as many ticks
/// as that midpoint needs.
pub fn lost_below_n(p: &SafetyParams) -> f64 {
    let n = &p.sensor_noise;
    let band = n.normal_bias_n() + n.sigmas * n.force_n / (lost_ticks(p) as f64).sqrt();
    p.contact_min_normal_n - band.min(p.contact_min_normal_n / 2.0)
}

/// Ticks in a row below [`lost_below_n`] before a contact counts as
/// failing: [`SafetyParams::contact_lost_ticks`], or more where the stated
/// sensing needs them for a pad held at the threshold to be reported lost
/// by noise alone no likelier than one reading beyond `sigmas` standard
/// deviations, `P = Phi(-sigmas)` (2.9e-7 at 5).
///
/// With the band unclipped (`sqrt(2) b + sigmas sigma / sqrt(k)` under half
/// the threshold `t`) the mean argument of [`lost_below_n`] gives that
/// bound for any `k`, so `contact_lost_ticks` stands. Clipped to the
/// midpoint `t / 2`, a pad held at `t` with the worst bias reads below it
/// with probability `q = Phi(-(t/2 - sqrt(2) b) / sigma)` each tick,
/// independently, so `k` in a row with `q^k`; the count is the smallest
/// `k` at which either bound holds: `k >= ln P / ln q`, or `k > (sigmas
/// sigma / (t/2 - sqrt(2) b))^2`, where the band unclips. At the realistic
/// sensing ([`crate::SensorNoise::REALISTIC`]) and the paper's 5 N, `q =
/// 13.9%` and `k = 8` (2.7 s at 3 Hz); with 4 N pads 12. Exact readings
/// keep `contact_lost_ticks` (2 by default: within 1 s).
///
/// The price is the delay: a separated pad is read below `t / 2` with
/// probability `1 - q'` each tick, `q' = Phi(-(t/2 - sqrt(2) b') / sigma)`
/// at its actual bias `b'`, and is reported after `(1 - p^k) / ((1 - p)
/// p^k)` ticks on average, `p = 1 - q'`: 8.2 ticks (2.7 s) without bias,
/// 17 (5.5 s) at the worst, with the realistic sensing. Where the bias
/// alone reaches the midpoint (`sqrt(2) b >= t / 2`, so `q >= 1/2`), no
/// count makes a held pad likelier to be read held than lost: the check
/// keeps `contact_lost_ticks` and cannot keep the bound, and an integrator
/// whose sensing is that coarse against `f_break` tares the sensor more
/// finely or raises `f_break`.
pub fn lost_ticks(p: &SafetyParams) -> usize {
    let stated = p.contact_lost_ticks.max(1);
    let n = &p.sensor_noise;
    let half = p.contact_min_normal_n / 2.0;
    let gap_n = half - n.normal_bias_n();
    let unclipped = |k: usize| n.normal_bias_n() + n.sigmas * n.force_n / (k as f64).sqrt() < half;
    if unclipped(stated) || gap_n <= 0.0 {
        return stated;
    }
    // The band is clipped only with noise here (without it `unclipped`
    // holds whenever `gap_n > 0`), so `q` is in (0, 1/2).
    let q = normal_cdf(-gap_n / n.force_n);
    let by_midpoint = (normal_cdf(-n.sigmas).ln() / q.ln()).ceil();
    let by_unclipping = ((n.sigmas * n.force_n / gap_n).powi(2)).floor() + 1.0;
    // Both finite and at least 1; as a count of ticks, far inside usize.
    (by_midpoint.min(by_unclipping) as usize).max(stated)
}

/// The standard normal distribution function, `Phi(z) = erfc(-z / sqrt(2)) / 2`.
fn normal_cdf(z: f64) -> f64 {
    0.5 * libm::erfc(-z / std::f64::consts::SQRT_2)
}

/// Each contact's count of ticks in a row below the smallest normal force,
/// with the threshold and the count its parameters give ([`lost_below_n`],
/// [`lost_ticks`]), worked out once.
#[derive(Debug, Clone)]
pub struct ContactCheck {
    low: Vec<Streak>,
    below_n: f64,
    ticks: usize,
}

impl ContactCheck {
    /// For `n` contacts, with the limits `p`.
    pub fn new(n: usize, p: &SafetyParams) -> Self {
        Self { low: vec![Streak::default(); n], below_n: lost_below_n(p), ticks: lost_ticks(p) }
    }

    /// Forget the history.
    pub fn reset(&mut self) {
        self.low.iter_mut().for_each(Streak::reset);
    }

    /// Contact `i`'s compressive normal force this tick, N.
    pub fn check(&mut self, i: usize, normal_n: f64, alarms: &mut Alarms<'_>) {
        if self.low[i].count(normal_n < self.below_n, self.ticks) {
            alarms.raise(i, SafetyEventKind::ContactLost { contact: i, normal_force_n: normal_n });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::safety::SensorNoise;
    use approx::assert_abs_diff_eq;
    use proptest::prelude::RngCore;
    use proptest::test_runner::{RngAlgorithm, TestRng};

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

    #[test]
    fn exact_or_fine_sensing_keeps_the_stated_count() {
        assert_eq!(lost_ticks(&params(SensorNoise::NONE)), 2);
        let fine = SensorNoise { force_n: 0.2, force_bias_n: 0.1, ..SensorNoise::REALISTIC };
        assert_eq!(lost_ticks(&params(fine)), 2);
    }

    /// The count at the midpoint against the probability it bounds,
    /// computed independently: a pad held at 5 N with the worst bias
    /// (sqrt(2) N along the normal), read with 1 N of Gaussian noise, is
    /// below 2.5 N with Phi(-1.0858) = 0.13878 (tables); eight such ticks
    /// in a row, 0.13878^8 = 1.37e-7, are under Phi(-5) = 2.87e-7 and seven,
    /// 9.9e-7, are not.
    #[test]
    fn coarse_sensing_counts_the_ticks_its_midpoint_needs() {
        let p = params(SensorNoise::REALISTIC);
        assert_eq!(lost_ticks(&p), 8);
        let q: f64 = 0.13878;
        assert!(q.powi(8) < 2.87e-7 && q.powi(7) > 2.87e-7);
        assert_abs_diff_eq!(normal_cdf(-(2.5 - 2f64.sqrt())), q, epsilon = 1e-5);
        assert_abs_diff_eq!(normal_cdf(-5.0), 2.8665e-7, epsilon = 1e-10);
        // The arm's 4 N pads: Phi(-(2 - sqrt 2)) = 0.2790, 0.2790^12 =
        // 2.2e-7 and 0.2790^11 = 8.0e-7.
        let arm = SafetyParams { contact_min_normal_n: 4.0, ..p.clone() };
        assert_eq!(lost_ticks(&arm), 12);
        // A stated count above the derived one stands.
        let more = SafetyParams { contact_lost_ticks: 10, ..p };
        assert_eq!(lost_ticks(&more), 10);
    }

    #[test]
    fn a_bias_past_the_midpoint_keeps_the_stated_count() {
        // 2.5 N pads: sqrt(2) * 1 N of bias alone passes 1.25 N.
        let p = SafetyParams { contact_min_normal_n: 2.5, ..params(SensorNoise::REALISTIC) };
        assert_eq!(lost_ticks(&p), 2);
        assert_eq!(lost_below_n(&p), 1.25);
    }

    /// A held pad's false reports and a separated pad's delay, simulated
    /// with Gaussian readings at the worst bias: at the derived count the
    /// held pad is reported in no window of a long run, and a separated one
    /// is reported.
    #[test]
    fn the_derived_count_separates_held_from_separated_readings() {
        let p = params(SensorNoise::REALISTIC);
        let (threshold, k) = (lost_below_n(&p), lost_ticks(&p));
        let mut rng = TestRng::deterministic_rng(RngAlgorithm::ChaCha);
        let mut uniform = move || ((rng.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
        // Box-Muller: one standard normal from two uniforms.
        let mut gaussian = move || (-2.0 * uniform().ln()).sqrt() * (std::f64::consts::TAU * uniform()).cos();
        let bias = 2f64.sqrt();
        let mut report = |true_n: f64, bias_n: f64, ticks: usize| {
            let mut s = Streak::default();
            (0..ticks).position(|_| s.count(true_n + bias_n + gaussian() < threshold, k))
        };
        assert_eq!(report(5.0, -bias, 200_000), None, "a held pad read as lost");
        assert!(report(0.0, bias, 2_000).is_some(), "a separated pad never reported");
    }
}
