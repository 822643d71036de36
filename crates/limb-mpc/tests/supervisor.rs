//! The supervisor's checks and responses on the quasistatic plant (the
//! model's own equilibrium solver standing in for a limb), each fault made
//! by editing the plant's state before the supervisor sees it.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use approx::{abs_diff_eq, assert_abs_diff_eq};
use limb_model::{ContactSet, LimbModel, LimbParams, Stiffness, Vector};
use limb_mpc::quasistatic::QuasistaticPlant;
use limb_mpc::{
    Command, Controller, FollowerParams, Measurement, Mode, MpcParams, MpcState, Outcome, Prediction,
    QpMethod, ReachabilityPolicy, Response, SafetyEventKind, SafetyMonitor, SafetyParams, Sensor,
    SensorFault, SensorNoise, Supervisor, Task, UnreachableReason,
};

const START: [f64; 2] = [0.2, -0.1];
const GOAL_1: [f64; 2] = [0.628, 0.385];
const DT: f64 = 1.0 / 3.0;

fn supervisor(k: f64, mpc: MpcParams, safety: SafetyParams) -> (Supervisor, QuasistaticPlant) {
    let model = LimbModel::leg();
    let stiffness = Stiffness::isotropic(2, k).unwrap();
    let start = Vector::from_row_slice(&START);
    let plant = QuasistaticPlant::at_rest(model.clone(), stiffness.clone(), &start).unwrap();
    let controller = Controller::new(model, stiffness, mpc).unwrap();
    let task =
        Task::lift_and_return(&start, &Vector::from_row_slice(&GOAL_1), 5.0, FollowerParams::default())
            .unwrap();
    (Supervisor::new(controller, task, safety).unwrap(), plant)
}

/// A live sensor never repeats a reading bit for bit; the plant at rest
/// does. A perturbation far below any limit (1e-9) keeps the frozen-sensor
/// check for the tests that freeze a reading on purpose.
fn live_noise(s: &mut MpcState, k: usize) {
    let e = 1e-9 * (k % 5) as f64;
    s.q[0] += e;
    s.x[0] += e;
    s.f[0] += e;
}

/// Run up to `ticks` ticks; `edit` may corrupt what the supervisor sees at
/// tick `k`. Checks at every tick that each command is within the step
/// limits of the one before. Returns the events and the last mode.
fn run(
    sup: &mut Supervisor,
    plant: &mut QuasistaticPlant,
    ticks: usize,
    mut edit: impl FnMut(usize, &mut Measurement),
) -> Vec<(usize, SafetyEventKind, Response)> {
    let mpc = sup.controller().params().clone();
    let mut events = Vec::new();
    let mut last = plant.state().x_eq.clone();
    for k in 0..ticks {
        let mut m = Measurement::new(k as f64 * DT, plant.state().clone());
        live_noise(&mut m.state, k);
        edit(k, &mut m);
        let tick = sup.tick(&m).unwrap();
        for e in tick.events {
            events.push((k, e.kind, e.response));
        }
        let x = tick.command.x_eq().clone();
        assert!(mpc.within_step_limits(&(&x - &last)), "tick {k}: step {}", &x - &last);
        last = x.clone();
        if matches!(tick.command, Command::Done { .. }) {
            break;
        }
        plant.command(&x).unwrap();
    }
    events
}

#[test]
fn nominal_lift_completes_without_events() {
    let (mut sup, mut plant) = supervisor(1000.0, MpcParams::recommended(), SafetyParams::default());
    let events = run(&mut sup, &mut plant, 600, |_, _| {});
    assert!(events.is_empty(), "{events:?}");
    assert_eq!(sup.outcome(), &Outcome::Completed);
    assert_abs_diff_eq!(plant.state().q, Vector::from_row_slice(&START), epsilon = 0.011);
}

#[test]
fn goal_1_at_low_stiffness_is_refused_on_the_first_tick() {
    let (mut sup, mut plant) = supervisor(500.0, MpcParams::recommended(), SafetyParams::default());
    let x0 = plant.state().x_eq.clone();
    let events = run(&mut sup, &mut plant, 10, |_, _| {});
    assert_eq!(events.len(), 1);
    let (k, SafetyEventKind::Unreachable(u), Response::Refuse) = &events[0] else { panic!("{events:?}") };
    assert_eq!(*k, 0);
    assert!(matches!(u.reason, UnreachableReason::Stability { .. }), "{u:?}");
    assert!(u.last_reachable_rad.is_some());
    assert_eq!(sup.outcome(), &Outcome::Refused);
    assert_eq!(plant.state().x_eq, x0, "the leg was not moved");
    // Going as far as is reachable: the lift stops at the last holdable pose.
    let safety =
        SafetyParams { reachability: ReachabilityPolicy::GoAsFarAsReachable, ..SafetyParams::default() };
    let (mut sup, mut plant) = supervisor(500.0, MpcParams::recommended(), safety);
    let events = run(&mut sup, &mut plant, 900, |_, _| {});
    assert!(matches!(events[0], (0, SafetyEventKind::Unreachable(_), Response::Shorten)), "{events:?}");
    // On this plant the controller's own stability margin (3 N m/rad, above
    // the reachability test's 0) stops the leg short of even the shortened
    // goal: the stall check returns it.
    assert!(events[1..].iter().all(|e| matches!(e.1, SafetyEventKind::Stall { .. })), "{events:?}");
    assert_eq!(sup.mode(), Mode::Done);
}

