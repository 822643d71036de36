//! # limb
//!
//! Facade of the limb-mpc workspace: compliant repositioning of a human limb
//! with model predictive control (Chow & Kemp, "Robotic Repositioning of
//! Human Limbs via Model Predictive Control").
//!
//! - [`model`]: the planar serial-chain limb and its linearised quasistatic
//!   model ([`limb_model`]).
//! - [`mpc`]: the controller's QP and the waypoint follower ([`limb_mpc`]).
//! - [`sim`]: the Rapier world, trials and metrics ([`limb_sim`]).
//! - [`sim3d`]: the Rapier 3D world of the spatial leg and the 3D trial
//!   ([`limb_sim3d`]).
//! - [`report`]: the studies' pages, written from their records
//!   ([`limb_report`]).
//!
//! The README follows; its Rust examples are compiled and run as this
//! crate's doctests.
//!
#![doc = include_str!("../README.md")]

pub use limb_model as model;
pub use limb_mpc as mpc;
pub use limb_report as report;
pub use limb_sim as sim;
pub use limb_sim3d as sim3d;
pub use nalgebra;
