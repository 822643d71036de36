//! [`World`]: what a trial needs of a world, so that one trial protocol
//! (place, settle, lift, hold, return; the metrics; the faults) runs over
//! any physics engine or a robot. [`SimWorld`] (Rapier) implements it here;
//! the Python package runs the same protocol over any object with the
//! methods of [`World`] (a MuJoCo world, a robot's driver).
//!
//! A world is sensed at the controller's rate ([`World::sense`]); what must
//! be seen at the physics rate (a force peak between two ticks) comes back
//! from each [`World::advance`] as the interval's aggregates
//! ([`Interval`]).

use nalgebra::Vector2;

use crate::error::{SimError, config_err};
use crate::world::{LimbLoads, Sensed, SimWorld};

/// What happened between two controller ticks, at the world's own rate.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Interval {
    /// Largest compressive normal force of each effector on the limb at
    /// any physics step of the interval, N (in the frame of the link it
    /// holds).
    pub peak_normal_force_n: Vec<f64>,
    /// Smallest compressive normal force of each effector on the limb at
    /// any physics step of the interval, N.
    pub min_normal_force_n: Vec<f64>,
}

impl Interval {
    /// An interval that has seen nothing yet, for `n` effectors.
    pub fn empty(n: usize) -> Self {
        Self { peak_normal_force_n: vec![f64::NEG_INFINITY; n], min_normal_force_n: vec![f64::INFINITY; n] }
    }

    /// Take effector `i`'s normal force at one physics step into the
    /// aggregates.
    pub fn observe(&mut self, i: usize, normal_n: f64) {
        if let (Some(p), Some(m)) = (self.peak_normal_force_n.get_mut(i), self.min_normal_force_n.get_mut(i))
        {
            *p = p.max(normal_n);
            *m = m.min(normal_n);
        }
    }
}

/// A world a trial can run in: the limb on its effectors, sensed and
/// commanded at the controller's rate. Angles are absolute link angles from
/// the horizontal (rad), positions in the plane of the limb (m), forces
/// those of the effectors on the limb (N), as in [`Sensed`].
///
/// The capabilities a fault needs ([`World::set_loads`],
/// [`World::add_platform_block`]) are optional: a world without them
/// refuses a trial that asks for them, naming the fault.
pub trait World {
    /// Everything the controller and the logs need, now (a robot's
    /// driver may fail to read its sensors: an error ends the trial).
    fn sense(&self) -> Result<Sensed, SimError>;

    /// Move the effectors' equilibrium positions (one point per effector,
    /// m).
    fn set_equilibrium(&mut self, x_eq: &[Vector2<f64>]) -> Result<(), SimError>;

    /// Advance the world by `duration_s` of its time; return what happened
    /// in between.
    fn advance(&mut self, duration_s: f64) -> Result<Interval, SimError>;

    /// The link each effector holds.
    fn pad_links(&self) -> Vec<usize>;

    /// Each link's length, m (the true limb's: for the slip along a link).
    fn link_lengths_m(&self) -> Vec<f64>;

    /// Apply external loads on the limb (the fault study's push and knee
    /// moment) until changed. The default accepts only no load.
    fn set_loads(&mut self, loads: LimbLoads) -> Result<(), SimError> {
        if loads == LimbLoads::default() {
            Ok(())
        } else {
            Err(config_err("faults", "this world cannot apply loads to the limb (push, knee_moment)"))
        }
    }

    /// Put a block on the platform under the limb (the heel obstacle). The
    /// default refuses.
    fn add_platform_block(&mut self, _x_m: f64, _width_m: f64, _height_m: f64) -> Result<(), SimError> {
        Err(config_err("faults.block", "this world cannot place a block on its platform"))
    }

    /// The force the blocks exert on the limb now, N (0 without blocks).
    fn obstacle_force_n(&self) -> f64 {
        0.0
    }

