//! # limb-sim3d
//!
//! The paper's repositioning task in three dimensions: a Rapier 3D world of
//! a supine leg (`limb_model::SpatialModel::leg()`: a spherical hip, a
//! hinged knee) held from below by two box pads on Cartesian impedances,
//! and the trial of the 3D controller (`limb_mpc::spatial`) in it.
//!
//! Contents:
//! - [`config`]: [`SpatialWorldConfig`], the world's parameters.
//! - [`world`]: [`SpatialWorld`], built, stepped at the physics rate and
//!   sensed as a robot would.
//! - [`interface`]: [`World`], what the 3D trial needs of a world, so
//!   that the one trial protocol runs over any engine or a robot.
//! - [`spec`]: [`SpatialTrialConfig`], what one trial is.
//! - [`rig`]: [`SpatialRig`], the controller's view of the leg on its
//!   pads, and the supervisor a trial (or a robot) runs.
//! - [`sensing`]: [`sensing::WithSensorErrors`], a world read through a
//!   robot's imperfect sensors (noise, biases, latency).
//! - [`trial`]: [`run_spatial_trial`], the lift, hold and return of the
//!   planar trial.
//! - [`summary`]: what a trial measured, [`SpatialTrialSummary`].
//! - [`study`]: the 3D goal grid and Table I's design, a trial's
//!   [`study::SpatialRecord`] and the evaluation's criteria on it.
//! - [`fingerprint`]: the build whose code defines a 3D trial.
//! - [`records`]: the studies' records on disk, each stamped with the build
//!   that ran it, read for a report only when all are of this build.
//! - [`twins`]: a realistic-sensing trial against its twin with exact
//!   readings, and their counts.
//! - [`tuning`]: the 3D tuning runs, where a change is judged first.
//! - [`friction`]: the rule that chooses the 3D controller's friction
//!   coefficient on the 3D tuning set.
//! - [`recovery`]: the rule that chooses how fast the 3D controller
//!   brings a pad leaning beyond its cone back inside.
//! - [`candidates`]: what those rules share, harm no candidate avoids.
//! - [`angles`]: joint coordinates from the links' rotations.
//! - [`error`]: the crate's error type, [`Sim3dError`].
//! - `fixtures` (tests and the `test-support` feature): records made up
//!   for tests of what reads them.

pub mod angles;
pub mod candidates;
pub mod config;
pub mod error;
pub mod fingerprint;
#[cfg(any(test, feature = "test-support"))]
pub mod fixtures;
pub mod friction;
pub mod interface;
pub mod records;
pub mod recovery;
pub mod rig;
pub mod sensing;
pub mod spec;
pub mod study;
pub mod summary;
pub mod trial;
pub mod tuning;
pub mod twins;
pub mod world;

pub use config::{SpatialEffectorConfig, SpatialWorldConfig};
pub use error::Sim3dError;
pub use interface::{SpatialInterval, World};
pub use rig::{SpatialRig, holding_equilibrium};
pub use trial::{
    ConeComparison, SpatialTrialConfig, SpatialTrialSummary, run_spatial_trial, run_spatial_trial_in,
};
pub use world::{SLAB_THICKNESS_M, SpatialSensed, SpatialWorld};
