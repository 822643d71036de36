//! The tuning pages: how the measured settings and limits were chosen, on
//! tuning sets no reported study runs, written from what the tuning runs
//! counted (the runs themselves are the tuning front ends' and
//! `limb_sim::tuning`'s).
//!
//! - [`controller`]: the recommended controller's stability margins, friction
//!   reserve and light pads (docs/controller_tuning.md).
//! - [`rotation`]: the effectors' rotation, passive against servoed
//!   (docs/effector_rotation.md).
//! - [`safety`]: the supervisor's measured limits (docs/safety_tuning.md).

pub mod controller;
pub mod rotation;
pub mod safety;
