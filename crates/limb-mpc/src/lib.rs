//! # limb-mpc
//!
//! The controller of Chow & Kemp, "Robotic Repositioning of Human Limbs via
//! Model Predictive Control" (Section III-D, IV-A/B): a one-step MPC whose QP
//! (Fig. 2) chooses the change of the effectors' equilibrium positions, and
//! the waypoint follower that feeds it.
//!
//! Contents:
//! - [`params`]: [`MpcParams`], [`JointLimit`], the paper's defaults.
//! - [`qp`]: assembly of the QP data ([`QpData`]) from the linear model.
//! - [`active_set`]: the warm-started, KKT-certified active-set solve
//!   tried before Clarabel ([`QpMethod::WarmActiveSet`]).
//! - [`solver`]: the Clarabel problem with a fixed sparsity pattern, updated
//!   each step.
//! - [`controller`]: [`Controller::step`], its [`StepResult`] and the safe
//!   fallbacks.
//! - [`quasistatic`]: a quasistatic plant (the equilibrium solver) for
//!   closed-loop tests without physics.
//! - [`trajectory`]: waypoints, the [`WaypointFollower`] and chained [`Task`]s.
//! - [`error`]: the crate's error type, [`MpcError`].

pub mod active_set;
pub mod controller;
pub mod error;
pub mod params;
pub mod qp;
pub mod quasistatic;
pub mod solver;
pub mod trajectory;

pub use controller::{Controller, MpcState, QpSolverUsed, StepResult, StepStatus};
pub use error::MpcError;
pub use params::{
    JointLimit, MpcParams, QpMethod, RECOMMENDED_FRICTION_RESERVE, RECOMMENDED_MIN_STABILITY_NM_PER_RAD,
};
pub use qp::{ConstraintFamily, ConstraintRow, CostTerms, QpData};
pub use trajectory::{
    FollowerOutput, FollowerParams, Task, TaskCommand, TaskPhase, Trajectory, WaypointFollower,
};

pub use limb_model::{Matrix, Vector};
