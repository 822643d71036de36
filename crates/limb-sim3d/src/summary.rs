//! What a 3D trial measured ([`SpatialTrialSummary`]) and the comparison
//! of the paper's sampled friction pyramid with the controller's cones
//! ([`ConeComparison`]).

use limb_model::Vector;
use limb_model::spatial::DIM3;
use limb_mpc::spatial::SpatialReadings;
use limb_mpc::{SafetyEvent, SafetyEventKind};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// What a 3D trial measured. Its default is a trial that has measured
/// nothing yet (no step, no force, nothing reached), where a trial's
/// summary starts.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SpatialTrialSummary {
    /// The lift reached the goal (within the follower's goal threshold)
    /// before its timeout.
    pub reached: bool,
    /// The lift, the hold and the return all ended.
    pub completed: bool,
    /// How long the lift took, s.
    pub lift_s: Option<f64>,
    /// How long the return took, s.
    pub return_s: Option<f64>,
    /// The largest joint error from the goal when the lift ended (or timed
    /// out), rad; none if it did neither (refused, stopped).
    pub goal_error_rad: Option<f64>,
    /// The largest joint error from the start at the end, rad (none if
    /// refused).
    pub final_error_rad: Option<f64>,
    /// The largest compressive normal force of a pad at any physics step
    /// after settling, N.
    pub max_normal_force_n: f64,
    /// The smallest, N (none before any step).
    pub min_normal_force_n: Option<f64>,
    /// The largest slip of a pad on its link, m.
    pub max_slip_m: f64,
    /// A pad was off the limb ([`crate::trial::CONTACT_LOST_BELOW_N`] for
    /// [`crate::trial::CONTACT_LOST_STEPS`]).
    pub contact_lost: bool,
    /// Both were at once.
    pub dropped: bool,
    /// Control steps taken.
    pub control_steps: usize,
    /// Steps the active set answered.
    pub active_set_steps: usize,
    /// Steps that commanded nothing (the QP failed).
    pub failed_steps: usize,
    /// Simulated time, s.
    pub duration_s: f64,
    /// The first safety event, if the supervisor stopped the lift.
    pub safety_stop: Option<SafetyEventKind>,
    /// Every event the supervisor raised, with the response it took
    /// (`limb_mpc::spatial::SpatialSupervisor::events`).
    #[serde(default)]
    pub events: Vec<SafetyEvent>,
    /// The supervisor's checks' extreme readings over the trial's ticks:
    /// each statistic's largest (the stability's least), what a rule that
    /// sets a limit from healthy lifts reads.
    #[serde(default)]
    pub extremes: SpatialReadings,
    /// How far the limb's true joint coordinates (the world's: at every
    /// physics step where its interval gives them,
    /// `SpatialInterval::joint_angles_rad`, and `World::joint_angles` at
    /// each tick) went past the controller's joint ranges (Eq. 10's), at
    /// most, rad (0: never). None in records written before it was
    /// measured.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint_range_excess_rad: Option<f64>,
    /// The task was refused before the lift (the limb never taken): the
    /// supervisor found its start or its goal one the limb cannot rest at
    /// (`limb_mpc::spatial::first_unreachable`; the reason is its event).
    pub refused: bool,
    /// The sampled pyramid against the controller's cones, step by step
    /// (when `compare_pyramid_facets` asks for it).
    pub pyramid: Option<ConeComparison>,
}

/// The paper's sampled friction pyramid against the controller's own cone
/// form on the same states ([`crate::SpatialTrialConfig::compare_pyramid_facets`]).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ConeComparison {
    /// Steps both forms solved.
    pub steps: usize,
    /// The largest difference of their commands, m (the largest
    /// coordinate of any effector's).
    pub largest_difference_m: f64,
    /// Steps on which the pyramid's predicted force of some pad leaves the
    /// true cone `|f_t| <= mu N` (by more than a millionth of `mu N`).
    pub steps_outside: usize,
    /// The largest `|f_t| / (mu N)` of a pad's predicted force under the
    /// pyramid (at most `1 / cos(pi / k)` for `k` facets).
    pub largest_ratio_over_mu: f64,
}

impl ConeComparison {
    /// Count one step: the two commands and the pyramid's predicted pad
    /// forces (stacked `3E`) with each pad's outward unit normal.
    pub(crate) fn add(
        &mut self,
        ours: &Vector,
        pyramid: &Vector,
        pad_forces_n: &Vector,
        normals: &[Vector3<f64>],
        mu: f64,
    ) {
        self.steps += 1;
        self.largest_difference_m = self.largest_difference_m.max((ours - pyramid).amax());
        let mut outside = false;
        for (e, n) in normals.iter().enumerate() {
            let f: Vector3<f64> = pad_forces_n.fixed_rows::<3>(DIM3 * e).into_owned();
            let normal = -n.dot(&f);
            let tangential = (f + n * normal).norm();
            let ratio = tangential / (mu * normal.max(f64::MIN_POSITIVE));
            self.largest_ratio_over_mu = self.largest_ratio_over_mu.max(ratio);
            outside |= ratio > 1.0 + 1e-6;
        }
        self.steps_outside += usize::from(outside);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_comparison_counts_forces_outside_the_true_cone() {
        // A pad under the limb (outward normal -y) pressed with 10 N: 6 N
        // sideways is 1.2 mu N at mu 0.5, 4 N is inside.
        let normals = [Vector3::new(0.0, -1.0, 0.0)];
        let mut c = ConeComparison::default();
        let (a, b) = (Vector::from_row_slice(&[0.001, 0.0, 0.0]), Vector::from_row_slice(&[0.0, 0.003, 0.0]));
        c.add(&a, &b, &Vector::from_row_slice(&[6.0, 10.0, 0.0]), &normals, 0.5);
        c.add(&a, &a, &Vector::from_row_slice(&[0.0, 10.0, 4.0]), &normals, 0.5);
        assert_eq!((c.steps, c.steps_outside), (2, 1));
        assert!(
            (c.largest_ratio_over_mu - 1.2).abs() < 1e-12 && (c.largest_difference_m - 0.003).abs() < 1e-15
        );
    }
}
