//! The gravity estimator on the quasistatic plant: a leg 30% heavier than
//! the caregiver's model, lifted by the supervised controller; within 5% of
//! the true moments after the first 5 s (15 ticks at 3 Hz), with noise on
//! the forces and angles too.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use approx::abs_diff_eq;

mod common;

use common::Noise;

use limb_model::{ContactSet, LimbModel, LimbParams};
use limb_mpc::identification::moments;
use limb_mpc::{EstimatorParams, GravityEstimator, Measurement};

/// The largest relative error of the estimate after 15 ticks of a Goal-1
/// lift, with force noise `f_sd` N and angle noise `q_sd` rad.
fn error_after_5_s(f_sd: f64, q_sd: f64) -> f64 {
    let truth = LimbModel::new(LimbParams::leg().scaled(1.3, 1.0).unwrap(), ContactSet::leg()).unwrap();
    let model = LimbModel::leg();
    let (mut sup, mut plant) = common::goal_1(truth.clone(), model.clone());
    let mut est = GravityEstimator::new(&model, EstimatorParams::default()).unwrap();
    let mut noise = Noise::new(5);
    for k in 0..15 {
        let mut state = plant.state().clone();
        let truth_state = state.clone();
        for v in state.f.iter_mut() {
            *v += f_sd * noise.gauss();
        }
        for v in state.q.iter_mut() {
            *v += q_sd * noise.gauss();
        }
        let m = Measurement::new(k as f64 / 3.0, state);
        est.update(&model, &m).unwrap();
        // The supervisor runs on the true state (this test is of the estimator).
        let tick = sup.tick(&Measurement::new(m.t_s, truth_state)).unwrap();
        plant.command(tick.command.x_eq()).unwrap();
    }
    let true_moments = moments(&truth).unwrap();
    assert!(est.accepted() >= 10, "{} ticks accepted", est.accepted());
    est.moments_nm().iter().zip(&true_moments).map(|(e, t)| ((e - t) / t).abs()).fold(0.0, f64::max)
}

#[test]
fn the_moments_of_a_heavier_leg_are_learnt_within_5_percent_in_5_s() {
    // The prior is 30% off (the plant is 1.3 times the model).
    let model = LimbModel::leg();
    let truth = LimbModel::new(LimbParams::leg().scaled(1.3, 1.0).unwrap(), ContactSet::leg()).unwrap();
    let prior_err = moments(&model).unwrap()[0] / moments(&truth).unwrap()[0] - 1.0;
    assert!(prior_err.abs() > 0.2);
    // Without noise only the prior's fading weight is left (its initial
    // covariance is the prior's own scale squared).
    let exact = error_after_5_s(0.0, 0.0);
    assert!(exact < 1e-3, "noise-free: {exact}");
    // Noise as a force sensor and a vision-based pose estimate give it.
    let noisy = error_after_5_s(1.0, 0.01);
    assert!(noisy < 0.05, "with noise: {noisy}");
}

#[test]
fn bad_settings_are_refused() {
    let model = LimbModel::leg();
    for p in [
        EstimatorParams { forgetting: 0.0, ..EstimatorParams::default() },
        EstimatorParams { forgetting: 1.5, ..EstimatorParams::default() },
        EstimatorParams { prior_bound: 1.0, ..EstimatorParams::default() },
        EstimatorParams { max_joint_speed_rad_per_s: f64::NAN, ..EstimatorParams::default() },
    ] {
        assert!(GravityEstimator::new(&model, p).is_err(), "{p:?}");
    }
}

#[test]
fn a_passive_scale_is_learnt_with_the_moments() {
    // The plant has Riener & Edrich's passive moments at 1.3 times the fit
    // and 20% more mass; the model has neither. With the passive shape
    // given, the joint estimate finds both over a Goal-1 lift and return.
    use limb_model::PassiveModel;
    let mut truth_p = LimbParams::leg().scaled(1.2, 1.0).unwrap();
    truth_p.passive = PassiveModel::RienerEdrich1999;
    truth_p.passive_scale = 1.3;
    let truth = LimbModel::new(truth_p, ContactSet::leg()).unwrap();
    let model = LimbModel::leg();
    let (mut sup, mut plant) = common::goal_1(truth.clone(), model.clone());
    let params =
        EstimatorParams { passive_shape: PassiveModel::RienerEdrich1999, ..EstimatorParams::default() };
    let mut est = GravityEstimator::new(&model, params).unwrap();
    for k in 0..120 {
        let m = Measurement::new(k as f64 / 3.0, plant.state().clone());
        est.update(&model, &m).unwrap();
        let tick = sup.tick(&m).unwrap();
        if matches!(tick.command, limb_mpc::Command::Done { .. }) {
            break;
        }
        plant.command(tick.command.x_eq()).unwrap();
    }
    let (shape, scale) = est.passive().unwrap();
    assert_eq!(shape, PassiveModel::RienerEdrich1999);
    let true_moments = moments(&truth).unwrap();
    let worst =
        est.moments_nm().iter().zip(&true_moments).map(|(e, t)| ((e - t) / t).abs()).fold(0.0, f64::max);
    eprintln!("scale {scale:.3}, moments {:?} vs {true_moments:?}", est.moments_nm());
    assert!(abs_diff_eq!(scale, 1.3, epsilon = 0.1), "scale {scale}");
    assert!(worst < 0.05, "moments off by {worst}");
    // Without the shape, the same lift learns no scale.
    assert!(GravityEstimator::new(&model, EstimatorParams::default()).unwrap().passive().is_none());
}
