//! What several test files share.

use limb_model::{LimbModel, Stiffness, Vector};
use limb_mpc::quasistatic::QuasistaticPlant;
use limb_mpc::{Controller, FollowerParams, MpcParams, SafetyParams, Supervisor, Task};

/// The supervised recommended controller with `model` lifting the
/// quasistatic plant `truth` from the paper's start to Goal 1 and back
/// (K = 1000 N/m, 5 s hold).
#[allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test
pub fn goal_1(truth: LimbModel, model: LimbModel) -> (Supervisor, QuasistaticPlant) {
    let stiffness = Stiffness::isotropic(2, 1000.0).unwrap();
    let start = Vector::from_row_slice(&[0.2, -0.1]);
    let plant = QuasistaticPlant::at_rest(truth, stiffness.clone(), &start).unwrap();
    let controller = Controller::new(model, stiffness, MpcParams::recommended()).unwrap();
    let task = Task::lift_and_return(
        &start,
        &Vector::from_row_slice(&[0.628, 0.385]),
        5.0,
        FollowerParams::default(),
    )
    .unwrap();
    (Supervisor::new(controller, task, SafetyParams::default()).unwrap(), plant)
}

/// A deterministic noise source from a seed (ChaCha8, as the simulator's).
pub struct Noise(rand_chacha::ChaCha8Rng);
impl Noise {
    pub fn new(seed: u64) -> Self {
        Self(rand::SeedableRng::seed_from_u64(seed))
    }
    pub fn gauss(&mut self) -> f64 {
        rand::Rng::sample(&mut self.0, rand_distr::StandardNormal)
    }
}