/// Between the shank's normal force at the start (50.0 N on the quasistatic
/// plant) and its largest on the lift (51.9 N), both checked by
/// `shank_force_range_of_the_nominal_lift`.
const LOW_SHANK_LIMIT_N: f64 = 51.0;

#[test]
fn a_force_above_its_contact_limit_holds_then_lowers_the_leg() {
    // A lower limit for the shank than for the thigh.
    let safety =
        SafetyParams { max_normal_force_n: vec![150.0, LOW_SHANK_LIMIT_N], ..SafetyParams::default() };
    let (mut sup, mut plant) = supervisor(1000.0, MpcParams::recommended(), safety);
    let x0 = plant.state().x_eq.clone();
    let events = run(&mut sup, &mut plant, 600, |_, _| {});
    let (_, kind, response) = &events[0];
    assert!(matches!(kind, SafetyEventKind::ForceAboveLimit { contact: 1, .. }), "{events:?}");
    assert_eq!(*response, Response::HoldThenRetreat);
    assert_eq!(sup.outcome(), &Outcome::Stopped);
    assert_eq!(sup.mode(), Mode::Done);
    assert_eq!(plant.state().x_eq, x0, "lowered back to where it started");
}

#[test]
fn contact_loss_slip_and_joint_limits_are_seen_on_the_measured_state() {
    // The monitor is told the plant's sensing is exact (realistic sensing's
    // noise widens each of these limits: by 21 N/s, 0.07 rad).
    let exact = SafetyParams { sensor_noise: SensorNoise::NONE, ..SafetyParams::default() };
    // Contact 0 reads no force for two ticks from tick 10.
    let (mut sup, mut plant) = supervisor(1000.0, MpcParams::recommended(), exact.clone());
    let ev = run(&mut sup, &mut plant, 600, |k, m| {
        if (10..12).contains(&k) {
            m.state.f[0] = 0.0;
            m.state.f[1] = 0.0;
        }
    });
    // The force drops at once: the force-rate check trips on the first tick,
    // the contact-loss check (two ticks below 5 N) on the second.
    assert!(
        matches!(ev[0], (10, SafetyEventKind::ForceRate { contact: 0, .. }, Response::HoldThenRetreat)),
        "{ev:?}"
    );
    assert!(
        ev.iter().any(|e| matches!(e, (11, SafetyEventKind::ContactLost { contact: 0, .. }, Response::None)))
    );
    assert_eq!(sup.mode(), Mode::Done);
    // A measured slip of 2 cm on the shank at tick 5.
    let (mut sup, mut plant) = supervisor(1000.0, MpcParams::recommended(), exact.clone());
    let ev = run(&mut sup, &mut plant, 600, |k, m| {
        m.slip_m = Some(Vector::from_row_slice(&[0.0, if k >= 5 { 0.02 } else { 0.0 }]));
    });
    assert!(matches!(ev[0], (5, SafetyEventKind::Slip { contact: 1, .. }, _)), "{ev:?}");
    // A knee reading hyperextended by 0.04 rad at tick 7: beyond the 0.02
    // rad tolerance.
    let (mut sup, mut plant) = supervisor(1000.0, MpcParams::recommended(), exact);
    let ev = run(&mut sup, &mut plant, 600, |k, m| {
        if k == 7 {
            m.state.q[1] = m.state.q[0] + 0.04;
        }
    });
    // (The estimated slip, from the contact positions and the corrupted
    // angles, trips on the same tick.)
    assert_eq!(ev[0].0, 7, "{ev:?}");
    assert!(
        ev.iter().any(
            |e| matches!(&e.1, SafetyEventKind::JointLimit { limit, upper: true, .. } if limit == "knee")
        ),
        "{ev:?}"
    );
}

