//! The 3D supervisor (`SpatialSupervisor`): it follows the task with the
//! controller while the readings are healthy; on a contact lost it undoes
//! the last command, holds for `hold_before_retreat_s`, then lowers the
//! effectors back along the path they were commanded by, never more than
//! the step limit per effector per tick, to where the task began; observing
//! only, it reports and acts on nothing.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use limb_model::{Matrix, SpatialModel, Vector};
use limb_mpc::safety::checks::contact::lost_ticks;
use limb_mpc::spatial::{
    SpatialController, SpatialEffectors, SpatialHolding, SpatialMeasurement, SpatialMethod, SpatialMonitor,
    SpatialQpParams, SpatialSupervisor, SpatialTick, spatial_holding,
};
use limb_mpc::{
    Command, FollowerParams, Mode, Outcome, ReachabilityPolicy, Response, SafetyEvent, SafetyEventKind,
    SafetyParams, Sensor, SensorFault, Task,
};

const DT: f64 = 1.0 / 3.0;

fn leg() -> (SpatialModel, SpatialEffectors, Matrix) {
    let e = SpatialEffectors::patches(2, 2).unwrap();
    let k = e.shared_stiffness(&[1000.0, 1000.0]).unwrap();
    (SpatialModel::leg().with_patches(0.075).unwrap(), e, k)
}

fn qp() -> SpatialQpParams {
    SpatialQpParams {
        mu: 0.5,
        joint_limits_rad: limb_model::spatial::LEG3D_RANGES_RAD.to_vec(),
        ..SpatialQpParams::default()
    }
}

/// The held leg's angles, forces and pad centres, and a supervisor of a
/// lift from there whose effectors begin at the pads. The start is stable
/// for the model's own masses but not at the heavy end of its stated band,
/// which the supervisor would refuse (spatial_reach.rs): these tests are of
/// what comes after the start, so that check is off.
fn setup(safety: SafetyParams) -> (Vector, Vector, Vector, SpatialSupervisor) {
    let safety = SafetyParams { reachability: ReachabilityPolicy::Off, ..safety };
    let (m, e, k) = leg();
    let q = Vector::from_row_slice(&[0.3, 0.0, 0.0, -0.2]);
    let SpatialHolding::Holdable { forces_n, .. } = spatial_holding(&m, &e, &k, &q, &qp()).unwrap() else {
        panic!("not holdable")
    };
    let x = m.contact_positions(&q).unwrap();
    let pads =
        Vector::from_fn(6, |r, _| 0.5 * (x[3 * (2 * (r / 3)) + r % 3] + x[3 * (2 * (r / 3) + 1) + r % 3]));
    let controller =
        SpatialController::new(m.clone(), e.clone(), k.clone(), qp(), SpatialMethod::WarmActiveSet).unwrap();
    let monitor = SpatialMonitor::new(m, e, k, qp().joint_limits_rad, 150.0, safety).unwrap();
    let goal = Vector::from_row_slice(&[0.5, 0.1, 0.0, -0.3]);
    let task = Task::lift_and_return(&q, &goal, 1.0, FollowerParams::default()).unwrap();
    let sup = SpatialSupervisor::new(controller, monitor, task, pads.clone()).unwrap();
    (q, forces_n, pads, sup)
}

/// The largest of the effectors' moves between two commands, m.
fn largest_move(a: &Vector, b: &Vector) -> f64 {
    (a - b).as_slice().chunks(3).map(|u| u.iter().map(|v| v * v).sum::<f64>().sqrt()).fold(0.0, f64::max)
}

