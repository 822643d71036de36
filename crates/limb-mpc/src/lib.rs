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
//! - [`safety`]: limits on the measured state ([`SafetyParams`]), events
//!   ([`SafetyEvent`]) and the checks ([`SafetyMonitor`]).
//! - [`reachability`]: can a pose be held statically inside the
//!   constraints ([`Reachability`])?
//! - [`supervisor`]: [`Supervisor`], the controller, a task and the safety
//!   checks in one per-tick call: the way to run the controller on a robot.
//! - [`identification`]: the limb's gravity moments from measured forces
//!   ([`GravityEstimator`], recursive least squares).
//! - [`error`]: the crate's error type, [`MpcError`].

pub mod active_set;
pub mod controller;
pub mod error;
pub mod identification;
pub mod params;
pub mod qp;
pub mod quasistatic;
pub mod reachability;
pub mod safety;
pub mod solver;
pub mod supervisor;
pub mod trajectory;

pub use controller::{Controller, MpcState, QpSolverUsed, StepResult, StepStatus};
pub use error::MpcError;
pub use identification::{EstimatorParams, GravityEstimator};
pub use params::{
    JointLimit, MAX_STEP_LIMIT_M, MpcParams, Preset, QpMethod, RECOMMENDED_FRICTION_RESERVE,
    RECOMMENDED_MIN_STABILITY_NM_PER_RAD,
};
pub use qp::{ConstraintFamily, ConstraintRow, CostTerms, QpData};
pub use reachability::{Holding, Reachability, Unreachable, UnreachableReason};
pub use safety::{
    Measurement, Prediction, ReachabilityPolicy, Response, SafetyEvent, SafetyEventKind, SafetyMonitor,
    SafetyParams, SafetyReadings, Sensor, SensorFault,
};
pub use supervisor::{Command, Mode, Outcome, Supervisor, SupervisorTick};
pub use trajectory::{
    Advance, FollowerOutput, FollowerParams, MAX_WAYPOINTS, Task, TaskCommand, TaskPhase, Trajectory,
    WaypointFollower,
};

pub use limb_model::{Matrix, Vector};
