//! # limb-mpc
//!
//! The controller of Chow & Kemp, "Robotic Repositioning of Human Limbs via
//! Model Predictive Control" (Section III-D, IV-A/B): a one-step MPC whose QP
//! (Fig. 2) chooses the change of the effectors' equilibrium positions, and
//! the waypoint follower that feeds it.
//!
//! Contents:
//! - [`params`]: [`MpcParams`], [`JointLimit`], the paper's defaults.
//! - [`noise`]: what an integrator states about its readings and its model
//!   ([`SensorNoise`], [`ModelUncertainty`]), which the controller's reserve
//!   and every safety check read.
//! - [`reserve`]: how far the QP's normal-force bounds stay inside the
//!   supervisor's limits for the sensing's sake ([`NormalForceReserve`]).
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
//! - [`observer`]: the supervisors' fixed-gain observer of the joint
//!   angles ([`AngleObserver`]).
//! - [`spatial`]: the QP in three dimensions on a
//!   [`limb_model::SpatialModel`], its step limit and friction cone sampled
//!   as in the paper or exact second-order cones, pads as patches of
//!   points, and its controller ([`spatial::SpatialController`]: the warm
//!   active set, Clarabel behind it).
//! - [`error`]: the crate's error type, [`MpcError`].
//!
//! ## Example
//!
//! The supervised controller lifting the paper's leg on the quasistatic
//! plant (a robot would send `command.x_eq()` to its effectors and measure
//! the state again):
//!
//! ```
//! use limb_model::{LimbModel, Stiffness, Vector};
//! use limb_mpc::quasistatic::QuasistaticPlant;
//! use limb_mpc::{Controller, FollowerParams, Measurement, MpcParams, Outcome, SafetyParams, Supervisor, Task};
//!
//! let (model, k) = (LimbModel::leg(), Stiffness::isotropic(2, 1000.0)?);
//! let start = Vector::from_row_slice(&[0.2, -0.1]);
//! let mut plant = QuasistaticPlant::at_rest(model.clone(), k.clone(), &start)?;
//! let controller = Controller::new(model, k, MpcParams::recommended())?;
//! let goal = Vector::from_row_slice(&[0.3, -0.05]);
//! let task = Task::lift_and_return(&start, &goal, 1.0, FollowerParams::default())?;
//! let mut sup = Supervisor::new(controller, task, SafetyParams::default())?;
//! for tick in 0..300 {
//!     let out = sup.tick(&Measurement::new(tick as f64 / 3.0, plant.state().clone()))?;
//!     if sup.is_done() {
//!         break;
//!     }
//!     plant.command(out.command.x_eq())?;
//! }
//! assert_eq!(sup.outcome(), &Outcome::Completed);
//! # Ok::<(), limb_mpc::MpcError>(())
//! ```

pub mod active_set;
pub mod controller;
mod distance;
pub mod error;
pub mod identification;
pub mod noise;
pub mod observer;
pub mod params;
pub mod qp;
pub mod quasistatic;
pub mod reachability;
pub mod reserve;
pub mod safety;
pub mod solver;
pub mod spatial;
pub mod supervisor;
pub mod trajectory;

pub use controller::{Controller, MpcState, QpSolverUsed, StepResult, StepStatus};
pub use error::MpcError;
pub use identification::{EstimatorParams, GravityEstimator};
pub use observer::AngleObserver;
pub use params::{
    JointLimit, MAX_STEP_LIMIT_M, MpcParams, Preset, QpMethod, RECOMMENDED_FRICTION_RESERVE,
    RECOMMENDED_MIN_STABILITY_NM_PER_RAD,
};
pub use qp::{ConstraintFamily, ConstraintRow, CostTerms, QpData};
pub use reachability::{Holding, Reachability, Unreachable, UnreachableReason};
pub use reserve::{ForceReserve, NormalForceReserve};
pub use safety::{
    Measurement, ModelUncertainty, Prediction, ReachabilityPolicy, Response, SafetyEvent, SafetyEventKind,
    SafetyMonitor, SafetyParams, SafetyReadings, Sensor, SensorFault, SensorNoise,
};
pub use solver::QpStatus;
pub use supervisor::{Command, Mode, Outcome, Supervisor, SupervisorTick};
pub use trajectory::{
    Advance, FollowerOutput, FollowerParams, MAX_WAYPOINTS, Task, TaskCommand, TaskPhase, Trajectory,
    WaypointFollower,
};

pub use limb_model::{Matrix, Vector};
