//! The QP of Fig. 2 in three dimensions (Section III with d = 3), on a
//! [`SpatialModel`]'s linear model: the same cost (Eq. 7-9) and the same
//! constraints (Eq. 10-13), each of the two conic ones in the paper's
//! sampled form or exact. The decision variable is `u`, the change of the
//! effectors' equilibrium positions (stacked `3E`, m); each effector holds
//! one or more of the model's contact points ([`SpatialEffectors`]: a pad
//! as a patch of points), which move with it. With `Q = dq/dx_eq` and `F =
//! df/dx_eq` of the points (Eq. 17, 19) the predicted joint angles are `q +
//! Q S u` and the points' forces on the limb `f + F S u`; pad `e`'s
//! resultant `f_e` is the sum of its points'.
//!
//! - The step limit (Eq. 11): `s_j . u_e <= step` over directions `s_j`
//!   sampled on the unit sphere ([`SpatialStepLimit::Sampled`], the paper's),
//!   or `|u_e| <= step` as a second-order cone ([`SpatialStepLimit::Exact`]).
//! - The friction cone (Eq. 12), on each pad's resultant: `c_j . f_t,e <= mu
//!   N_e` over directions `c_j` around the pad's tangent circle
//!   ([`SpatialFriction::Pyramid`], the paper's `c_ij`, which lets the
//!   tangential force reach `mu N / cos(pi / k)` between its `k` facets), or
//!   `|f_t,e| <= mu N_e` as a second-order cone ([`SpatialFriction::Exact`]).
//! - The normal force (Eq. 13) on each pad's resultant, and every point of a
//!   patch compressive (its centre of pressure on its face).
//!
//! `N_e = -n_e . f_e` is pad `e`'s compressive normal force, `n_e` the limb
//! surface's outward normal (the mean of its points'). Whatever the solver
//! returns, the step commanded stays within the step limit: a failed solve
//! commands no step, a solved one is clipped to the limit's norm.
//!
//! Contents: [`params`] (the parameters and the two forms of each cone),
//! [`directions`] (the sampled directions), [`effectors`] (which points
//! each effector holds), `problem` (the QP's data at one state), `conic`
//! (Clarabel with second-order cones), [`controller`] (the step: the warm
//! active set, sequential QPs for the exact cones, Clarabel behind it),
//! [`monitor`] (the safety checks that have a meaning in space; `moments`
//! its external-moment check),
//! [`supervisor`] (the responses to their events: hold, retreat),
//! [`readings`] (what the controller reads, from a robot's measurements),
//! [`holding`] (whether a pose can be held at all), [`reach`] (whether a
//! task may begin: its start and goals held, stably).

pub mod controller;
pub mod directions;
pub mod effectors;
pub mod holding;
pub mod monitor;
pub mod params;
pub mod reach;
pub mod readings;
pub mod supervisor;

mod conic;
mod moments;
mod problem;
mod sensors;

use limb_model::SpatialModel;
use limb_model::spatial::DIM3;

/// The stall rule, shared with the planar supervisor.
pub use crate::safety::ProgressCheck;
pub use controller::{CONE_TOL, MAX_SQP_ITERATIONS, SpatialController, SpatialMethod};
pub use directions::{sphere_directions, tangent_basis};
pub use effectors::SpatialEffectors;
pub use holding::{SpatialHolding, spatial_holding};
pub use monitor::{SpatialMonitor, SpatialReading, SpatialReadings};
pub use params::{SpatialFriction, SpatialQpParams, SpatialStepLimit};
pub use reach::first_unreachable;
pub use readings::{patch_forces, pending_settling_m};
pub use supervisor::{SpatialMeasurement, SpatialSupervisor, SpatialTick};

use crate::controller::QpSolverUsed;
use crate::error::MpcError;
use crate::solver::QpStatus;
use crate::{Matrix, Vector};
use problem::Problem;

