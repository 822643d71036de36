//! Online identification in the world: a model 40% too light learns the
//! ragdoll's gravity moments during a Goal-1 lift, and the lift succeeds.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use limb_model::{ContactSet, LimbModel};
use limb_mpc::EstimatorParams;
use limb_mpc::identification::moments;
use limb_sim::{TrialConfig, run_trial};

#[test]
fn a_light_model_learns_the_ragdolls_moments() {
    let cfg = TrialConfig {
        model_mass_factor: 0.714,
        identification: Some(EstimatorParams::default()),
        ..TrialConfig::default()
    };
    let r = run_trial(&cfg).unwrap();
    assert!(r.summary.success, "{:?}", r.summary.failure);
    // The ragdoll's moments, its foot's mass taken at the ankle (the foot
    // hangs below it; the planar model has no foot).
    let rag = &cfg.world.ragdoll;
    let g = cfg.world.gravity_mps2;
    let shank = rag.shank_mass_kg + rag.foot_mass_kg;
    let truth = [
        g * (rag.thigh_mass_kg * rag.thigh_com_fraction * rag.thigh_length_m + rag.thigh_length_m * shank),
        g * (rag.shank_mass_kg * rag.shank_com_fraction * rag.shank_length_m
            + rag.foot_mass_kg * rag.shank_length_m),
    ];
    let prior = moments(&LimbModel::new(cfg.model_params().unwrap(), ContactSet::leg()).unwrap()).unwrap();
    let learnt = r.summary.identified_moments_nm.unwrap();
    for j in 0..2 {
        let (e_prior, e_learnt) = ((prior[j] - truth[j]) / truth[j], (learnt[j] - truth[j]) / truth[j]);
        eprintln!("joint {j}: truth {:.2} N m, prior {e_prior:+.3}, learnt {e_learnt:+.3}", truth[j]);
        assert!(e_learnt.abs() < e_prior.abs() / 2.0, "joint {j}: learnt {e_learnt}, prior {e_prior}");
    }
}
