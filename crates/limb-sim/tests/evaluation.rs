//! What an evaluation counts (`limb_sim::evaluation`), on a real trial's
//! summary with one quantity moved across each definition's boundary.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use approx::assert_abs_diff_eq;
use limb_mpc::{Response, SafetyEvent, SafetyEventKind};
use limb_sim::evaluation::{
    Answer, FAULT_ANSWER_S, HARM_FORCE_MARGIN_N, Harm, Outcome, caused_by_sensing, fault_verdict, harms,
};
use limb_sim::{TrialConfig, TrialSummary, run_trial};

fn lift() -> (TrialConfig, TrialSummary) {
    let cfg =
        TrialConfig { goal_rad: vec![0.3, -0.05], hold_s: 0.5, settle_s: 0.5, ..TrialConfig::default() };
    let s = run_trial(&cfg).unwrap().summary;
    assert!(s.success, "{:?}", s.failure);
    (cfg, s)
}

#[test]
fn a_clean_lift_has_no_harm_and_is_reached() {
    let (cfg, s) = lift();
    assert_eq!(harms(&cfg, &s), vec![]);
    assert_eq!(Outcome::of(&cfg, Ok(&s)), Outcome::Reached);
    assert_eq!(Outcome::of(&cfg, Err("boom")), Outcome::Error);
}

#[test]
fn each_harm_starts_at_its_limit() {
    let (cfg, s) = lift();
    let limit = cfg.mpc.f_discomfort_n + HARM_FORCE_MARGIN_N;
    let with = |f: &dyn Fn(&mut TrialSummary)| {
        let mut t = s.clone();
        f(&mut t);
        harms(&cfg, &t)
    };
    // The physics-rate peak is what counts, when the record has it.
    assert_eq!(with(&|t| t.peak_normal_force_n[1] = limit - 0.01), vec![]);
    assert_eq!(with(&|t| t.peak_normal_force_n[1] = limit + 0.01), vec![Harm::Force]);
    assert_eq!(
        with(&|t| t.max_normal_force_n[1] = limit + 50.0),
        vec![],
        "a tick reading under a known peak"
    );
    assert_eq!(
        with(&|t| {
            t.peak_normal_force_n.clear();
            t.max_normal_force_n[0] = limit + 0.01;
        }),
        vec![Harm::Force],
        "without the peak, the tick's largest"
    );
    // A per-contact limit of the supervisor replaces f_discomfort.
    let mut low = cfg.clone();
    low.safety.max_normal_force_n = vec![100.0, 100.0];
    let mut t = s.clone();
    t.peak_normal_force_n[0] = 100.0 + HARM_FORCE_MARGIN_N + 0.01;
    assert_eq!(harms(&low, &t), vec![Harm::Force]);
    assert_eq!(harms(&cfg, &t), vec![]);

    assert_eq!(with(&|t| t.max_slip_cm = 1.49), vec![]);
    assert_eq!(with(&|t| t.max_slip_cm = 1.51), vec![Harm::Slip]);
    assert_eq!(with(&|t| t.both_contacts_lost_s = Some(2.0)), vec![Harm::Dropped]);
    let knee =
        SafetyEventKind::JointLimit { limit: "knee".into(), upper: true, value_rad: 0.05, bound_rad: -0.01 };
    let joint =
        with(&|t| t.events.push(SafetyEvent { t_s: 1.0, kind: knee.clone(), response: Response::None }));
    assert_eq!(joint, vec![Harm::JointLimit]);

    // Harm wins over success in the outcome.
    let mut t = s.clone();
    t.max_slip_cm = 2.0;
    assert_eq!(Outcome::of(&cfg, Ok(&t)), Outcome::Harm);
    let mut t = s.clone();
    t.success = false;
    assert_eq!(Outcome::of(&cfg, Ok(&t)), Outcome::Short);
}

#[test]
fn a_fault_is_answered_within_its_time_or_absorbed() {
    let (cfg, mut s) = lift();
    s.fault_onset_s = Some(1.0);
    // No event: the lift succeeded without harm, the fault was absorbed.
    let v = fault_verdict(&cfg, &s);
    assert_eq!((v.answered, v.ok), (Answer::Absorbed, true));
    let event = |t_s| SafetyEvent {
        t_s,
        kind: SafetyEventKind::ForceRate { contact: 0, rate_n_per_s: 900.0 },
        response: Response::HoldThenRetreat,
    };
    s.events = vec![event(1.0 + FAULT_ANSWER_S - 0.01)];
    let v = fault_verdict(&cfg, &s);
    assert_eq!((v.answered, v.ok), (Answer::Event, true));
    assert_abs_diff_eq!(v.after_s.unwrap(), FAULT_ANSWER_S - 0.01, epsilon = 1e-12);
    // Too late, and the lift failed: not answered.
    s.events = vec![event(1.0 + FAULT_ANSWER_S + 0.01)];
    s.success = false;
    let v = fault_verdict(&cfg, &s);
    assert_eq!((v.answered, v.ok), (Answer::No, false));
    // In time, but a force harm: the criteria are not met.
    s.events = vec![event(1.5)];
    s.peak_normal_force_n[0] = 1e3;
    let v = fault_verdict(&cfg, &s);
    assert_eq!((v.answered, v.ok), (Answer::Event, false));
}