/// One solved step of the 3D QP.
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialStep {
    /// The change of the effectors' equilibrium positions commanded, m
    /// (stacked `3E`; zero when the solve failed).
    pub dx_eq: Vector,
    /// The predicted change of the joint angles `Q S dx_eq`, rad.
    pub dq_pred: Vector,
    /// The predicted forces of the contact points on the limb `f + F S
    /// dx_eq`, N (stacked `3n`).
    pub forces_pred_n: Vector,
    /// The predicted resultant of each effector's pad, N (stacked `3E`).
    pub pad_forces_pred_n: Vector,
    /// The solver's status (`Solved` for the active set's certified answer).
    pub status: QpStatus,
    /// Which solver gave the step.
    pub solver: QpSolverUsed,
    /// The step is the relaxed QP's (`SpatialQpParams::relax_on_failure`):
    /// the QP itself was infeasible, and the step goes as far back inside
    /// its soft constraints as the step limit allows.
    pub relaxed: bool,
    /// Clarabel's interior-point iterations, or the QPs the active set
    /// solved (one for the sampled forms; the sequential QPs for the exact
    /// cones).
    pub iterations: u32,
}

/// One step of the 3D QP with one effector per contact point, solved by
/// Clarabel set up for this step alone (and its relaxed QP when it is
/// infeasible and `params.relax_on_failure`): at joint angles `q` with forces on
/// the limb `forces_n` (stacked `3n`, N), effector stiffness `stiffness`
/// (`3n x 3n`, N/m), towards the joint change `dq_des` (rad). A controller
/// run step after step is [`SpatialController`], whose active set is
/// faster and whose effectors may hold patches.
pub fn solve_spatial_step(
    model: &SpatialModel,
    q: &Vector,
    stiffness: &Matrix,
    forces_n: &Vector,
    dq_des: &Vector,
    params: &SpatialQpParams,
) -> Result<SpatialStep, MpcError> {
    let effectors = SpatialEffectors::one_per_contact(model.num_contacts());
    let problem = Problem::new(model, &effectors, q, stiffness, forces_n, dq_des, params)?;
    Ok(solve_conic(&problem, params))
}

/// Clarabel on the QP, and on the relaxed QP when it is not solved and
/// `params.relax_on_failure` asks for it.
fn solve_conic(problem: &Problem, params: &SpatialQpParams) -> SpatialStep {
    let s = conic::solve(problem, params);
    if solved(s.status) || !params.relax_on_failure {
        return finish(problem, s.u, s.status, QpSolverUsed::Clarabel, s.iterations, false, params);
    }
    let r = conic::solve_relaxed(problem, params);
    finish(problem, r.u, r.status, QpSolverUsed::Clarabel, s.iterations + r.iterations, true, params)
}

fn solved(status: QpStatus) -> bool {
    matches!(status, QpStatus::Solved | QpStatus::AlmostSolved)
}

/// The step commanded from a solver's `u`: none unless solved and finite,
/// each effector's clipped to the step limit's norm, with its predictions.
fn finish(
    problem: &Problem,
    u: Vector,
    status: QpStatus,
    solver: QpSolverUsed,
    iterations: u32,
    relaxed: bool,
    params: &SpatialQpParams,
) -> SpatialStep {
    let step_limit_m = params.step_limit_m;
    let solved = solved(status);
    let mut dx_eq =
        if solved && u.iter().all(|v| v.is_finite()) { u } else { Vector::zeros(problem.c.len()) };
    for e in 0..problem.num_effectors() {
        let mut ue = dx_eq.fixed_rows_mut::<3>(DIM3 * e);
        let norm = ue.norm();
        if norm > step_limit_m {
            ue *= step_limit_m / norm;
        }
    }
    let solver = if solved { solver } else { QpSolverUsed::None };
    let mut pads = Vector::zeros(DIM3 * problem.num_effectors());
    for (e, pad) in problem.pads.iter().enumerate() {
        pads.fixed_rows_mut::<3>(DIM3 * e).copy_from(&pad.force_after(&dx_eq));
    }
    SpatialStep {
        dq_pred: &problem.dq_du * &dx_eq,
        forces_pred_n: problem.forces_after(&dx_eq),
        pad_forces_pred_n: pads,
        dx_eq,
        status,
        solver,
        iterations,
        relaxed: relaxed && solved,
    }
}
