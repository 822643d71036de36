//! [`World`]: what the 3D trial needs of a world, so that one trial
//! protocol (settle, lift, hold, return; the metrics) runs over any 3D
//! physics engine or a robot. [`SpatialWorld`] (Rapier 3D) implements it
//! here.
//!
//! A world is sensed at the controller's rate ([`World::sense`]); what
//! must be seen at the physics rate (a force peak between two ticks, a pad
//! off the limb for a few steps) comes back from each [`World::advance`] as
//! the interval's samples ([`SpatialInterval`]), from which the trial's one
//! implementation of the metrics reads.

use limb_model::Vector;

use crate::error::{Sim3dError, config_err};
use crate::world::{SpatialSensed, SpatialWorld};

/// One physics step's truth about the pads: what the trial's metrics read
/// at the physics rate.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PhysicsSample {
    /// Each pad's compressive normal force on the limb, N.
    pub normal_force_n: Vec<f64>,
    /// How far each pad's face centre has moved on its link from where it
    /// started, m (slip).
    pub slip_m: Vec<f64>,
}

/// What happened between two controller ticks, step by step at the
/// world's own rate.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SpatialInterval {
    /// One sample per physics step, in order.
    pub samples: Vec<PhysicsSample>,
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
    /// whole number of steps), each step's normal forces and slip sampled.
    fn advance(&mut self, duration_s: f64) -> Result<SpatialInterval, Sim3dError> {
        let steps = (duration_s / self.config().dt_s).round();
        if !(steps.is_finite() && steps >= 0.0) {
            return Err(config_err(
                "duration_s",
                format!("must be finite and non-negative, got {duration_s}"),
            ));
        }
        let pads = self.num_pads();
        let mut out = SpatialInterval { samples: Vec::with_capacity(steps as usize) };
        for _ in 0..steps as usize {
            self.step()?;
            out.samples.push(PhysicsSample {
                normal_force_n: (0..pads).map(|i| self.normal_force_n(i)).collect(),
                slip_m: (0..pads).map(|i| self.slip_m(i)).collect(),
            });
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