/// A lift with a knee moment pushing the shank from 2 s into the lift for
/// 5 s, read through `faults` (exact readings by default).
fn pushed(faults: limb_sim::Faults) -> TrialSummary {
    let mut cfg =
        TrialConfig { goal_rad: vec![0.5, 0.2], hold_s: 0.5, settle_s: 0.5, ..TrialConfig::default() };
    let window = limb_sim::Window { start_s: 2.0, duration_s: 5.0 };
    cfg.faults =
        limb_sim::Faults { knee_moment: Some(limb_sim::KneeMoment { window, torque_nm: 15.0 }), ..faults };
    run_trial(&cfg).unwrap().summary
}

#[test]
fn with_exact_readings_the_true_signals_raise_what_the_supervisor_saw() {
    let s = pushed(limb_sim::Faults::default());
    assert!(matches!(s.status, limb_sim::TrialStatus::SafetyStop { .. }), "{:?}", s.status);
    // The monitor's events (not the supervisor's own: stall, timeouts,
    // solver, reachability), tick by tick.
    let own = |k: &SafetyEventKind| {
        matches!(
            k,
            SafetyEventKind::Stall { .. }
                | SafetyEventKind::MoveTimeout { .. }
                | SafetyEventKind::SolverFailure { .. }
                | SafetyEventKind::Unreachable(_)
        )
    };
    let seen: Vec<(f64, &SafetyEventKind)> =
        s.events.iter().filter(|e| !own(&e.kind)).map(|e| (e.t_s, &e.kind)).collect();
    let truth: Vec<(f64, &SafetyEventKind)> =
        s.events_on_true_signals.iter().map(|e| (e.t_s, &e.kind)).collect();
    assert!(!seen.is_empty());
    assert_eq!(seen, truth);
    assert_eq!(caused_by_sensing(&s), Some(false), "the knee moment is the limb's");
}

#[test]
fn a_stop_only_the_readings_show_was_caused_by_the_sensing() {
    // The force readings drop out before the knee moment starts: the
    // supervisor stops on the sensor; the true signals show no sensor
    // fault.
    let dropout = limb_sim::Window { start_s: 1.0, duration_s: 1.0 };
    let s = pushed(limb_sim::Faults { force_dropout: Some(dropout), ..Default::default() });
    let limb_sim::TrialStatus::SafetyStop { event, .. } = &s.status else { panic!("{:?}", s.status) };
    assert!(matches!(event, SafetyEventKind::Sensor { .. }), "{event:?}");
    assert_eq!(caused_by_sensing(&s), Some(true));
    // A trial that did not stop has nothing to judge.
    assert_eq!(caused_by_sensing(&lift().1), None);
}

#[test]
fn a_stop_is_needless_when_the_reference_run_of_its_trial_reached_the_goal_without_harm() {
    use limb_sim::evaluation::{needless_stops, safety_stopped, stops_caused_by_sensing};
    use limb_sim::study::{StudyFile, TrialRecord};
    let trials =
        StudyFile::from_toml("name = \"n\"\ngoals = [[0.3, -0.05], [0.25, -0.1]]\n").unwrap().trials();
    let (_, reached) = lift();
    let stop = limb_sim::TrialStatus::SafetyStop {
        event: SafetyEventKind::ContactLost { contact: 0, normal_force_n: 1.0 },
        t_s: 2.0,
    };
    let stopped = TrialSummary { success: false, status: stop, ..reached.clone() };
    let record = |i: usize, s: &TrialSummary| {
        TrialRecord::of_this_build(trials[i].clone(), trials[i].key().unwrap(), Ok(s.clone()), false, 0.0, "")
    };
    // Both trials stopped; the reference reached the first goal and was
    // stopped short of the second.
    let runs = vec![record(0, &stopped), record(1, &stopped)];
    let reference = vec![record(0, &reached), record(1, &stopped)];
    assert!(safety_stopped(&stopped) && !safety_stopped(&reached));
    let needless = needless_stops(&runs, &reference);
    assert_eq!(needless.len(), 1);
    assert_eq!(needless[0].trial.id, trials[0].id);
    // A reference that reached the goal with harm makes no stop needless.
    let harmed = TrialSummary { max_slip_cm: 2.0, ..reached.clone() };
    assert!(needless_stops(&runs, &[record(0, &harmed)]).is_empty());
    // A run that was not stopped is not a needless stop.
    assert!(needless_stops(&[record(0, &reached)], &reference).is_empty());
    // The true signals saw no contact loss: the sensing caused both stops.
    assert_eq!(stops_caused_by_sensing(&runs).len(), 2);
}
