//! # limb-sim
//!
//! The physics world of Chow & Kemp's evaluation (Section IV-C to IV-E) in
//! Rapier 2D: a supine body on a platform, a ragdoll leg that is **not** the
//! controller's model, two compliant effectors driven at 1 kHz by a
//! Cartesian impedance law, the controller at 3 Hz, and the trial metrics.
//!
//! Contents:
//! - [`body`]: bodies drawn from anthropometric tables ([`BodyDistribution`]).
//! - [`ragdoll`]: [`RagdollConfig`], the paper's ragdoll leg and its trunk.
//! - [`config`]: [`WorldConfig`] (the limb, effectors, platform), validated.
//! - [`limb`]: the ragdoll as a `limb_model::LimbDescription`, a world
//!   from any description ([`WorldConfig::from_limb`]: 1-4 links, 1-3
//!   effectors), and the limbs the simulator knows by name ([`LimbPreset`]:
//!   the leg, the arm, leg3).
//! - [`interface`]: [`World`], what a trial needs of a world (any engine,
//!   a robot); [`SimWorld`] implements it.
//! - [`world`]: [`SimWorld`], the Rapier world and its 1 kHz step; sensing.
//! - [`trial`]: [`TrialConfig`], [`run_trial`], the time series and metrics.
//! - [`evaluation`]: what an evaluation counts: harm ([`evaluation::Harm`]),
//!   how a trial ended ([`evaluation::Outcome`]), true-body reachability,
//!   the fault study's criteria.
//! - [`env`](mod@env): [`LiftEnv`], a trial one controller tick at a time (for
//!   Gymnasium and other step-by-step users).
//! - [`faults`]: injected faults (an obstacle, a push, a person resisting,
//!   sensor bias, dropout, frozen readings, noise) as trial settings.
//! - [`paper`]: what the paper reports (Table I, the goal study's text).
//! - [`parse`]: strict TOML and JSON reading, errors naming the field.
//! - [`render`]: an RGB picture of the world, without any system library.
//! - [`sensing`]: [`SensorErrors`], how wrong and late a robot's readings
//!   are (a population study's realistic default).
//! - [`study`]: studies of many trials (the paper's evaluation), in
//!   parallel and resumable.
//! - [`tuning`]: the supervisor's measured limits read off tuning studies
//!   (every check measuring, none tripping) and judged with them enforcing.
//! - [`error`]: the crate's error type, [`SimError`].
//!
//! ## Example
//!
//! A short supervised lift in the physics world, its metrics and its time
//! series (`cargo run --release --example lift_leg` runs Goal 1 and plots
//! it):
//!
//! ```
//! use limb_sim::{TrialConfig, run_trial};
//!
//! let cfg = TrialConfig { goal_rad: vec![0.3, -0.05], hold_s: 0.5, settle_s: 0.5, ..TrialConfig::default() };
//! let result = run_trial(&cfg)?;
//! assert!(result.summary.success, "{:?}", result.summary.failure);
//! assert!(result.timeseries.iter().all(|row| row.normal_force_n.iter().all(|n| *n < 150.0)));
//! # Ok::<(), limb_sim::SimError>(())
//! ```
//!
//! Rapier's math types are glam; they are converted to nalgebra at this
//! crate's boundary, so the rest of the workspace sees nalgebra only.
//!
//! ## Joints: chosen by measurement
//!
//! The ragdoll's hip, knee and ankle can be impulse joints or multibody
//! (reduced-coordinate) joints ([`JointKind`]). Impulse joints hold the
//! links together with constraint impulses and can drift under load
//! (Rapier issues #379 and #719); multibody joints cannot separate by construction
//! but cost twice as much per step here. `tests/world.rs` measures the
//! anchor error of both; docs/world.md gives the numbers and the default
//! (impulse: ~2e-6 m of drift, twice as fast as multibody).

pub mod body;
mod chain;
pub mod config;
pub mod env;
pub mod error;
pub mod evaluation;
pub mod faults;
pub mod interface;
pub mod limb;
pub mod paper;
pub mod parse;
pub mod ragdoll;
pub mod render;
mod rng;
pub mod sensing;
pub mod study;
pub mod trial;
pub mod tuning;
pub mod world;

pub use body::{Body, BodyDistribution, Person};
pub use config::{
    EFFECTOR_SERVO_RATE_PER_S, EffectorConfig, EffectorRotation, JointKind, MIN_DT_S, WorldBox, WorldConfig,
};
pub use env::{EnvStep, LiftEnv, Observation, RewardTerms, SUCCESS_BONUS, Safety};
pub use error::{ParseError, ParseErrorKind, SimError};
pub use ragdoll::{HIP_CLEARANCE_M, RagdollConfig};

pub use faults::{Block, Faults, KneeMoment, Push, Window};
pub use interface::{Interval, World};
pub use limb::LimbPreset;
pub use sensing::SensorErrors;
pub use trial::{
    QpRecord, Stiffness, TickRow, TickStatus, TrialConfig, TrialPhase, TrialResult, TrialStatus,
    TrialSummary, TrueReach, run_trial, run_trial_in, run_trial_in_until, run_trial_recording_qps,
    run_trial_until, run_trial_with_progress, true_limb, true_limb_params, true_reachability,
};
pub use world::{LimbLoads, Sensed, SimWorld};
