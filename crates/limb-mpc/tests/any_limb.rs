//! The controller on limbs other than the paper's
//! leg, a 1-link and a 3-link chain, lifted and returned by the supervised
//! controller on the quasistatic plant (the model's own equilibrium), with
//! each tick's actual forces inside the normal-force bounds and (to the
//! linear model's error) the friction cone, each command within the step
//! limits, and no safety event; a goal beyond the controller's margins
//! stopped short and returned.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use approx::abs_diff_eq;
use limb_model::{Contact, ContactSet, LimbModel, LimbParams, LinkParams, PassiveModel, Stiffness, Vector};
use limb_mpc::quasistatic::QuasistaticPlant;
use limb_mpc::{
    Command, Controller, FollowerParams, JointLimit, Measurement, MpcParams, Outcome, SafetyEventKind,
    SafetyParams, Supervisor, Task,
};

/// A chain of `links` (length m, mass kg, radius m) with its centres of
/// mass at 45% of each link and one contact at `contacts[i]` m along link i.
fn chain(links: &[(f64, f64, f64)], contacts: &[f64]) -> LimbModel {
    let params = LimbParams {
        links: links
            .iter()
            .map(|&(length_m, mass_kg, radius_m)| LinkParams {
                length_m,
                mass_kg,
                com_m: 0.45 * length_m,
                radius_m,
            })
            .collect(),
        gravity_mps2: 9.81,
        passive: PassiveModel::None,
        passive_scale: 1.0,
    };
    let contacts = ContactSet {
        contacts: contacts
            .iter()
            .enumerate()
            .map(|(link, &distance_m)| Contact { link, distance_m })
            .collect(),
    };
    LimbModel::new(params, contacts).unwrap()
}

/// The recommended controller for `m` links and as many contacts, with the
/// base joint's absolute angle in `[-0.5, 1.5]` rad and every joint after it
/// bent by at most 1.5 rad either way and never hyperextended past 0.
fn params_for(m: usize) -> MpcParams {
    let mut p = MpcParams { beta: vec![500.0; m], ..MpcParams::recommended() };
    p.joint_limits = (0..m)
        .map(|j| {
            let mut a = vec![0.0; m];
            a[j] = 1.0;
            if j == 0 {
                JointLimit { name: "base".into(), coefficients: a, min_rad: -0.5, max_rad: 1.5 }
            } else {
                a[j - 1] = -1.0;
                JointLimit { name: format!("joint{j}"), coefficients: a, min_rad: -1.5, max_rad: -0.01 }
            }
        })
        .collect();
    p
}

/// Lift from `start` to `goal` and back; returns the outcome, the ticks,
/// the safety events and the final pose.
fn lift(model: LimbModel, start: &[f64], goal: &[f64]) -> (Outcome, usize, Vec<SafetyEventKind>, Vector) {
    let params = params_for(model.num_links());
    lift_with(model, params, start, goal)
}