#[test]
fn sensor_faults_hold_until_sane_then_lower() {
    // NaN forces for two ticks.
    let (mut sup, mut plant) = supervisor(1000.0, MpcParams::recommended(), SafetyParams::default());
    let mut held = None;
    let ev = run(&mut sup, &mut plant, 600, |k, m| {
        if (8..10).contains(&k) {
            m.state.f[2] = f64::NAN;
        }
        if k == 9 {
            held = Some(m.state.x_eq.clone());
        }
    });
    assert!(
        matches!(
            ev[0],
            (
                8,
                SafetyEventKind::Sensor { sensor: Sensor::Forces, fault: SensorFault::NonFinite },
                Response::HoldUntilSane
            )
        ),
        "{ev:?}"
    );
    assert_eq!(sup.mode(), Mode::Done);
    // Frozen joint angles: the same reading three ticks running.
    let (mut sup, mut plant) = supervisor(1000.0, MpcParams::recommended(), SafetyParams::default());
    let mut frozen = None;
    let ev = run(&mut sup, &mut plant, 600, |k, m| {
        if k == 6 {
            frozen = Some(m.state.q.clone());
        }
        if (6..9).contains(&k) {
            m.state.q = frozen.clone().unwrap();
        }
    });
    assert!(
        matches!(ev[0], (8, SafetyEventKind::Sensor { fault: SensorFault::Frozen { ticks: 3 }, .. }, _)),
        "{ev:?}"
    );
    // A jump of 5 rad in one tick.
    let (mut sup, mut plant) = supervisor(1000.0, MpcParams::recommended(), SafetyParams::default());
    let ev = run(&mut sup, &mut plant, 600, |k, m| {
        if k == 4 {
            m.state.q[0] += 5.0;
        }
    });
    assert!(
        matches!(ev[0], (4, SafetyEventKind::Sensor { fault: SensorFault::Jump { .. }, .. }, _)),
        "{ev:?}"
    );
    assert!(held.is_some());
}

/// The leg does not follow (an obstacle): the plant is not moved, the
/// supervisor sees the start pose with a little noise (so that it is not a
/// frozen sensor). Returns the events with their ticks and the last
/// command's equilibrium.
fn held_leg(safety: SafetyParams) -> (Supervisor, Vec<(usize, SafetyEventKind)>, Vector, MpcState) {
    let (mut sup, plant) = supervisor(1000.0, MpcParams::recommended(), safety);
    let base = plant.state().clone();
    let mut ev = Vec::new();
    let mut x_eq = base.x_eq.clone();
    for k in 0..200 {
        let mut state: MpcState = base.clone();
        live_noise(&mut state, k);
        state.x_eq = x_eq.clone();
        let tick = sup.tick(&Measurement::new(k as f64 * DT, state)).unwrap();
        x_eq = tick.command.x_eq().clone();
        ev.extend(tick.events.into_iter().map(|e| (k, e.kind)));
        if tick.command.is_done() {
            break;
        }
    }
    (sup, ev, x_eq, base)
}

#[test]
fn a_stalled_leg_is_returned() {
    // The stall check answers it, and no other check first: each tick's
    // prediction is one step's change (about 0.01 rad) from the measured
    // angles, so the mismatch stays far below its limit
    // (`DEFAULT_MISMATCH_RAD`).
    let (sup, ev, x_eq, base) = held_leg(SafetyParams::default());
    assert_eq!(ev.len(), 1, "{ev:?}");
    assert!(matches!(ev[0].1, SafetyEventKind::Stall { .. }), "{ev:?}");
    assert_eq!(sup.mode(), Mode::Done);
    assert_eq!(x_eq, base.x_eq);
}

/// A supervisor whose controller fails every step: Clarabel alone with one
/// iteration, relaxation off, so that every step is a zero step.
fn failing_solver(safety: SafetyParams) -> (Supervisor, QuasistaticPlant) {
    let mpc =
        MpcParams { qp_method: QpMethod::Clarabel, relax_on_failure: false, ..MpcParams::recommended() };
    let model = LimbModel::leg();
    let stiffness = Stiffness::isotropic(2, 1000.0).unwrap();
    let start = Vector::from_row_slice(&START);
    let plant = QuasistaticPlant::at_rest(model.clone(), stiffness.clone(), &start).unwrap();
    let controller = Controller::with_max_iter(model, stiffness, mpc, 1).unwrap();
    let task =
        Task::lift_and_return(&start, &Vector::from_row_slice(&GOAL_1), 5.0, FollowerParams::default())
            .unwrap();
    (Supervisor::new(controller, task, safety).unwrap(), plant)
}

#[test]
fn repeated_solver_failures_stop_the_task() {
    let (mut sup, mut plant) = failing_solver(SafetyParams::default());
    let ev = run(&mut sup, &mut plant, 50, |_, _| {});
    assert!(
        matches!(ev[0], (2, SafetyEventKind::SolverFailure { ticks: 3, .. }, Response::HoldThenRetreat)),
        "{ev:?}"
    );
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let (mut sup, plant) = supervisor(1000.0, MpcParams::recommended(), SafetyParams::default());
    let mut state = plant.state().clone();
    state.q = Vector::zeros(3);
    assert!(sup.tick(&Measurement::new(0.0, state)).is_err());
    let mut state = plant.state().clone();
    state.x_eq[0] = f64::NAN;
    assert!(sup.tick(&Measurement::new(0.0, state)).is_err(), "no finite x_eq known yet");
    let bad = SafetyParams { max_normal_force_n: vec![150.0], ..SafetyParams::default() };
    let model = LimbModel::leg();
    let k = Stiffness::isotropic(2, 1000.0).unwrap();
    let c = Controller::new(model, k, MpcParams::recommended()).unwrap();
    let task = Task::lift_and_return(
        &Vector::from_row_slice(&START),
        &Vector::from_row_slice(&GOAL_1),
        5.0,
        FollowerParams::default(),
    )
    .unwrap();
    assert!(Supervisor::new(c, task, bad).is_err());
    let text = "max_slip_m = 0.01\nno_such_key = 1\n";
    assert!(toml::from_str::<SafetyParams>(text).is_err());
}

