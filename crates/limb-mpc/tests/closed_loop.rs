//! Closed loop on the quasistatic plant: the plant is the true (nominal)
//! leg, the controller has the perturbed one (Section V-B's model error).
//!
//! The controller runs with `MpcParams::recommended()`: the exact
//! linearisation and the contact frames of the predicted pose. Measured on this
//! plant, the paper's form (constant Jacobian, current frames) lets the
//! actual tangential force reach 0.17-0.27 of the normal force against the
//! controller's mu = 0.15, because each step turns the links by up to 0.03
//! rad and with them the contact frames.
//!
//! Known failures, not tested here (see docs/controller.md): Goal 1 with
//! K = 500 N/m, where the plant's equilibrium branch ends in a fold (the
//! leg is no longer statically stable on its supports: the exact m x m
//! matrix of Eq. 16 loses positive definiteness; the paper's Goal 1 also
//! failed with low stiffness); Goal 1 with modelled length +15%, which since
//! contacts are no longer re-estimated on the model's links
//! (`estimate_contacts` off) gets further but lets the shank contact's
//! actual tangential force reach 0.175 of the normal force at t = 8.3 s,
//! beyond the 1.1 mu = 0.165 this test allows. With 20% of the cone in
//! reserve (`friction_reserve = 0.2`) that case completes too and every
//! completed run keeps its actual forces strictly inside the cone (the last
//! test).
//!
//! The waypoint follower's integral action on the goal (not in the paper)
//! is on (its default): without it Goal 2 stalls 0.012 rad short of the goal.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use limb_model::{ContactSet, LimbModel, LimbParams, Stiffness, Vector};
use limb_mpc::quasistatic::{QuasistaticPlant, lift_task, run_closed_loop};
use limb_mpc::{Controller, MpcParams};

const GOAL_1: [f64; 2] = [0.628, 0.385];
const GOAL_2: [f64; 2] = [0.471, -0.443];

/// Section V-B's configurations: (modelled mass factor, modelled length
/// factor, stiffness N/m), one factor varied at a time.
const SECTION_V_B: [(f64, f64, f64); 7] = [
    (1.0, 1.0, 1000.0),
    (0.85, 1.0, 1000.0),
    (1.15, 1.0, 1000.0),
    (1.0, 0.85, 1000.0),
    (1.0, 1.15, 1000.0),
    (1.0, 1.0, 500.0),
    (1.0, 1.0, 2000.0),
];

/// Runs one lift-and-return and checks every tick's actual forces: normal
/// force within [f_break, f_discomfort], tangential within 1.1 mu of it.
fn lift(goal: [f64; 2], mass: f64, length: f64, k: f64) {
    // The QP keeps the *predicted* force in the cone; the actual one differs
    // by the second-order error of the linear model, measured here at up to
    // 8% of mu (Goal 1, modelled mass +15%).
    lift_with(goal, mass, length, k, MpcParams::recommended(), 1.1);
}

/// As [`lift`] with the controller's parameters and the allowed
/// `|T| <= cone_factor mu N` given.
fn lift_with(goal: [f64; 2], mass: f64, length: f64, k: f64, params: MpcParams, cone_factor: f64) {
    let q_start = Vector::from_vec(vec![0.2, -0.1]);
    let goal = Vector::from_column_slice(&goal);
    let stiff = Stiffness::isotropic(2, k).unwrap();
    let truth = LimbModel::leg();
    let modelled =
        LimbModel::new(LimbParams::leg().scaled(mass, length).unwrap(), ContactSet::leg()).unwrap();
    let mut plant = QuasistaticPlant::at_rest(truth.clone(), stiff.clone(), &q_start).unwrap();
    let mut ctl = Controller::new(modelled, stiff, params.clone()).unwrap();
    let mut task = lift_task(&q_start, &goal, 5.0).unwrap();
    let label = format!("goal {goal:?} mass {mass} length {length} k {k}");
    let log = run_closed_loop(&mut ctl, &mut plant, &mut task, 3.0, 600, |_| {}).unwrap();
    assert!(task.is_done(), "{label}: not done after {} ticks, q {}", log.len(), plant.state().q);
    // The move phases ended when the follower saw every joint within
    // q_thresh_goal = 0.01 rad of the goal, then of the start.
    let final_q = &plant.state().q;
    assert!((final_q - &q_start).amax() <= 0.01, "{label}: final q {final_q}");
    let mut reached_goal = false;
    for tick in &log {
        let q = &tick.state.q;
        reached_goal |= (q - &goal).amax() <= 0.01;
        let n = truth.normals(q).unwrap();
        let c = truth.tangents(q).unwrap();
        for i in 0..2 {
            let f = tick.state.f.fixed_rows::<2>(2 * i);
            let normal = -n.fixed_rows::<2>(2 * i).dot(&f);
            let tangential = c.fixed_rows::<2>(2 * i).dot(&f);
            assert!(
                normal >= params.f_break_n && normal <= params.f_discomfort_n,
                "{label}: t {} contact {i} normal force {normal}",
                tick.t_s
            );
            assert!(
                tangential.abs() <= cone_factor * params.mu * normal,
                "{label}: t {} contact {i} outside the friction cone: |{tangential}| > {} * {normal}",
                tick.t_s,
                cone_factor * params.mu
            );
        }
    }
    assert!(reached_goal, "{label}: goal never reached");
}

#[test]
fn goal_1_nominal() {
    lift(GOAL_1, 1.0, 1.0, 1000.0);
}

#[test]
fn goal_1_modelled_mass_error() {
    lift(GOAL_1, 0.85, 1.0, 1000.0);
    lift(GOAL_1, 1.15, 1.0, 1000.0);
}

#[test]
fn goal_1_modelled_length_minus_15() {
    lift(GOAL_1, 1.0, 0.85, 1000.0);
}

#[test]
fn goal_1_high_stiffness() {
    lift(GOAL_1, 1.0, 1.0, 2000.0);
}

#[test]
fn goal_2_every_configuration() {
    for (m, l, k) in SECTION_V_B {
        lift(GOAL_2, m, l, k);
    }
}

/// With 20% of the friction cone in reserve the actual forces stay strictly
/// inside the true cone (mu = 0.15) in every configuration of Section V-B
/// that completes, Goal 1 with modelled length +15% included (largest actual
/// |T| / (mu N) measured 0.96; 1.27 without the reserve). Goal 1 at K = 500
/// still ends in the plant's fold (see the module comment).
#[test]
fn friction_reserve_keeps_actual_forces_inside_the_cone() {
    let params = MpcParams { friction_reserve: 0.2, ..MpcParams::recommended() };
    for goal in [GOAL_1, GOAL_2] {
        for (m, l, k) in SECTION_V_B {
            if goal == GOAL_1 && k == 500.0 {
                continue;
            }
            lift_with(goal, m, l, k, params.clone(), 1.0);
        }
    }
}