/// [`lift`] with the controller's parameters given.
fn lift_with(
    model: LimbModel,
    params: MpcParams,
    start: &[f64],
    goal: &[f64],
) -> (Outcome, usize, Vec<SafetyEventKind>, Vector) {
    let k = Stiffness::isotropic(model.num_contacts(), 1000.0).unwrap();
    let start = Vector::from_column_slice(start);
    let mut plant = QuasistaticPlant::at_rest(model.clone(), k.clone(), &start).unwrap();
    let controller = Controller::new(model.clone(), k, params.clone()).unwrap();
    let task =
        Task::lift_and_return(&start, &Vector::from_column_slice(goal), 5.0, FollowerParams::default())
            .unwrap();
    // The quasistatic plant's readings are exact, and the supervisor is
    // told so (no noise bands, no force reserve).
    let safety = SafetyParams { sensor_noise: limb_mpc::SensorNoise::NONE, ..SafetyParams::default() };
    let mut sup = Supervisor::new(controller, task, safety).unwrap();
    let mut last = plant.state().x_eq.clone();
    let mut events = Vec::new();
    for tick_index in 0..900 {
        // A live sensor never repeats a reading bit for bit (the plant at
        // rest does, which the frozen-sensor check would take for a fault).
        let mut state = plant.state().clone();
        state.f[0] += 1e-9 * (tick_index % 5) as f64;
        state.q[0] += 1e-9 * (tick_index % 5) as f64;
        state.x[0] += 1e-9 * (tick_index % 5) as f64;
        let tick = sup.tick(&Measurement::new(tick_index as f64 / 3.0, state)).unwrap();
        events.extend(tick.events.iter().map(|e| e.kind.clone()));
        let x = tick.command.x_eq().clone();
        assert!(params.within_step_limits(&(&x - &last)), "tick {tick_index}: step {}", &x - &last);
        last = x.clone();
        if matches!(tick.command, Command::Done { .. }) {
            return (sup.outcome().clone(), tick_index, events, plant.state().q.clone());
        }
        plant.command(&x).unwrap();
        // The plant's actual forces: inside the bounds and the cone.
        let s = plant.state();
        let (n, c) = (model.normals(&s.q).unwrap(), model.tangents(&s.q).unwrap());
        for i in 0..model.num_contacts() {
            let f = s.f.fixed_rows::<2>(2 * i);
            let normal = -n.fixed_rows::<2>(2 * i).dot(&f);
            let tangential = c.fixed_rows::<2>(2 * i).dot(&f);
            assert!(normal >= params.f_break_n && normal <= params.f_discomfort_n, "contact {i}: {normal} N");
            // The QP keeps the predicted force inside 0.9 mu (its reserve);
            // the linear model's second-order error is allowed up to 1.1 mu
            // (as in closed_loop.rs without the reserve).
            assert!(
                tangential.abs() <= 1.1 * params.mu * normal,
                "contact {i}: |{tangential}| > 1.1 mu {normal}"
            );
        }
    }
    (sup.outcome().clone(), 900, events, plant.state().q.clone())
}

#[test]
fn a_one_link_limb_is_lifted_and_returned() {
    // A forearm with its hand (de Leva's male proportions: 0.27 m and 0.09 m, about 2 kg)
    // held under its middle, from the bed to 0.5 rad and back.
    let model = chain(&[(0.35, 2.0, 0.04)], &[0.2]);
    let (outcome, ticks, events, _) = lift(model, &[0.05], &[0.5]);
    assert_eq!(outcome, Outcome::Completed, "after {ticks} ticks");
    assert!(events.is_empty(), "{events:?}");
}

#[test]
fn a_three_link_limb_is_lifted_and_returned() {
    let model = three_links();
    let (outcome, ticks, events, _) = lift(model, &[0.2, 0.1, 0.0], &[0.5, 0.3, 0.1]);
    assert_eq!(outcome, Outcome::Completed, "after {ticks} ticks");
    assert!(events.is_empty(), "{events:?}");
}

#[test]
fn a_three_link_goal_beyond_the_controllers_margin_is_stopped_short_and_returned() {
    // [0.6, 0.4, 0.2] passes the supervisor's static test (stability margin
    // 0) but not the controller's 3 N m/rad with all three friction cones
    // at their bounds: the lift stops 0.02 rad short, the stall check
    // answers, and the limb is taken back to the start.
    let start = [0.2, 0.1, 0.0];
    let (outcome, _, events, q) = lift(three_links(), &start, &[0.6, 0.4, 0.2]);
    assert_eq!(outcome, Outcome::Stopped);
    assert!(matches!(events.as_slice(), [SafetyEventKind::Stall { phase: 0, .. }]), "{events:?}");
    assert!(abs_diff_eq!(q, Vector::from_column_slice(&start), epsilon = 0.02), "returned to the start");
}