#[test]
fn shank_force_range_of_the_nominal_lift() {
    // The range LOW_SHANK_LIMIT_N relies on.
    let model = LimbModel::leg();
    let stiffness = Stiffness::isotropic(2, 1000.0).unwrap();
    let (mut sup, mut plant) = supervisor(1000.0, MpcParams::recommended(), SafetyParams::default());
    let mut max = 0.0f64;
    let mut first = None;
    for k in 0..600 {
        let m = Measurement::new(k as f64 * DT, plant.state().clone());
        let n = model.normals(&m.state.q).unwrap();
        let fn1 = -(n[2] * m.state.f[2] + n[3] * m.state.f[3]);
        first.get_or_insert(fn1);
        max = max.max(fn1);
        let mut m = m;
        live_noise(&mut m.state, k);
        let t = sup.tick(&m).unwrap();
        if t.command.is_done() {
            break;
        }
        plant.command(t.command.x_eq()).unwrap();
    }
    let _ = stiffness;
    println!("shank normal force: start {first:?} N, max {max} N");
    assert!(first.unwrap() < LOW_SHANK_LIMIT_N && max > LOW_SHANK_LIMIT_N, "start {first:?}, max {max}");
}

/// Forces that add the joint moments `tau` to what they exert on the limb:
/// `f + J (J^T J)^-1 tau`, so that `J^T f` changes by exactly `tau`.
fn with_external_moment(model: &LimbModel, s: &mut MpcState, tau: &Vector) {
    let jac = model.contact_jacobian(&s.q).unwrap();
    let jtj = jac.transpose() * &jac;
    s.f += &jac * jtj.lu().solve(tau).unwrap();
}

#[test]
fn an_external_moment_at_the_knee_is_seen_on_the_tick_it_starts() {
    // A person resisting: 8 N m at the knee from tick 30 (10 s into the lift),
    // beyond the band of realistic sensing and Table I's model error at the
    // knee (~5 N m, the next test).
    let (mut sup, mut plant) = supervisor(1000.0, MpcParams::recommended(), SafetyParams::default());
    let model = LimbModel::leg();
    let tau = Vector::from_row_slice(&[0.0, -8.0]);
    let events = run(&mut sup, &mut plant, 600, |k, m| {
        // The plant's forces act exactly at its contact points.
        m.pressure_centers_m = Some(m.state.x.clone());
        if k >= 30 {
            with_external_moment(&model, &mut m.state, &tau);
        }
    });
    // (The force change also trips the force limit on course, that tick.)
    let (k, kind, _) = events
        .iter()
        .find(|e| matches!(e.1, SafetyEventKind::ExternalMoment { .. }))
        .unwrap_or_else(|| panic!("{events:?}"));
    assert_eq!(*k, 30, "{events:?}");
    assert!(events.iter().all(|e| e.0 >= 30), "{events:?}");
    let SafetyEventKind::ExternalMoment { joint: 1, change_nm, bound_nm } = kind else {
        panic!("{events:?}")
    };
    assert!(*bound_nm < 8.0 && *bound_nm > SafetyParams::default().max_external_moment_change_nm.unwrap());
    // The plant is the model's own equilibrium: the residual is exactly tau.
    assert!(abs_diff_eq!(*change_nm, -8.0, epsilon = 1e-6), "{change_nm}");
    // The tick's first event takes the response; the rest are logged.
    assert_eq!(events[0].2, Response::HoldThenRetreat, "{events:?}");
    assert_eq!(sup.outcome(), &Outcome::Stopped);
}

