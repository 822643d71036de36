//! The supervisor's angle observer (`Supervisor::with_angle_filter`) on the
//! quasistatic plant with joint angles as noisy as a vision pose estimate.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

mod common;

use common::Noise;
use limb_model::{LimbModel, Stiffness, Vector};
use limb_mpc::{
    Command, Controller, FollowerParams, Measurement, MpcParams, Outcome, SafetyParams, Supervisor, Task,
};

/// A Goal-1 lift and return with angle noise `sd` (seed `seed`) and the
/// observer's gain (`None`: off): the commands, and the ticks to the end
/// (900 if it did not end, or the plant found no equilibrium).
fn lift(sd: f64, seed: u64, gain: Option<f64>) -> (Vec<Vector>, usize, Outcome) {
    let (mut sup, mut plant) = common::goal_1(LimbModel::leg(), LimbModel::leg());
    if let Some(g) = gain {
        sup = sup.with_angle_filter(g).unwrap();
    }
    let mut noise = Noise::new(seed);
    let mut commands = Vec::new();
    for k in 0..900 {
        let mut state = plant.state().clone();
        for q in state.q.iter_mut() {
            *q += sd * noise.gauss();
        }
        let tick = sup.tick(&Measurement::new(k as f64 / 3.0, state)).unwrap();
        commands.push(tick.command.x_eq().clone());
        if matches!(tick.command, Command::Done { .. }) {
            return (commands, k, sup.outcome().clone());
        }
        // A command with no equilibrium near the plant's state (the knee
        // driven straight while chasing the noise) ends the lift as one
        // that never completes.
        if plant.command(tick.command.x_eq()).is_err() {
            break;
        }
    }
    (commands, 900, sup.outcome().clone())
}

#[test]
fn gain_one_is_the_raw_measurement_and_bad_gains_are_refused() {
    let (raw, _, _) = lift(0.01, 1, None);
    let (unity, _, _) = lift(0.01, 1, Some(1.0));
    assert_eq!(raw, unity);
    let model = LimbModel::leg();
    let stiffness = Stiffness::isotropic(2, 1000.0).unwrap();
    let start = Vector::from_row_slice(&[0.2, -0.1]);
    for g in [0.0, -0.5, 1.5, f64::NAN] {
        let controller = Controller::new(model.clone(), stiffness.clone(), MpcParams::recommended()).unwrap();
        let task = Task::lift_and_return(&start, &start, 1.0, FollowerParams::default()).unwrap();
        let sup = Supervisor::new(controller, task, SafetyParams::default()).unwrap();
        assert!(sup.with_angle_filter(g).is_err(), "gain {g}");
    }
}

#[test]
fn with_noisy_angles_the_observer_completes_the_task_sooner() {
    // The follower steps 0.01 rad per tick, as large as the noise: on raw
    // readings the controller chases it. Summed over seeds, so that one
    // lucky draw does not decide.
    let (mut raw, mut filtered) = (0, 0);
    for seed in 1..=4 {
        let (_, k_raw, o_raw) = lift(0.01, seed, None);
        let (_, k_obs, o_obs) = lift(0.01, seed, Some(0.5));
        eprintln!("seed {seed}: raw {k_raw} ticks ({o_raw:?}), observer {k_obs} ({o_obs:?})");
        assert_eq!(o_obs, Outcome::Completed, "seed {seed}");
        raw += k_raw;
        filtered += k_obs;
    }
    assert!(filtered < raw, "observer {filtered} ticks, raw {raw}");
}