#[test]
fn a_lost_contact_is_held_then_retreated_along_the_path_within_the_step_limit() {
    // The QP cannot keep the unloaded pad's force at f_break: the solver's
    // failures would stop the lift first (after 3 ticks); counted later
    // here, so that the contact check is the one answered. Under a leg
    // that does not move, an unloaded pad is also a moment the model does
    // not explain: that check is off here (its own test is in
    // spatial_safety.rs).
    let safety = SafetyParams {
        solver_failure_ticks: 100,
        max_external_moment_change_nm: None,
        ..SafetyParams::default()
    };
    let (q, f, pads, mut sup) = setup(safety);
    let limit = qp().step_limit_m;
    let mut tick = 0usize;
    let mut read = |sup: &mut SpatialSupervisor, f: &Vector| {
        tick += 1;
        tick_live(sup, tick, &q, f, &pads)
    };
    let mut commanded = vec![pads.clone()];
    for _ in 0..4 {
        let t = read(&mut sup, &f);
        assert!(t.events.is_empty(), "{:?}", t.events);
        let Command::Move { x_eq } = t.command else { panic!("{:?}", t.command) };
        assert!(largest_move(&x_eq, commanded.last().unwrap()) <= limit * (1.0 + 1e-6));
        commanded.push(x_eq);
    }
    assert!(largest_move(commanded.last().unwrap(), &pads) > 0.0, "the lift moved nothing");
    // The shank pad unloaded: lost after the contact check's ticks.
    let mut off = f.clone();
    off.rows_mut(6, 6).scale_mut(0.01);
    let mut stop = None;
    for _ in 0..lost_ticks(&SafetyParams::default()) {
        let t = read(&mut sup, &off);
        if let Some(e) = t.events.first() {
            assert!(matches!(e.kind, SafetyEventKind::ContactLost { contact: 1, .. }), "{e:?}");
            assert_eq!(e.response, Response::HoldThenRetreat);
            stop = Some(t);
            break;
        }
        let Command::Move { x_eq } = t.command else { panic!("{:?}", t.command) };
        commanded.push(x_eq);
    }
    let stop = stop.expect("no contact-lost event");
    // The command after which the event was measured is undone: the hold
    // goes back to the one before it.
    let undone = commanded[commanded.len() - 2].clone();
    assert_eq!(stop.mode, Mode::Holding);
    assert_eq!(stop.command, Command::Hold { x_eq: undone.clone() });
    assert_eq!(*sup.outcome(), Outcome::Stopped);
    // Held for hold_before_retreat_s, then back along the path to the start.
    let mut last = undone;
    let mut holds = 1;
    let mut done = false;
    for _ in 0..200 {
        let t = read(&mut sup, &off);
        assert!(t.events.iter().all(|e| e.response == Response::None), "{:?}", t.events);
        let next = t.command.x_eq().clone();
        assert!(largest_move(&next, &last) <= limit * (1.0 + 1e-9), "{}", largest_move(&next, &last));
        match t.command {
            Command::Hold { .. } => holds += 1,
            Command::Retreat { .. } => {}
            Command::Done { .. } => {
                done = true;
                assert_eq!(next, pads, "the retreat ends where the task began");
                break;
            }
            Command::Move { .. } => panic!("moving after a stop"),
        }
        last = next;
    }
    assert!(done, "the retreat did not end");
    let hold_ticks = (SafetyParams::default().hold_before_retreat_s / DT).round() as usize;
    assert_eq!(holds, hold_ticks, "held {holds} ticks");
    assert_eq!(sup.mode(), Mode::Done);
}

/// Tick `tick` (at `tick` control periods) on readings that differ from
/// the last by a nanounit per tick, as a live sensor's never repeat bit for
/// bit (a non-finite reading stays non-finite).
fn tick_live(sup: &mut SpatialSupervisor, tick: usize, q: &Vector, f: &Vector, pads: &Vector) -> SpatialTick {
    let live = |v: &Vector| v.add_scalar(1e-9 * tick as f64);
    let (q, f, pads) = (live(q), live(f), live(pads));
    let m = SpatialMeasurement {
        t_s: tick as f64 * DT,
        q: &q,
        forces_n: &f,
        pads_m: &pads,
        pending_m: None,
        pressure_along_m: None,
    };
    sup.tick(m).unwrap()
}

#[test]
fn observing_only_it_reports_and_keeps_following_the_task() {
    let (q, f, pads, mut sup) = setup(SafetyParams { enforce: false, ..SafetyParams::default() });
    let mut off = f.clone();
    off.rows_mut(6, 6).scale_mut(0.01);
    let mut reported = Vec::new();
    for tick in 1..=12 {
        let t = tick_live(&mut sup, tick, &q, if tick > 2 { &off } else { &f }, &pads);
        assert!(matches!(t.command, Command::Move { .. }), "{:?}", t.command);
        reported.extend(t.events);
    }
    assert!(reported.iter().any(|e| matches!(e.kind, SafetyEventKind::ContactLost { contact: 1, .. })));
    assert!(reported.iter().all(|e| e.response == Response::None));
    assert_eq!(*sup.outcome(), Outcome::Running);
}