#[test]
fn the_external_moment_limit_is_a_change_from_the_baseline() {
    // The monitor alone, on the leg at rest: the first tick (no rate for the
    // quasi-static gate), three ticks of anchor, then a moment at the knee;
    // 2 N m is read, 8 N m trips (the margin DEFAULT_EXTERNAL_MOMENT_NM
    // plus the band of realistic sensing and Table I's model error).
    let model = LimbModel::leg();
    let stiffness = Stiffness::isotropic(2, 1000.0).unwrap();
    for (tau_nm, trips) in [(2.0, false), (8.0, true)] {
        let mut monitor = SafetyMonitor::new(
            model.clone(),
            stiffness.clone(),
            MpcParams::recommended(),
            SafetyParams::default(),
        )
        .unwrap();
        let rest = MpcState::at_rest(&model, &stiffness, &Vector::from_row_slice(&START)).unwrap();
        for k in 0..11 {
            let mut m = Measurement::new(k as f64 * DT, rest.clone());
            live_noise(&mut m.state, k);
            m.pressure_centers_m = Some(m.state.x.clone());
            if k == 10 {
                with_external_moment(&model, &mut m.state, &Vector::from_row_slice(&[0.0, tau_nm]));
            }
            let (kinds, readings) = monitor.check(&m, Prediction::Restart).unwrap();
            if k < 4 {
                assert_eq!(readings.external_moment_change_nm, None, "no anchor yet");
            }
            if k == 10 {
                let change = readings.external_moment_change_nm.unwrap();
                println!("{tau_nm} N m: bound {:?}", readings.external_moment_bound_nm);
                assert!(abs_diff_eq!(change, tau_nm, epsilon = 1e-6), "{change}");
                let tripped =
                    kinds.iter().any(|e| matches!(e, SafetyEventKind::ExternalMoment { joint: 1, .. }));
                assert_eq!(tripped, trips, "{tau_nm} N m: {kinds:?}");
            } else {
                assert!(kinds.is_empty(), "tick {k}: {kinds:?}");
            }
        }
    }
}

#[test]
fn untrusted_predictions_are_left_out_of_the_mismatch_window_and_restarts_empty_it() {
    // The monitor alone on the leg at rest, predictions that are right
    // (baseline), then off on the knee by 0.1 rad more than the limit
    // (beyond its widening for the live noise): that trips. A wild
    // prediction marked untrusted in between neither trips nor delays it; a
    // restart empties the window, so the same error is not checked until it
    // has refilled.
    let model = LimbModel::leg();
    let stiffness = Stiffness::isotropic(2, 1000.0).unwrap();
    let rest = MpcState::at_rest(&model, &stiffness, &Vector::from_row_slice(&START)).unwrap();
    let p = SafetyParams::default();
    let fill = p.mismatch_ticks + p.mismatch_baseline_ticks;
    let run = |restart_at: Option<usize>| {
        let mut monitor =
            SafetyMonitor::new(model.clone(), stiffness.clone(), MpcParams::recommended(), p.clone())
                .unwrap();
        let right = rest.q.clone();
        let off = &rest.q + Vector::from_row_slice(&[0.0, limb_mpc::safety::DEFAULT_MISMATCH_RAD + 0.1]);
        let mut first = None;
        for k in 0..fill + 8 {
            let mut m = Measurement::new(k as f64 * DT, rest.clone());
            live_noise(&mut m.state, k);
            let prediction = if restart_at == Some(k) {
                Prediction::Restart
            } else if k == 5 {
                Prediction::Untrusted
            } else if k < p.mismatch_baseline_ticks + 1 {
                Prediction::Angles(&right)
            } else {
                Prediction::Angles(&off)
            };
            let (kinds, _) = monitor.check(&m, prediction).unwrap();
            if first.is_none()
                && kinds.iter().any(|e| matches!(e, SafetyEventKind::ModelMismatch { joint: 1, .. }))
            {
                first = Some(k);
            }
        }
        first
    };
    // Ticks 0-4 and 6-9 right (nine with the untrusted one left out), then
    // off from tick 10: the window is full, and its three ticks off, at 12.
    assert_eq!(run(None), Some(p.mismatch_baseline_ticks + p.mismatch_ticks));
    // A restart at tick 11 empties the window: the off predictions now fill
    // both its parts, and a steady error is no change from its baseline.
    assert_eq!(run(Some(11)), None);
}

#[test]
fn a_wrong_model_is_not_an_external_moment() {
    // The true leg 15% heavier than the controller's model (the paper's
    // model error): a steady residual of several N m, which the baseline
    // removes.
    let stiffness = Stiffness::isotropic(2, 1000.0).unwrap();
    let start = Vector::from_row_slice(&START);
    let heavy = LimbModel::new(LimbParams::leg().scaled(1.15, 1.0).unwrap(), ContactSet::leg()).unwrap();
    let mut plant = QuasistaticPlant::at_rest(heavy, stiffness.clone(), &start).unwrap();
    let model = LimbModel::leg();
    let residual = model.contact_jacobian(&start).unwrap().transpose() * &plant.state().f
        - model.static_load(&start).unwrap();
    assert!(residual.amax() > 5.0, "{residual}");
    let controller = Controller::new(model, stiffness, MpcParams::recommended()).unwrap();
    let task =
        Task::lift_and_return(&start, &Vector::from_row_slice(&GOAL_1), 5.0, FollowerParams::default())
            .unwrap();
    let mut sup = Supervisor::new(controller, task, SafetyParams::default()).unwrap();
    let events = run(&mut sup, &mut plant, 600, |_, _| {});
    assert!(events.is_empty(), "{events:?}");
    assert_eq!(sup.outcome(), &Outcome::Completed);
}