    /// Outlines of the limb's segments and the effectors, for drawing
    /// (none by default).
    fn outlines(&self) -> Vec<Vec<Vector2<f64>>> {
        Vec::new()
    }

    /// The limb's true gravity moments, `[along, across]` per link, N m
    /// ([`SimWorld::gravity_moments_nm`]); empty when the world does not
    /// know them.
    fn gravity_moments_nm(&self) -> Vec<[f64; 2]> {
        Vec::new()
    }
}

impl World for SimWorld {
    fn sense(&self) -> Result<Sensed, SimError> {
        Ok(SimWorld::sense(self))
    }

    fn set_equilibrium(&mut self, x_eq: &[Vector2<f64>]) -> Result<(), SimError> {
        SimWorld::set_equilibrium(self, x_eq)
    }

    /// Physics steps of `dt_s` until `duration_s` has passed (rounded to a
    /// whole number of steps), the normal forces of each step's contact
    /// solver read into the interval.
    fn advance(&mut self, duration_s: f64) -> Result<Interval, SimError> {
        let steps = (duration_s / self.config().dt_s).round();
        if !(steps.is_finite() && steps >= 0.0) {
            return Err(config_err(
                "duration_s",
                format!("must be finite and non-negative, got {duration_s}"),
            ));
        }
        let mut out = Interval::empty(self.num_effectors());
        for _ in 0..steps as usize {
            self.step()?;
            for (i, f) in self.last_step_normal_forces_n().enumerate() {
                out.observe(i, f);
            }
        }
        Ok(out)
    }

    fn pad_links(&self) -> Vec<usize> {
        SimWorld::pad_links(self).to_vec()
    }

    fn link_lengths_m(&self) -> Vec<f64> {
        SimWorld::link_lengths_m(self).to_vec()
    }

    fn set_loads(&mut self, loads: LimbLoads) -> Result<(), SimError> {
        SimWorld::set_loads(self, loads)
    }

    fn add_platform_block(&mut self, x_m: f64, width_m: f64, height_m: f64) -> Result<(), SimError> {
        SimWorld::add_platform_block(self, x_m, width_m, height_m)
    }

    fn obstacle_force_n(&self) -> f64 {
        SimWorld::obstacle_force_n(self)
    }

    fn outlines(&self) -> Vec<Vec<Vector2<f64>>> {
        SimWorld::outlines(self)
    }

    fn gravity_moments_nm(&self) -> Vec<[f64; 2]> {
        SimWorld::gravity_moments_nm(self)
    }
}

/// A world borrowed for a trial (so that its owner can inspect it after).
impl<W: World + ?Sized> World for &mut W {
    fn sense(&self) -> Result<Sensed, SimError> {
        (**self).sense()
    }
    fn set_equilibrium(&mut self, x_eq: &[Vector2<f64>]) -> Result<(), SimError> {
        (**self).set_equilibrium(x_eq)
    }
    fn advance(&mut self, duration_s: f64) -> Result<Interval, SimError> {
        (**self).advance(duration_s)
    }
    fn pad_links(&self) -> Vec<usize> {
        (**self).pad_links()
    }
    fn link_lengths_m(&self) -> Vec<f64> {
        (**self).link_lengths_m()
    }
    fn set_loads(&mut self, loads: LimbLoads) -> Result<(), SimError> {
        (**self).set_loads(loads)
    }
    fn add_platform_block(&mut self, x_m: f64, width_m: f64, height_m: f64) -> Result<(), SimError> {
        (**self).add_platform_block(x_m, width_m, height_m)
    }
    fn obstacle_force_n(&self) -> f64 {
        (**self).obstacle_force_n()
    }
    fn outlines(&self) -> Vec<Vec<Vector2<f64>>> {
        (**self).outlines()
    }
    fn gravity_moments_nm(&self) -> Vec<[f64; 2]> {
        (**self).gravity_moments_nm()
    }
}
