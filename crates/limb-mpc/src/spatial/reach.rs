//! Whether a 3D task may begin ([`first_unreachable`]): the planar
//! supervisor's reachability check (`SafetyParams::reachability`) on the
//! poses a 3D task rests at, by [`spatial_holding`]. Two kinds of pose:
//!
//! - **The start**, where the limb is taken and where every retreat brings
//!   it back (and where it is held after a stop). No command of the
//!   controller precedes it, so it must be held in a stable equilibrium by
//!   the true limb, not only by the model: it is tested at both ends of the
//!   model's stated mass uncertainty (`SafetyParams::model_uncertainty`,
//!   fraction `u`: the true masses are the model's times `1 / (1 + u)` to
//!   `1 / (1 - u)`, Table I's design). A mass scale `s` is the model with
//!   gravity times `s`: every gravity moment is a mass times a length and
//!   scales with it, and so do the forces that balance it. With the forces
//!   scaling with gravity the potential's Hessian (Eq. 16 in 3D) is affine
//!   in `s` (the springs' `J^T K J` does not change, the gravity and force
//!   terms scale), so its least eigenvalue is concave in `s` and its least
//!   over the band is at one of its ends: two tests cover the band. The
//!   uncertainty of the lengths is not covered (it moves the pose's
//!   geometry, not a scale).
//! - **Each move's goal**: held by the model within the controller's limits
//!   and stable at the model's own masses. On the way there the monitor
//!   reads the measured state's stability every tick
//!   (`SafetyParams::min_measured_stability_nm_per_rad`) and a stop
//!   retreats to the start, so the goal needs no band of its own.
//!
//! "Stable" is the least-norm holding forces' stability (the forces the
//! pads are placed for) at least `SafetyParams::reachability_min_stability_nm_per_rad`
//! (default 0: the potential has a minimum there); `None` skips stability.
//! The friction cone is the controller's `mu` less
//! `SafetyParams::reachability_friction_reserve`. A pose no forces hold is
//! reported by the limit that binds: the normal bounds (Eq. 13) when forces
//! that only press would hold it, the cones (Eq. 12) otherwise. The path
//! between the poses is not tested: the monitor's checks watch it.

use limb_model::SpatialModel;

use super::controller::SpatialController;
use super::holding::{SpatialHolding, spatial_holding};
use super::params::SpatialQpParams;
use crate::Vector;
use crate::error::MpcError;
use crate::reachability::{Unreachable, UnreachableReason};
use crate::safety::SafetyParams;
use crate::trajectory::{Task, TaskPhase};

/// The first pose of `task` that `controller`'s limb cannot rest at within
/// `safety`'s reachability limits (see the module docs), or none: the task
/// may begin. The start is reported as phase 0 with no last reachable pose;
/// a goal as its phase, the pose before it (the start or the previous goal)
/// its last reachable one.
pub fn first_unreachable(
    controller: &SpatialController,
    task: &Task,
    safety: &SafetyParams,
) -> Result<Option<Unreachable>, MpcError> {
    safety.validate()?;
    let reserve = safety.reachability_friction_reserve;
    let qp = SpatialQpParams { mu: controller.params().mu * (1.0 - reserve), ..controller.params().clone() };
    let model = controller.model();
    let u = safety.model_uncertainty.mass_fraction;
    if u >= 1.0 {
        return Err(MpcError::InvalidParameter {
            field: "safety.model_uncertainty.mass_fraction".into(),
            reason: format!("must be below 1 for the start's mass band (1 / (1 - u)), got {u}"),
        });
    }
    let start = task.start_q().clone();
    let mut worst: Option<UnreachableReason> = None;
    for s in [1.0 / (1.0 + u), 1.0 / (1.0 - u)] {
        if let Some(reason) = why_not(controller, &scaled(model, s)?, &start, &qp, safety)? {
            worst = Some(worse(worst, reason));
        }
    }
    if let Some(reason) = worst {
        return Ok(Some(Unreachable {
            pose_rad: start.iter().copied().collect(),
            reason,
            last_reachable_rad: None,
            phase: 0,
        }));
    }
    let mut from = start;
    for (k, phase) in task.phases().iter().enumerate() {
        let TaskPhase::Move { goal } = phase else { continue };
        let to = Vector::from_column_slice(goal);
        if let Some(reason) = why_not(controller, model, &to, &qp, safety)? {
            return Ok(Some(Unreachable {
                pose_rad: goal.clone(),
                reason,
                last_reachable_rad: Some(from.iter().copied().collect()),
                phase: k,
            }));
        }
        from = to;
    }
    Ok(None)
}

/// The worse of two reasons at the band's ends: a pose that cannot be
/// held at all over one that is held unstably, the least stability of two.
fn worse(a: Option<UnreachableReason>, b: UnreachableReason) -> UnreachableReason {
    use UnreachableReason::Stability;
    match (a, b) {
        (None, b) => b,
        (Some(Stability { best_tried_nm_per_rad: x }), Stability { best_tried_nm_per_rad: y }) => {
            Stability { best_tried_nm_per_rad: x.min(y) }
        }
        (Some(Stability { .. }), b) => b,
        (Some(a), _) => a,
    }
}

/// `model` with its masses times `s` (its gravity times `s`).
fn scaled(model: &SpatialModel, s: f64) -> Result<SpatialModel, MpcError> {
    let g = model.gravity_mps2().map(|v| v * s);
    Ok(SpatialModel::new(model.links().to_vec(), model.contacts().to_vec(), g)?)
}

/// Why `model` cannot rest at `q` on `controller`'s pads within `qp` and
/// `safety`'s stability margin, or none.
fn why_not(
    controller: &SpatialController,
    model: &SpatialModel,
    q: &Vector,
    qp: &SpatialQpParams,
    safety: &SafetyParams,
) -> Result<Option<UnreachableReason>, MpcError> {
    let (effectors, stiffness) = (controller.effectors(), controller.stiffness());
    Ok(match spatial_holding(model, effectors, stiffness, q, qp)? {
        SpatialHolding::OutOfRange { joint } => {
            Some(UnreachableReason::JointLimit { limit: format!("joint{joint}") })
        }
        SpatialHolding::NoForces => {
            // Which limit binds: the normal bounds, if forces exist with
            // the pads only compressive (no least force, and a bound of a
            // billion newtons, beyond any pad); otherwise the cones.
            let pressing = SpatialQpParams { f_break_n: 0.0, f_discomfort_n: 1e9, ..qp.clone() };
            Some(if spatial_holding(model, effectors, stiffness, q, &pressing)?.is_holdable() {
                UnreachableReason::NormalBounds
            } else {
                UnreachableReason::FrictionCone
            })
        }
        SpatialHolding::Holdable { stability_nm_per_rad, .. } => safety
            .reachability_min_stability_nm_per_rad
            .filter(|margin| stability_nm_per_rad < *margin)
            .map(|_| UnreachableReason::Stability { best_tried_nm_per_rad: stability_nm_per_rad }),
    })
}