#[test]
fn measured_instability_and_a_move_timeout_retreat_at_once() {
    // A stability margin that no state meets: the measured state counts as
    // unstable, and after `unstable_ticks` (2) ticks the leg is lowered.
    let safety = SafetyParams { min_measured_stability_nm_per_rad: Some(1e6), ..SafetyParams::default() };
    let (mut sup, mut plant) = supervisor(1000.0, MpcParams::recommended(), safety);
    let mut seen = None;
    let ev = run(&mut sup, &mut plant, 600, |k, m| {
        if k == 1 {
            seen = Some(m.state.clone());
        }
    });
    let (k, SafetyEventKind::Unstable { stability_nm_per_rad }, Response::Retreat) = &ev[0] else {
        panic!("{ev:?}")
    };
    assert_eq!(*k, 1, "{ev:?}");
    // The reading is the model's own stability of the measured state.
    let seen = seen.unwrap();
    let expected =
        LimbModel::leg().min_stability(&seen.q, &Stiffness::isotropic(2, 1000.0).unwrap(), &seen.f).unwrap();
    assert!(
        abs_diff_eq!(*stability_nm_per_rad, expected, epsilon = 1e-9),
        "{stability_nm_per_rad} against {expected}"
    );
    assert_eq!(sup.mode(), Mode::Done);
    // A per-move timeout of 2 s: the lift (about 30 s) is stopped on the
    // first tick past it.
    let safety = SafetyParams { move_timeout_s: Some(2.0), ..SafetyParams::default() };
    let (mut sup, mut plant) = supervisor(1000.0, MpcParams::recommended(), safety);
    let ev = run(&mut sup, &mut plant, 600, |_, _| {});
    let (k, SafetyEventKind::MoveTimeout { phase: 0, elapsed_s }, Response::Retreat) = &ev[0] else {
        panic!("{ev:?}")
    };
    assert!(*elapsed_s > 2.0 && *elapsed_s <= 2.0 + DT + 1e-9, "{elapsed_s} s at tick {k}");
    assert_eq!(sup.outcome(), &Outcome::Stopped);
}

#[test]
fn forces_leaning_on_more_friction_than_mu_trip_the_friction_check() {
    // The leg at rest on its model's forces (nearly normal), then a
    // tangential force added to the thigh's contact so that its ratio is
    // 0.3 by construction: above mu (0.15) plus a tolerance of 0.05 it trips
    // after `friction_ticks` ticks, not before; off by default.
    let model = LimbModel::leg();
    let stiffness = Stiffness::isotropic(2, 1000.0).unwrap();
    let rest = MpcState::at_rest(&model, &stiffness, &Vector::from_row_slice(&START)).unwrap();
    let (n, c) = (model.normals(&rest.q).unwrap(), model.tangents(&rest.q).unwrap());
    let normal = -(n[0] * rest.f[0] + n[1] * rest.f[1]);
    let along = c[0] * rest.f[0] + c[1] * rest.f[1];
    let mut leaning = rest.clone();
    for d in 0..2 {
        leaning.f[d] += (0.3 * normal - along) * c[d];
    }
    let run = |p: SafetyParams, ticks: usize| {
        let mut monitor =
            SafetyMonitor::new(model.clone(), stiffness.clone(), MpcParams::recommended(), p).unwrap();
        let mut out = Vec::new();
        for k in 0..ticks {
            let mut m = Measurement::new(k as f64 * DT, if k == 0 { rest.clone() } else { leaning.clone() });
            live_noise(&mut m.state, k);
            let (kinds, readings) = monitor.check(&m, Prediction::Restart).unwrap();
            out.push((kinds, readings));
        }
        out
    };
    let on = SafetyParams { friction_tolerance: Some(0.05), ..SafetyParams::default() };
    let ticks = run(on.clone(), 1 + on.friction_ticks);
    assert!(
        abs_diff_eq!(ticks[1].1.friction_ratio[0], 0.3, epsilon = 1e-6),
        "{:?}",
        ticks[1].1.friction_ratio
    );
    assert!(ticks[0].1.friction_ratio[0] < 0.15, "at rest the model's forces are inside the cone");
    assert!(ticks[..on.friction_ticks].iter().all(|t| t.0.is_empty()), "{ticks:?}");
    let last = &ticks[on.friction_ticks].0;
    assert!(
        matches!(last[..], [SafetyEventKind::FrictionCone { contact: 0, ratio, limit }]
            if (ratio - 0.3).abs() < 1e-6 && (limit - 0.2).abs() < 1e-12),
        "{last:?}"
    );
    assert_eq!(last[0].response(), Response::HoldThenRetreat);
    // Off by default; a tolerance above the ratio does not trip.
    assert!(run(SafetyParams::default(), 5).iter().all(|t| t.0.is_empty()));
    let loose = SafetyParams { friction_tolerance: Some(0.2), ..SafetyParams::default() };
    assert!(run(loose, 5).iter().all(|t| t.0.is_empty()));
    // A negative tolerance is a configuration error naming the field.
    let bad = SafetyParams { friction_tolerance: Some(-0.1), ..SafetyParams::default() };
    assert!(bad.validate().unwrap_err().to_string().contains("friction_tolerance"));
}

