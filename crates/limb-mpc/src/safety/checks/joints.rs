//! Joint limits on the measured angles: a joint past one of the
//! controller's limits (`MpcParams::joint_limits`) by more than
//! [`SafetyParams::joint_limit_tolerance_rad`], widened by the noise of the
//! limit's value (`sqrt(2) sigma_q`: a relative angle is the difference of
//! two measured ones).

use crate::Vector;
use crate::params::JointLimit;
use crate::safety::checks::Alarms;
use crate::safety::event::SafetyEventKind;
use crate::safety::params::SafetyParams;

/// Raise an event, keyed by the limit's index, for each of `limits` that
/// the angles `q` are past.
pub fn check(limits: &[JointLimit], q: &Vector, p: &SafetyParams, alarms: &mut Alarms<'_>) {
    let q: Vec<f64> = q.iter().copied().collect();
    // The limit's value is a difference of at most two angles.
    let tol = p.joint_limit_tolerance_rad
        + p.sensor_noise.sigmas * std::f64::consts::SQRT_2 * p.sensor_noise.angle_rad;
    for (k, lim) in limits.iter().enumerate() {
        let v = lim.value(&q);
        let hit = if v > lim.max_rad + tol {
            Some((true, lim.max_rad))
        } else if v < lim.min_rad - tol {
            Some((false, lim.min_rad))
        } else {
            None
        };
        if let Some((upper, bound_rad)) = hit {
            alarms.raise(
                k,
                SafetyEventKind::JointLimit { limit: lim.name.clone(), upper, value_rad: v, bound_rad },
            );
        }
    }
}
