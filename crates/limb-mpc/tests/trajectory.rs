//! Trajectory generation and following (Section IV-B).

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use approx::{abs_diff_eq, assert_abs_diff_eq};
use limb_model::Vector;
use limb_mpc::{FollowerParams, Task, TaskPhase, Trajectory, WaypointFollower};

fn v(a: f64, b: f64) -> Vector {
    Vector::from_vec(vec![a, b])
}

#[test]
fn waypoints_are_evenly_spaced_and_end_at_the_goal() {
    let (start, goal) = (v(0.2, -0.1), v(0.628, 0.385));
    let t = Trajectory::new(&start, &goal, 0.01).unwrap();
    // max |delta| = 0.485 rad -> ceil(48.5) = 49 waypoints.
    assert_eq!(t.waypoints().len(), 49);
    assert_abs_diff_eq!(t.goal(), &goal, epsilon = 1e-15);
    let mut prev = start.clone();
    for w in t.waypoints() {
        let step = w - &prev;
        assert!(step.amax() <= 0.01 + 1e-15, "step {step}");
        // Evenly spaced per joint: every step is the same.
        assert_abs_diff_eq!(step, (&goal - &start) / 49.0, epsilon = 1e-12);
        prev = w.clone();
    }
    // A zero move has one waypoint, the goal.
    assert_eq!(Trajectory::new(&start, &start, 0.01).unwrap().waypoints().len(), 1);
    assert!(Trajectory::new(&start, &v(f64::NAN, 0.0), 0.01).is_err());
    assert!(Trajectory::new(&start, &goal, 0.0).is_err());
}

#[test]
fn follower_advances_within_thresholds() {
    let p = FollowerParams::default();
    let mut f = WaypointFollower::new(&v(0.0, 0.0), &v(0.1, 0.0), p).unwrap();
    // At the start every waypoint within 0.05 rad is passed at once: the
    // active one is the first more than 0.05 away (0.06).
    let out = f.update(&v(0.0, 0.0)).unwrap();
    assert_eq!(out.active, 5);
    assert!(abs_diff_eq!(out.dq_des[0], 0.06, epsilon = 1e-12) && !out.reached);
    // Near the goal but not within 0.01: the last waypoint is active, not reached.
    let out = f.update(&v(0.085, 0.0)).unwrap();
    assert_eq!(out.active, 9);
    assert!(!out.reached);
    let out = f.update(&v(0.095, 0.005)).unwrap();
    assert!(out.reached);
    assert!(f.update(&v(f64::NAN, 0.0)).is_err());
}

#[test]
fn task_chains_lift_hold_and_return() {
    let (start, goal) = (v(0.2, -0.1), v(0.3, 0.0));
    let mut task = Task::lift_and_return(&start, &goal, 2.0, FollowerParams::default()).unwrap();
    assert_eq!(task.phases().len(), 3);
    // Teleport the "limb" to each commanded target.
    let mut q = start.clone();
    let mut t = 0.0;
    let mut saw_hold = false;
    while !task.is_done() && t < 100.0 {
        let cmd = task.update(&q, t).unwrap();
        saw_hold |= cmd.phase == 1;
        q += &cmd.dq_des;
        t += 1.0 / 3.0;
    }
    assert!(task.is_done() && saw_hold);
    let ends = task.phase_end_times_s();
    assert_eq!(ends.len(), 3);
    assert!(ends[1] - ends[0] >= 2.0 - 1e-9, "hold lasted {}", ends[1] - ends[0]);
    assert_abs_diff_eq!(q, start, epsilon = 0.01);
    assert_eq!(task.progress(), 1.0);
    // After completion the task keeps holding the last goal.
    let cmd = task.update(&(&start + v(0.02, 0.0)), t).unwrap();
    assert!(cmd.done && abs_diff_eq!(cmd.dq_des[0], -0.02, epsilon = 0.011));
    // Bad phases are rejected.
    assert!(
        Task::new(&start, vec![TaskPhase::Hold { duration_s: -1.0 }], FollowerParams::default()).is_err()
    );
    assert!(Task::new(&start, vec![TaskPhase::Move { goal: vec![0.1] }], FollowerParams::default()).is_err());
}

/// A lift that cannot finish is abandoned after a timeout and the limb sent
/// back: the lift phase ends at the abort, the hold and the planned return
/// are dropped, and the new move brings the limb to the start.
#[test]
fn task_abort_sends_the_limb_back() {
    let (start, goal) = (v(0.2, -0.1), v(0.6, 0.4));
    let mut task = Task::lift_and_return(&start, &goal, 2.0, FollowerParams::default()).unwrap();
    // A limb that stops halfway: the commands are ignored past q_t = 0.4.
    let mut q = start.clone();
    let mut t = 0.0;
    while task.phase_elapsed_s(t) < 20.0 {
        let cmd = task.update(&q, t).unwrap();
        assert_eq!(cmd.phase, 0);
        q += &cmd.dq_des;
        q[0] = q[0].min(0.4);
        t += 1.0 / 3.0;
    }
    assert!(task.aborted_phase().is_none());
    task.abort_to(&start, t).unwrap();
    assert_eq!(task.aborted_phase(), Some(0));
    assert_eq!(task.phases().len(), 2);
    assert_eq!(task.phase_end_times_s(), &[t]);
    assert_eq!(task.phase_elapsed_s(t), 0.0);
    while !task.is_done() && t < 100.0 {
        let cmd = task.update(&q, t).unwrap();
        assert!(cmd.phase == 1 || cmd.done, "phase {}", cmd.phase);
        q += &cmd.dq_des;
        t += 1.0 / 3.0;
    }
    assert!(task.is_done());
    assert_abs_diff_eq!(&q, &start, epsilon = 0.01);
    // Aborting a finished task sends the limb somewhere else; bad input is an error.
    task.abort_to(&goal, t).unwrap();
    assert!(!task.is_done() && task.aborted_phase() == Some(0));
    assert!(task.abort_to(&v(f64::NAN, 0.0), t).is_err());
    assert!(task.abort_to(&start, f64::INFINITY).is_err());
    assert!(task.abort_to(&Vector::zeros(3), t).is_err());
}