/// The external-moment bound at a limb at rest after `ticks` ticks, read
/// by a monitor with `params`, with or without measured centres of
/// pressure; `jump` moves the thigh's reading by that much on the last tick.
fn moment_bound(params: &SafetyParams, pressure: bool, ticks: usize, jump: f64) -> Option<(f64, f64)> {
    let model = LimbModel::leg();
    let stiffness = Stiffness::isotropic(2, 1000.0).unwrap();
    let mut monitor =
        SafetyMonitor::new(model.clone(), stiffness.clone(), MpcParams::recommended(), params.clone())
            .unwrap();
    let rest = MpcState::at_rest(&model, &stiffness, &Vector::from_row_slice(&START)).unwrap();
    let mut out = None;
    for k in 0..ticks {
        let mut m = Measurement::new(k as f64 * DT, rest.clone());
        live_noise(&mut m.state, k);
        if k + 1 == ticks {
            m.state.q[0] += jump;
        }
        if pressure {
            m.pressure_centers_m = Some(m.state.x.clone());
        }
        let (_, r) = monitor.check(&m, Prediction::Restart).unwrap();
        out = r.external_moment_change_nm.zip(r.external_moment_bound_nm);
    }
    out
}

#[test]
fn without_measured_pressure_centres_the_band_holds_half_of_each_pad_times_its_force() {
    // At rest with exact sensing, the band is the margin, the damping term
    // (zero speed: the damping times twice the speed's noise band, zero)
    // and, without centres of pressure, half the pad's width times its
    // normal force at the anchor and now, at the pad's own joint (the
    // shank's pad at the knee, joint 1: the knee is where the bound is
    // tightest relative to the change, and so reported).
    let exact = SafetyParams { sensor_noise: SensorNoise::NONE, ..SafetyParams::default() };
    let margin = exact.max_external_moment_change_nm.unwrap();
    let (_, with) = moment_bound(&exact, true, 6, 0.0).unwrap();
    let (_, without) = moment_bound(&exact, false, 6, 0.0).unwrap();
    assert!(abs_diff_eq!(with, margin, epsilon = 1e-6), "with centres: {with} vs margin {margin}");
    let model = LimbModel::leg();
    let stiffness = Stiffness::isotropic(2, 1000.0).unwrap();
    let rest = MpcState::at_rest(&model, &stiffness, &Vector::from_row_slice(&START)).unwrap();
    let n = model.normals(&rest.q).unwrap();
    let normal = |i: usize| -(n[2 * i] * rest.f[2 * i] + n[2 * i + 1] * rest.f[2 * i + 1]);
    let half = 0.5 * exact.pad_face_width(0);
    // The reported joint is the one nearest its bound; both joints' bands
    // are the margin plus one pad's term, so `without` is one of them.
    let candidates = [margin + 2.0 * half * normal(0), margin + 2.0 * half * normal(1)];
    assert!(candidates.iter().any(|c| (without - c).abs() < 1e-6), "{without} vs {candidates:?}");
}

#[test]
fn a_tick_faster_than_the_quasi_static_gate_is_left_out() {
    // Exact sensing: the gate is the controller's fastest quasi-static
    // speed; a 0.2 rad jump in one tick (0.6 rad/s) is beyond it, so the
    // last tick is not compared and the reading stays the one before.
    let exact = SafetyParams { sensor_noise: SensorNoise::NONE, ..SafetyParams::default() };
    let before = moment_bound(&exact, true, 6, 0.0).unwrap();
    let after = moment_bound(&exact, true, 7, 0.2);
    assert_eq!(after, None, "the gated tick gives no comparison (before: {before:?})");
    // Within the gate (0.05 rad in a tick, 0.15 rad/s) it is compared.
    assert!(moment_bound(&exact, true, 7, 0.05).is_some());
}

