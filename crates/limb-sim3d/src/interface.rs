//! [`World`]: what the 3D trial needs of a world, so that one trial
//! protocol (settle, lift, hold, return; the metrics) runs over any 3D
//! physics engine or a robot. [`SpatialWorld`] (Rapier 3D) implements it
//! here.
//!
//! A world is sensed at the controller's rate ([`World::sense`]); what
//! must be seen at the physics rate (a force peak between two ticks, a pad
//! off the limb for a few steps) comes back from each [`World::advance`] as
//! the interval's per-step values ([`SpatialInterval`]), from which the trial's one
//! implementation of the metrics reads.

use limb_model::Vector;

use crate::error::{Sim3dError, config_err};
use crate::world::{JOINT_COORDINATES, SpatialSensed, SpatialWorld};

/// What happened between two controller ticks, step by step at the
/// world's own rate: each physics step's truth about the pads, what the
/// trial's metrics read, stored flat (step after step, a value per pad) so
/// that the physics loop allocates nothing per step.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SpatialInterval {
    /// Values per step: the number of pads.
    pub pads: usize,
    /// Each pad's compressive normal force on the limb at each step, N.
    pub normal_force_n: Vec<f64>,
    /// How far each pad's face centre has moved on its link from where it
    /// started, at each step, m (slip).
    pub slip_m: Vec<f64>,
    /// The limb's joint coordinates at each step (the same count per step,
    /// in [`World::joint_angles`]' order), rad: what a joint's excursion
    /// past its range between two ticks is read from. Empty where the
    /// world cannot tell them at its own rate (a robot's driver); the trial
    /// then reads [`World::joint_angles`] at each tick alone.
    pub joint_angles_rad: Vec<f64>,
}

impl SpatialInterval {
    /// An empty interval of `pads` pads and `dofs` joint coordinates, with
    /// room for `steps` steps.
    pub fn with_capacity(pads: usize, dofs: usize, steps: usize) -> Self {
        Self {
            pads,
            normal_force_n: Vec::with_capacity(pads * steps),
            slip_m: Vec::with_capacity(pads * steps),
            joint_angles_rad: Vec::with_capacity(dofs * steps),
        }
    }

    /// How many steps it holds.
    pub fn steps(&self) -> usize {
        self.normal_force_n.len().checked_div(self.pads).unwrap_or(0)
    }

    /// Step `k`'s normal forces and slips, one per pad.
    pub fn step(&self, k: usize) -> (&[f64], &[f64]) {
        let r = k * self.pads..(k + 1) * self.pads;
        (&self.normal_force_n[r.clone()], &self.slip_m[r])
    }

    /// Step `k`'s joint coordinates, `dofs` of them, when the world gave
    /// them.
    pub fn joint_angles(&self, k: usize, dofs: usize) -> Option<&[f64]> {
        self.joint_angles_rad.get(k * dofs..(k + 1) * dofs)
    }

    /// Its layout is sound for `pads` pads and `dofs` joint coordinates:
    /// that many values per step, as many slips as forces, the joint
    /// coordinates of every step or none; else the error naming the field.
    pub fn check(&self, pads: usize, dofs: usize) -> Result<(), Sim3dError> {
        if !self.joint_angles_rad.is_empty() && self.joint_angles_rad.len() != dofs * self.steps() {
            return Err(config_err(
                "interval.joint_angles_rad",
                format!(
                    "needs {dofs} joint coordinates for each of the {} steps, or none; got {} values",
                    self.steps(),
                    self.joint_angles_rad.len()
                ),
            ));
        }
        if self.pads != pads {
            return Err(config_err("interval.pads", format!("the limb has {pads} pads, got {}", self.pads)));
        }
        if !self.normal_force_n.len().is_multiple_of(pads.max(1))
            || self.slip_m.len() != self.normal_force_n.len()
        {
            return Err(config_err(
                "interval",
                format!(
                    "needs {pads} normal forces and slips per step, got {} and {}",
                    self.normal_force_n.len(),
                    self.slip_m.len()
                ),
            ));
        }
        Ok(())
    }
}

/// A 3D world a trial can run in: the limb on its pads, sensed and
/// commanded at the controller's rate, in the units of [`SpatialSensed`]
/// (the joint coordinates of `SpatialModel::leg()`, rad; positions and
/// forces stacked `3n`, m and N).
pub trait World {
    /// Everything the controller needs, now (a robot's driver may fail to
    /// read its sensors: an error ends the trial).
    fn sense(&self) -> Result<SpatialSensed, Sim3dError>;
    /// Move the pads' equilibrium positions (stacked `3n`, m).
    fn set_equilibrium(&mut self, x_eq: &Vector) -> Result<(), Sim3dError>;
    /// Advance the world by `duration_s` of its time; return what happened
    /// in between.
    fn advance(&mut self, duration_s: f64) -> Result<SpatialInterval, Sim3dError>;
    /// The world's time, s.
    fn time_s(&self) -> f64;
    /// The limb's joint coordinates as the world knows them (a simulator's
    /// truth, a robot's best estimate), rad: what the trial's final error is
    /// measured by.
    fn joint_angles(&self) -> Vector;
}

impl World for SpatialWorld {
    fn sense(&self) -> Result<SpatialSensed, Sim3dError> {
        Ok(SpatialWorld::sense(self))
    }

    fn set_equilibrium(&mut self, x_eq: &Vector) -> Result<(), Sim3dError> {
        SpatialWorld::set_equilibrium(self, x_eq)
    }

    /// Physics steps of `dt_s` until `duration_s` has passed (rounded to a
    /// whole number of steps), each step's normal forces, slip and joint
    /// coordinates sampled.
    fn advance(&mut self, duration_s: f64) -> Result<SpatialInterval, Sim3dError> {
        let steps = (duration_s / self.config().dt_s).round();
        if !(steps.is_finite() && steps >= 0.0) {
            return Err(config_err(
                "duration_s",
                format!("must be finite and non-negative, got {duration_s}"),
            ));
        }
        let pads = self.num_pads();
        let mut out = SpatialInterval::with_capacity(pads, JOINT_COORDINATES, steps as usize);
        for _ in 0..steps as usize {
            self.step()?;
            for i in 0..pads {
                out.normal_force_n.push(self.normal_force_n(i));
                out.slip_m.push(self.slip_m(i));
            }
            out.joint_angles_rad.extend_from_slice(&self.joint_angles_now());
        }
        Ok(out)
    }

    fn time_s(&self) -> f64 {
        SpatialWorld::time_s(self)
    }

    fn joint_angles(&self) -> Vector {
        SpatialWorld::joint_angles(self)
    }
}

/// A world borrowed for a trial (so that its owner can inspect it after).
impl<W: World + ?Sized> World for &mut W {
    fn sense(&self) -> Result<SpatialSensed, Sim3dError> {
        (**self).sense()
    }

    fn set_equilibrium(&mut self, x_eq: &Vector) -> Result<(), Sim3dError> {
        (**self).set_equilibrium(x_eq)
    }

    fn advance(&mut self, duration_s: f64) -> Result<SpatialInterval, Sim3dError> {
        (**self).advance(duration_s)
    }

    fn time_s(&self) -> f64 {
        (**self).time_s()
    }

    fn joint_angles(&self) -> Vector {
        (**self).joint_angles()
    }
}