#[test]
fn a_start_of_the_wrong_length_is_refused_by_name() {
    let (m, e, k) = leg();
    let controller =
        SpatialController::new(m.clone(), e.clone(), k.clone(), qp(), SpatialMethod::WarmActiveSet).unwrap();
    let monitor = SpatialMonitor::new(m, e, k, vec![], 150.0, SafetyParams::default()).unwrap();
    let q = Vector::from_row_slice(&[0.3, 0.0, 0.0, -0.2]);
    let task = Task::lift_and_return(&q, &q, 1.0, FollowerParams::default()).unwrap();
    let err = SpatialSupervisor::new(controller, monitor, task, Vector::zeros(5)).unwrap_err();
    assert!(err.to_string().contains("x_eq_m"), "{err}");
}

#[test]
fn a_reading_that_cannot_be_true_holds_the_effectors_until_the_sensors_recover() {
    // As the planar supervisor: non-finite forces are a sensor fault, not
    // an error; the effectors hold still until sensor_recovery_ticks sane
    // readings in a row, then the retreat begins.
    let (q, f, pads, mut sup) = setup(SafetyParams::default());
    let nan = Vector::from_element(f.len(), f64::NAN);
    let mut held_at = None;
    for tick in 1..=12 {
        let t = tick_live(&mut sup, tick, &q, if tick == 3 { &nan } else { &f }, &pads);
        let recovery = SafetyParams::default().sensor_recovery_ticks;
        match tick {
            1 | 2 => assert!(matches!(t.command, Command::Move { .. }), "{:?}", t.command),
            3 => {
                assert!(
                    matches!(
                        t.events[..],
                        [SafetyEvent {
                            kind: SafetyEventKind::Sensor {
                                sensor: Sensor::Forces,
                                fault: SensorFault::NonFinite
                            },
                            response: Response::HoldUntilSane,
                            ..
                        }]
                    ),
                    "{:?}",
                    t.events
                );
                assert_eq!(t.mode, Mode::SensorHold);
                held_at = Some(t.command.x_eq().clone());
            }
            k if k <= 3 + recovery => {
                assert_eq!(t.command, Command::Hold { x_eq: held_at.clone().unwrap() });
            }
            _ => {
                assert!(
                    matches!(t.command, Command::Retreat { .. } | Command::Done { .. }),
                    "{:?}",
                    t.command
                );
                if t.command.is_done() {
                    assert_eq!(t.command.x_eq(), &pads, "the retreat ends where the task began");
                    return;
                }
            }
        }
    }
    panic!("the retreat did not end");
}

/// The angle observer: a gain outside (0, 1] is refused by name; at 1 the
/// supervisor commands what it commands without one; below 1 the
/// task and the controller see the readings pulled towards the last step's
/// prediction (the leg here stays where it is while the controller
/// predicts it moving, so the commands differ from the second tick on).
#[test]
fn the_angle_observer_blends_the_readings_with_the_prediction() {
    for bad in [0.0, -0.5, 1.5, f64::NAN] {
        let (_, _, _, sup) = setup(SafetyParams::default());
        let err = sup.with_angle_filter(bad).unwrap_err().to_string();
        assert!(err.contains("angle_filter_gain"), "{err}");
    }
    let run = |gain: Option<f64>| {
        let (q, f, pads, sup) = setup(SafetyParams { enforce: false, ..SafetyParams::default() });
        let mut sup = match gain {
            Some(g) => sup.with_angle_filter(g).unwrap(),
            None => sup,
        };
        (1..=4)
            .map(|tick| tick_live(&mut sup, tick, &q, &f, &pads).command.x_eq().clone())
            .collect::<Vec<_>>()
    };
    let raw = run(None);
    // Gain 1 is the raw reading, to the rounding of `p + (q - p)`.
    assert!(run(Some(1.0)).iter().zip(&raw).all(|(a, b)| largest_move(a, b) < 1e-12), "gain 1");
    let blended = run(Some(0.5));
    assert_eq!(blended[0], raw[0], "no prediction yet on the first tick: the raw reading");
    assert!(blended[1..].iter().zip(&raw[1..]).any(|(a, b)| largest_move(a, b) > 1e-9), "{blended:?}");
}