#[test]
fn observing_only_records_events_and_never_acts() {
    // The force limit the enforcing supervisor stops on: recorded, and the
    // lift goes on to completion.
    let safety =
        SafetyParams { max_normal_force_n: vec![150.0, LOW_SHANK_LIMIT_N], ..SafetyParams::observing() };
    let (mut sup, mut plant) = supervisor(1000.0, MpcParams::recommended(), safety);
    let events = run(&mut sup, &mut plant, 600, |_, _| {});
    assert!(matches!(events[0], (_, SafetyEventKind::ForceAboveLimit { contact: 1, .. }, Response::None)));
    assert!(events.iter().all(|e| e.2 == Response::None), "{events:?}");
    assert_eq!(sup.outcome(), &Outcome::Completed);

    // The goal the reachability check refuses: not checked, the task runs.
    let (mut sup, mut plant) = supervisor(500.0, MpcParams::recommended(), SafetyParams::observing());
    let x0 = plant.state().x_eq.clone();
    let events = run(&mut sup, &mut plant, 30, |_, _| {});
    assert!(events.iter().all(|e| !matches!(e.1, SafetyEventKind::Unreachable(_))), "{events:?}");
    assert_eq!(sup.outcome(), &Outcome::Running);
    assert_ne!(plant.state().x_eq, x0, "the leg was moved");

    // Every step a zero step: the streak recorded once, the controller's
    // own (zero) steps sent on.
    let (mut sup, mut plant) = failing_solver(SafetyParams::observing());
    let ev = run(&mut sup, &mut plant, 50, |_, _| {});
    let failures: Vec<_> =
        ev.iter().filter(|e| matches!(e.1, SafetyEventKind::SolverFailure { .. })).collect();
    assert_eq!(failures.len(), 1, "{ev:?}");
    assert!(matches!(failures[0], (2, SafetyEventKind::SolverFailure { ticks: 3, .. }, Response::None)));
    assert_eq!(sup.mode(), Mode::Running);
}

#[test]
fn the_controllers_force_reserve_follows_the_sensing_the_supervisor_is_told() {
    use limb_mpc::{ForceReserve, NormalForceReserve};
    let reserve_under = |mpc: MpcParams, noise: SensorNoise| {
        let (sup, _) =
            supervisor(1000.0, mpc, SafetyParams { sensor_noise: noise, ..SafetyParams::default() });
        sup.controller().force_reserve()
    };
    let rec = MpcParams::recommended();
    assert_eq!(rec.normal_force_reserve, ForceReserve::FromSensing);
    // Exact readings need no reserve; realistic ones the derived one.
    assert_eq!(reserve_under(rec.clone(), SensorNoise::NONE), NormalForceReserve::NONE);
    let realistic = reserve_under(rec.clone(), SensorNoise::REALISTIC);
    assert_eq!(realistic, NormalForceReserve::for_sensing(&SensorNoise::REALISTIC, 2));
    assert!(realistic.below_discomfort_n > 12.0, "{realistic:?}");
    // Noisier sensors, a wider reserve.
    let noisy = SensorNoise { force_n: 2.0, ..SensorNoise::REALISTIC };
    assert!(reserve_under(rec.clone(), noisy).below_discomfort_n > realistic.below_discomfort_n);
    // The paper's QP keeps none whatever the sensing; a fixed one is kept.
    assert_eq!(reserve_under(MpcParams::paper(), SensorNoise::REALISTIC), NormalForceReserve::NONE);
    let fixed = NormalForceReserve { above_break_n: 1.0, below_discomfort_n: 2.0 };
    let mpc = MpcParams { normal_force_reserve: ForceReserve::Fixed(fixed), ..rec.clone() };
    assert_eq!(reserve_under(mpc, SensorNoise::NONE), fixed);
    // A sensing whose reserve leaves no force between the bounds is refused by name.
    let hopeless = SensorNoise { force_n: 30.0, ..SensorNoise::REALISTIC };
    let model = LimbModel::leg();
    let k = Stiffness::isotropic(2, 1000.0).unwrap();
    let start = Vector::from_row_slice(&START);
    let task =
        Task::lift_and_return(&start, &Vector::from_row_slice(&GOAL_1), 5.0, FollowerParams::default())
            .unwrap();
    let err = Supervisor::new(
        Controller::new(model, k, rec).unwrap(),
        task,
        SafetyParams { sensor_noise: hopeless, ..SafetyParams::default() },
    )
    .err()
    .map(|e| e.to_string())
    .unwrap_or_default();
    assert!(err.contains("normal_force_reserve"), "{err}");
}

#[test]
fn a_monitor_for_exact_readings_keeps_the_limits_and_drops_the_noise_bands() {
    let (sup, _) = supervisor(1000.0, MpcParams::recommended(), SafetyParams::default());
    let noisy = sup.monitor();
    let exact = noisy.for_exact_readings().unwrap();
    assert_eq!(
        exact.params().sensor_noise,
        SensorNoise { sigmas: noisy.params().sensor_noise.sigmas, ..SensorNoise::NONE }
    );
    assert_eq!(
        SafetyParams { sensor_noise: noisy.params().sensor_noise, ..exact.params().clone() },
        *noisy.params()
    );
    assert_eq!(exact.normal_force_limits_n(), noisy.normal_force_limits_n());
    // The contact check: the paper's f_break for the stated count, where
    // the realistic sensing takes the midpoint for more ticks.
    use limb_mpc::safety::checks::contact::{lost_below_n, lost_ticks};
    assert_eq!((lost_below_n(exact.params()), lost_ticks(exact.params())), (5.0, 2));
    assert_eq!((lost_below_n(noisy.params()), lost_ticks(noisy.params())), (2.5, 8));
}
