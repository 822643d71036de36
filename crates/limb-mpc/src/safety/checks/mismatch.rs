//! Model mismatch: the error of the controller's prediction (measured
//! angles less the angles it predicted of the last command), averaged over
//! [`SafetyParams::mismatch_ticks`], against its mean over the
//! [`SafetyParams::mismatch_baseline_ticks`] before (so that a wrong
//! model's steady bias cancels), beyond [`SafetyParams::max_mismatch_rad`]
//! widened by the statistic's noise ([`MismatchCheck::sigma_rad`]).

use std::collections::VecDeque;

use crate::Vector;
use crate::safety::checks::Alarms;
use crate::safety::event::SafetyEventKind;
use crate::safety::monitor::Prediction;
use crate::safety::params::SafetyParams;

/// The prediction errors of the window and its baseline, oldest first.
#[derive(Debug, Clone, Default)]
pub struct MismatchCheck {
    history: VecDeque<Vector>,
}

/// The change of a windowed statistic: the mean of the last `window`
/// entries less the mean of the `baseline` entries before them (so that a
/// steady offset, such as a wrong model's, cancels and a change does not),
/// at the component where it is largest: `(index, signed change)`. `None`
/// until `history` holds `window + baseline` entries.
fn window_change(history: &VecDeque<Vector>, window: usize, baseline: usize) -> Option<(usize, f64)> {
    if history.len() != window + baseline {
        return None;
    }
    let dim = history.front()?.len();
    // The first component whose change is largest (the first if none is
    // above zero).
    let (mut joint, mut largest, mut change) = (0, 0.0f64, 0.0);
    for j in 0..dim {
        let (mut base, mut recent) = (0.0, 0.0);
        for (k, e) in history.iter().enumerate() {
            if k < baseline {
                base += e[j];
            } else {
                recent += e[j];
            }
        }
        let diff = recent / window as f64 - base / baseline as f64;
        if j == 0 || diff.abs() > largest {
            joint = j;
            largest = largest.max(diff.abs());
            change = diff;
        }
    }
    Some((joint, change))
}

impl MismatchCheck {
    /// Forget the history (the window restarts).
    pub fn reset(&mut self) {
        self.history.clear();
    }

    /// The noise of the statistic, rad: each error `q - predicted_q` reads
    /// two noisy angle readings (the prediction starts from the last one),
    /// and the statistic is a mean over the window less a mean over the
    /// baseline: `sqrt(2) sigma_q sqrt(1/w + 1/b)`.
    pub fn sigma_rad(p: &SafetyParams) -> f64 {
        let widen = (1.0 / p.mismatch_ticks as f64 + 1.0 / p.mismatch_baseline_ticks as f64).sqrt();
        std::f64::consts::SQRT_2 * p.sensor_noise.angle_rad * widen
    }

    /// The measured angles `q` against `prediction`; returns the
    /// statistic (its magnitude) once the window is full.
    pub fn check(
        &mut self,
        q: &Vector,
        prediction: Prediction<'_>,
        p: &SafetyParams,
        alarms: &mut Alarms<'_>,
    ) -> Option<f64> {
        match prediction {
            Prediction::Angles(pq) => {
                // The oldest error, when the history is full, lends its storage.
                let full = self.history.len() >= p.mismatch_ticks + p.mismatch_baseline_ticks;
                let oldest = if full { self.history.pop_front() } else { None };
                let error = match oldest.filter(|e| e.len() == q.len()) {
                    Some(mut e) => {
                        e.copy_from(q);
                        e -= pq;
                        e
                    }
                    None => q - pq,
                };
                self.history.push_back(error);
                while self.history.len() > p.mismatch_ticks + p.mismatch_baseline_ticks {
                    self.history.pop_front();
                }
            }
            Prediction::Untrusted => {}
            Prediction::Restart => self.history.clear(),
        }
        let (joint, diff) = window_change(&self.history, p.mismatch_ticks, p.mismatch_baseline_ticks)?;
        let err = diff.abs();
        if let Some(bound) = p.max_mismatch_rad
            && err > bound + p.sensor_noise.sigmas * Self::sigma_rad(p)
        {
            alarms.raise(joint, SafetyEventKind::ModelMismatch { joint, error_rad: diff });
        }
        Some(err)
    }
}
