//! A 3D world read through a robot's imperfect sensors
//! ([`WithSensorErrors`]): the planar population study's sensor errors
//! (`limb_sim::SensorErrors`: each reading's noise, each channel's bias,
//! the readings' latency) applied to what any [`World`] senses, so that
//! the 3D trial, in the Rapier world, in MuJoCo's or over a robot's
//! driver, sees what a robot's sensors would tell it ([`SimulatedSensing`]
//! in a trial's configuration).
//!
//! Per channel, as in the plane: each joint coordinate's reading is off by
//! a bias drawn once per trial, uniformly in `[-angle_bias_rad,
//! angle_bias_rad]`, plus independent Gaussian noise of
//! `angle_noise_rad` every reading; each force axis likewise with
//! `force_bias_n` and `force_noise_n`; each pad-position coordinate and
//! each centre-of-pressure coordinate with Gaussian noise of
//! `contact_noise_m`. The state read is the one of `latency_ticks`
//! advances ago (the oldest there is at the start); the clock and the
//! effectors' equilibrium positions, the robot's own command, are read as
//! they are now.

use std::cell::RefCell;
use std::collections::VecDeque;

use limb_model::Vector;
use limb_sim::SensorErrors;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::error::{Sim3dError, config_err};
use crate::interface::{SpatialInterval, World};
use crate::world::SpatialSensed;

/// A trial's simulated sensors: the errors and the seed of their draws
/// (the biases and every reading's noise), so that a saved trial replays
/// them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulatedSensing {
    /// The sensors' errors.
    pub errors: SensorErrors,
    /// The seed of their draws.
    pub seed: u64,
}

impl SimulatedSensing {
    /// The population study's realistic sensing
    /// (`SensorErrors::realistic`, each figure's source in its field's doc)
    /// drawn from `seed`.
    pub fn realistic(seed: u64) -> Self {
        Self { errors: SensorErrors::realistic(), seed }
    }

    /// Every field within its range, or the error naming it.
    pub fn validate(&self) -> Result<(), Sim3dError> {
        self.errors.validate().map_err(|e| match e {
            limb_sim::SimError::Config { field, reason } => Sim3dError::Config { field, reason },
            other => config_err("sensing", other.to_string()),
        })
    }
}

/// What the noise generator and the latency remember between readings.
#[derive(Debug)]
struct Draws {
    rng: ChaCha8Rng,
    /// The true states of the last `latency_ticks + 1` advances, oldest
    /// first.
    delayed: VecDeque<SpatialSensed>,
}

impl Draws {
    fn normal(&mut self) -> f64 {
        self.rng.sample(StandardNormal)
    }
}

/// `world` sensed through `errors` ([`SimulatedSensing`]); commands,
/// advances, the clock and the truth ([`World::joint_angles`]) pass
/// through.
#[derive(Debug)]
pub struct WithSensorErrors<W> {
    world: W,
    errors: SensorErrors,
    /// Each joint coordinate's bias, rad.
    angle_bias_rad: Vec<f64>,
    /// Each force axis's bias (stacked like `SpatialSensed::forces_n`), N.
    force_bias_n: Vec<f64>,
    draws: RefCell<Draws>,
}

impl<W: World> WithSensorErrors<W> {
    /// `world` read through `sensing`, its biases drawn now (one per
    /// joint coordinate and per force axis of the world's first reading).
    pub fn new(world: W, sensing: &SimulatedSensing) -> Result<Self, Sim3dError> {
        sensing.validate()?;
        let now = world.sense()?;
        let mut rng = ChaCha8Rng::seed_from_u64(sensing.seed);
        let e = sensing.errors;
        let mut symmetric = |b: f64, n: usize| -> Vec<f64> {
            (0..n).map(|_| b * (2.0 * rng.random::<f64>() - 1.0)).collect()
        };
        let angle_bias_rad = symmetric(e.angle_bias_rad, now.q.len());
        let force_bias_n = symmetric(e.force_bias_n, now.forces_n.len());
        Ok(Self {
            world,
            errors: e,
            angle_bias_rad,
            force_bias_n,
            draws: RefCell::new(Draws { rng, delayed: VecDeque::from([now]) }),
        })
    }

    /// The world read through the sensors.
    pub fn inner(&self) -> &W {
        &self.world
    }

    /// The biases drawn: each joint coordinate's (rad) and each force
    /// axis's (N).
    pub fn biases(&self) -> (&[f64], &[f64]) {
        (&self.angle_bias_rad, &self.force_bias_n)
    }
}

impl<W: World> World for WithSensorErrors<W> {
    /// The state of `latency_ticks` advances ago, biased and noisy; the
    /// clock and the equilibrium positions now.
    fn sense(&self) -> Result<SpatialSensed, Sim3dError> {
        let now = self.world.sense()?;
        let mut draws = self.draws.borrow_mut();
        let mut r = draws.delayed.front().cloned().unwrap_or_else(|| now.clone());
        r.t_s = now.t_s;
        r.x_eq = now.x_eq;
        let e = &self.errors;
        let mut add = |values: &mut [f64], sd: f64, bias: &[f64]| {
            for (k, v) in values.iter_mut().enumerate() {
                *v += bias.get(k).copied().unwrap_or(0.0);
                if sd > 0.0 {
                    *v += sd * draws.normal();
                }
            }
        };
        add(r.q.as_mut_slice(), e.angle_noise_rad, &self.angle_bias_rad);
        add(r.forces_n.as_mut_slice(), e.force_noise_n, &self.force_bias_n);
        add(r.contact_m.as_mut_slice(), e.contact_noise_m, &[]);
        add(&mut r.pressure_offsets_m, e.contact_noise_m, &[]);
        add(&mut r.pressure_along_m, e.contact_noise_m, &[]);
        Ok(r)
    }

    fn set_equilibrium(&mut self, x_eq: &Vector) -> Result<(), Sim3dError> {
        self.world.set_equilibrium(x_eq)
    }

    /// The world's advance; its state after it is the newest the sensors
    /// will deliver.
    fn advance(&mut self, duration_s: f64) -> Result<SpatialInterval, Sim3dError> {
        let out = self.world.advance(duration_s)?;
        let now = self.world.sense()?;
        let draws = self.draws.get_mut();
        draws.delayed.push_back(now);
        while draws.delayed.len() > self.errors.latency_ticks + 1 {
            draws.delayed.pop_front();
        }
        Ok(out)
    }

    fn time_s(&self) -> f64 {
        self.world.time_s()
    }

    fn joint_angles(&self) -> Vector {
        self.world.joint_angles()
    }
}
