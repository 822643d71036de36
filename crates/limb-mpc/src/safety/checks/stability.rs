//! Static stability of the measured state: the smallest eigenvalue of the
//! potential's Hessian (`LimbModel::stability` of the controller's model at
//! the measured angles and forces) below
//! [`SafetyParams::min_measured_stability_nm_per_rad`] by more than its
//! noise ([`StabilityCheck::sigma`]) for [`SafetyParams::unstable_ticks`]
//! ticks.

use limb_model::{LimbModel, Pose, StabilityScratch, Stiffness};

use crate::Vector;
use crate::safety::checks::Alarms;
use crate::safety::checks::streak::Streak;
use crate::safety::event::SafetyEventKind;
use crate::safety::params::SafetyParams;

/// The count of ticks in a row below the margin.
#[derive(Debug, Clone, Default)]
pub struct StabilityCheck {
    unstable: Streak,
    /// The Eq. 16 matrices' storage, kept between ticks.
    scratch: StabilityScratch,
}

impl StabilityCheck {
    /// Forget the history.
    pub fn reset(&mut self) {
        self.unstable.reset();
    }

    /// The noise of the measured stability `l` at `(q, f)`, N m/rad, to
    /// first order: its change for a one-sigma change of each angle and each
    /// force axis (forward differences), added in quadrature.
    pub fn sigma(
        model: &LimbModel,
        stiffness: &Stiffness,
        p: &SafetyParams,
        q: &Vector,
        f: &Vector,
        l: f64,
    ) -> f64 {
        let noise = &p.sensor_noise;
        let mut var = 0.0;
        let mut add = |qq: &Vector, ff: &Vector, sigma: f64| {
            if sigma > 0.0
                && let Ok(v) = model.min_stability(qq, stiffness, ff)
            {
                var += (v - l).powi(2);
            }
        };
        for k in 0..q.len() {
            let mut qq = q.clone();
            qq[k] += noise.angle_rad;
            add(&qq, f, noise.angle_rad);
        }
        for k in 0..f.len() {
            let mut ff = f.clone();
            ff[k] += noise.force_n;
            add(q, &ff, noise.force_n);
        }
        var.sqrt()
    }

    /// The measured state (the pose of its angles `q`, its forces `f`);
    /// returns its stability when the model can compute it (the check is
    /// then counted, else its count restarts).
    pub fn check(
        &mut self,
        model: &LimbModel,
        stiffness: &Stiffness,
        pose: &Pose,
        f: &Vector,
        p: &SafetyParams,
        alarms: &mut Alarms<'_>,
    ) -> Option<f64> {
        let min = p.min_measured_stability_nm_per_rad?;
        let q = pose.q();
        match model.min_stability_at(pose, stiffness, f, &mut self.scratch) {
            Ok(l) => {
                // Below the margin by more than the reading's noise
                // (computed only then: it costs a few eigenvalues).
                let below =
                    l < min && l < min - p.sensor_noise.sigmas * Self::sigma(model, stiffness, p, q, f, l);
                if self.unstable.count(below, p.unstable_ticks) {
                    alarms.raise(0, SafetyEventKind::Unstable { stability_nm_per_rad: l });
                }
                Some(l)
            }
            Err(_) => {
                self.unstable.reset();
                None
            }
        }
    }
}
