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

/// A small deterministic Gaussian source (Box-Muller on splitmix64).
pub struct Noise(pub u64);
impl Noise {
    pub fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn gauss(&mut self) -> f64 {
        let (a, b) = (self.unit().max(1e-300), self.unit());
        (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
    }
}