/// The lift of `setup` by a controller with `qp`, its supervisor observing
/// only, with the angle observer at `gain` when given.
fn observing(qp: SpatialQpParams, gain: Option<f64>) -> (Vector, Vector, Vector, SpatialSupervisor) {
    let (q, f, pads, _) = setup(SafetyParams::default());
    let (m, e, k) = leg();
    let controller =
        SpatialController::new(m.clone(), e.clone(), k.clone(), qp.clone(), SpatialMethod::WarmActiveSet)
            .unwrap();
    let safety =
        SafetyParams { enforce: false, reachability: ReachabilityPolicy::Off, ..SafetyParams::default() };
    let monitor = SpatialMonitor::new(m, e, k, qp.joint_limits_rad, 150.0, safety).unwrap();
    let goal = Vector::from_row_slice(&[0.5, 0.1, 0.0, -0.3]);
    let task = Task::lift_and_return(&q, &goal, 1.0, FollowerParams::default()).unwrap();
    let sup = SpatialSupervisor::new(controller, monitor, task, pads.clone()).unwrap();
    let sup = match gain {
        Some(g) => sup.with_angle_filter(g).unwrap(),
        None => sup,
    };
    (q, f, pads, sup)
}

/// A relaxed step's linear prediction violates the constraints it relaxed,
/// so the supervisor neither checks the next reading against it nor lets
/// the angle observer blend with it. Here no pad can be pressed at 140 N
/// within one step, so every step is the relaxed QP's: with the observer
/// on, the commands are those without it (it never has a prediction),
/// where with the bound lifted (steps solved) they differ.
#[test]
fn a_relaxed_steps_prediction_is_neither_checked_nor_blended() {
    let run = |f_break_n: f64, gain: Option<f64>| {
        let qp = SpatialQpParams { f_break_n, relax_on_failure: true, ..qp() };
        let (q, f, pads, mut sup) = observing(qp, gain);
        (1..=4)
            .map(|tick| {
                let t = tick_live(&mut sup, tick, &q, &f, &pads);
                (t.command.x_eq().clone(), t.step.map(|s| s.relaxed))
            })
            .collect::<Vec<_>>()
    };
    let relaxed = run(140.0, None);
    assert!(relaxed.iter().all(|(_, r)| *r == Some(true)), "{relaxed:?}");
    let filtered = run(140.0, Some(0.5));
    assert!(filtered.iter().zip(&relaxed).all(|(a, b)| largest_move(&a.0, &b.0) < 1e-12), "{filtered:?}");
    let solved = run(5.0, None);
    assert!(solved.iter().all(|(_, r)| *r == Some(false)), "{solved:?}");
    let solved_filtered = run(5.0, Some(0.5));
    assert!(solved_filtered[1..].iter().zip(&solved[1..]).any(|(a, b)| largest_move(&a.0, &b.0) > 1e-9));
}

/// A failed solve commands no step; the prediction beside it is the
/// pending settling carried through the linear model, and it is checked
/// and blended as a solved step's (near a fold of the potential it is off
/// by radians, and the mismatch it raises is the first sign of the fold),
/// unlike a relaxed step's.
#[test]
fn a_failed_steps_prediction_is_checked_and_blended() {
    let run = |gain: Option<f64>| {
        // Above the pads' 140 N nothing holds this leg: every step fails.
        let qp = SpatialQpParams { f_break_n: 140.0, ..qp() };
        let (q, f, pads, mut sup) = observing(qp, gain);
        // The effectors still on their way to their last command: 5 mm up
        // each, which the settling prediction carries forward.
        let pending = Vector::from_row_slice(&[0.0, 0.0, 0.005, 0.0, 0.0, 0.005]);
        (1..=14)
            .map(|tick| {
                let live = |v: &Vector| v.add_scalar(1e-9 * tick as f64);
                let (q, f, pads) = (live(&q), live(&f), live(&pads));
                let m = SpatialMeasurement {
                    t_s: tick as f64 * DT,
                    q: &q,
                    forces_n: &f,
                    pads_m: &pads,
                    pending_m: Some(&pending),
                    pressure_along_m: None,
                };
                let t = sup.tick(m).unwrap();
                let step = t.step.as_ref().map(|s| (s.solver, s.dq_pred.amax()));
                (t.task.map(|c| c.dq_des), step, sup.readings().mismatch_rad)
            })
            .collect::<Vec<_>>()
    };
    let failed = run(None);
    for (_, step, _) in &failed {
        let (solver, predicted) = step.unwrap();
        assert_eq!(solver, limb_mpc::QpSolverUsed::None);
        assert!(predicted > 1e-4, "{failed:?}");
    }
    // The mismatch check reads it once its window is full ...
    assert!(failed.last().unwrap().2.is_some(), "{failed:?}");
    // ... and the observer blends with it.
    let filtered = run(Some(0.5));
    assert!(filtered[1..].iter().zip(&failed[1..]).all(|(a, b)| a.0 != b.0), "{filtered:?}");
}