/// Three links of a leg's sizes, one pad under each. (With an arm's hand,
/// 0.45 kg, as the third, the supervisor refuses at once, rightly: a pad that
/// must push at least f_break = 5 N lifts the hand off unless the other pads
/// pull against it beyond the friction cone.)
fn three_links() -> LimbModel {
    chain(&[(0.43, 9.0, 0.07), (0.41, 3.5, 0.05), (0.25, 1.5, 0.04)], &[0.2, 0.2, 0.12])
}

#[test]
fn the_arm_preset_is_lifted_to_three_goals_and_returned() {
    // de Leva's reference male arm lying on the bed (upper arm 0.05 rad,
    // the elbow bent 0.1 rad), its own joint limits and otherwise the leg's
    // recommended controller (mu = 0.15, f_break = 5 N, 3 N m/rad of
    // stability). On a grid of goals (upper arm 0.2-1.0 rad, elbow flexed
    // 0.2-1.6 rad) those settings complete the goals with the upper arm at
    // most 0.4 rad and the forearm's absolute angle below about 1.3 rad;
    // they refuse a forearm raised past 1.35 rad (no pad under a forearm so
    // steep holds it inside a 0.15 cone) and stall, then return, a nearly
    // straight elbow with the upper arm raised (the stability margin). An
    // arm needs its own settings; these goals are inside what the leg's
    // allow.
    use limb_model::ContactSet;
    let p = LimbParams::arm();
    let model = LimbModel::new(p.clone(), ContactSet::arm(&p)).unwrap();
    let mpc = MpcParams {
        joint_limits: vec![JointLimit::arm_shoulder(), JointLimit::arm_elbow()],
        ..MpcParams::recommended()
    };
    for goal in [[0.2, 0.4], [0.2, 1.0], [0.4, 1.2]] {
        let (outcome, ticks, events, q) = lift_with(model.clone(), mpc.clone(), &[0.05, 0.15], &goal);
        assert_eq!(outcome, Outcome::Completed, "goal {goal:?}: {events:?} after {ticks} ticks at {q}");
        assert!(events.is_empty(), "goal {goal:?}: {events:?}");
    }
    // A forearm raised past 1.35 rad is refused before anything moves.
    let (outcome, ticks, events, _) = lift_with(model, mpc, &[0.05, 0.15], &[0.6, 1.8]);
    assert_eq!((outcome, ticks), (Outcome::Refused, 0));
    assert!(
        matches!(&events[..], [SafetyEventKind::Unreachable(u)] if u.reason == limb_mpc::UnreachableReason::FrictionCone),
        "{events:?}"
    );
}

#[test]
fn params_fitted_to_a_limb_description_hold_its_joints_pads_and_pad_force() {
    use limb_model::LimbDescription;
    use limb_mpc::SafetyParams;
    // The arm's description carries a smaller pad force than the paper's
    // 5 N: the controller keeps its pads there and the supervisor counts a
    // contact as failing below it, without any simulator in between.
    let arm = LimbDescription::arm();
    let f = arm.min_normal_force_n.expect("the arm's pad force");
    let p = MpcParams::recommended().for_limb(&arm);
    assert_eq!(p.f_break_n, f);
    assert_eq!(p.joint_limits, limb_mpc::JointLimit::of_limb(&arm));
    assert_eq!(p.beta, vec![MpcParams::recommended().beta[0]; arm.contacts.len()]);
    assert!(p.validate_for(arm.num_links(), arm.contacts.len()).is_ok());
    assert_eq!(SafetyParams::default().for_limb(&arm).contact_min_normal_n, f);
    // A description without one keeps the parameters' own.
    let leg = LimbDescription::leg();
    assert_eq!(MpcParams::default().for_limb(&leg).f_break_n, MpcParams::default().f_break_n);
    assert_eq!(SafetyParams::default().for_limb(&leg).contact_min_normal_n, 5.0);
}
