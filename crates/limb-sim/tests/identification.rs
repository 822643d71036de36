//! Online identification in the world: a model with the paper's -15% mass
//! error (its shank moment 29% below the ragdoll's) learns the ragdoll's
//! true gravity moments, as the world knows them
//! (`SimWorld::gravity_moments_nm`), within 5% in the first 5 s of a Goal-1
//! lift, with noisy and late sensing, and the lift succeeds.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use limb_model::{ContactSet, LimbModel};
use limb_mpc::EstimatorParams;
use limb_mpc::identification::moments;
use limb_sim::{Faults, TrialConfig, run_trial};

/// The largest relative error of the estimated moments at the first tick at
/// or after 5 s of the lift, and the prior's.
fn errors_at_5_s(faults: Faults) -> (f64, f64) {
    let cfg = TrialConfig {
        model_mass_factor: 0.85,
        identification: Some(EstimatorParams::default()),
        faults,
        ..TrialConfig::default()
    };
    let r = run_trial(&cfg).unwrap();
    assert!(r.summary.success, "{:?}", r.summary.failure);
    let prior = moments(&LimbModel::new(cfg.model_params().unwrap(), ContactSet::leg()).unwrap()).unwrap();
    let row = r.timeseries.iter().find(|row| row.t_s >= 5.0).unwrap();
    let learnt = row.identified_moments_nm.as_ref().unwrap();
    let rel =
        |est: &[f64]| (0..2).map(|j| (est[j] / row.true_moments_nm[j][0] - 1.0).abs()).fold(0.0, f64::max);
    eprintln!("t {:.2} s: true {:?}, prior {prior:?}, learnt {learnt:?}", row.t_s, row.true_moments_nm);
    (rel(learnt), rel(&prior))
}

#[test]
fn a_light_model_learns_the_ragdolls_moments_within_5_percent_in_5_s() {
    let (exact, prior) = errors_at_5_s(Faults::default());
    assert!(prior > 0.2, "the prior should be far off: {prior}");
    assert!(exact < 0.05, "noise-free: {exact}");
    // Noisy forces and angles (a force sensor's 1 N, a vision pose
    // estimate's 0.01 rad), 1 mm on the contact positions and centres of
    // pressure, one tick of latency.
    let noisy = Faults {
        force_noise_n: [1.0, 1.0],
        angle_noise_rad: 0.01,
        contact_noise_m: 0.001,
        latency_ticks: 1,
        seed: 3,
        ..Faults::default()
    };
    let (with_noise, _) = errors_at_5_s(noisy);
    assert!(with_noise < 0.05, "with noise: {with_noise}");
}
