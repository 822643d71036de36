//! Whole trials: the paper's Goals 1 and 2, bad configurations, determinism.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use approx::abs_diff_eq;
use limb_sim::trial::{GOAL_1, GOAL_2};
use limb_sim::{SimError, TrialConfig, TrialStatus, run_trial};

fn check_paper_criteria(goal: [f64; 2]) {
    let r = run_trial(&TrialConfig::to_goal(goal)).unwrap();
    let s = &r.summary;
    assert_eq!(s.status, TrialStatus::Completed, "{s:?}");
    assert!(s.success, "{s:?}");
    // The paper's Goal 1, as it reports it: slip <= 0.6 cm, R^2 >= 0.99, max force < 150 N.
    assert!(s.max_slip_cm <= 0.6, "slip {} cm", s.max_slip_cm);
    assert!(s.r2.is_some_and(|r2| r2 >= 0.99), "R^2 {:?} ({:?})", s.r2, s.r2_detail);
    assert!(s.max_force_n.iter().all(|&f| f < 150.0), "forces {:?}", s.max_force_n);
    assert!(s.lift_time_s.unwrap() < s.time_budget_s && s.return_time_s.unwrap() < s.time_budget_s);
    // The time series ends at the start pose.
    let last = r.timeseries.last().unwrap();
    assert!(
        abs_diff_eq!(last.q_rad[0], 0.2, epsilon = 0.01) && (last.q_rad[1] + 0.1).abs() <= 0.01,
        "{:?}",
        last.q_rad
    );
}

#[test]
fn goal_1_nominal_succeeds() {
    check_paper_criteria(GOAL_1);
}

#[test]
fn goal_2_nominal_succeeds() {
    check_paper_criteria(GOAL_2);
}

fn config_field(r: Result<limb_sim::TrialResult, SimError>) -> String {
    match r {
        Err(SimError::Config { field, .. }) => field,
        other => panic!("expected a configuration error, got {other:?}"),
    }
}

#[test]
fn bad_trial_configs_are_rejected_before_a_world_is_built() {
    let base = TrialConfig::default();
    let mut c = base.clone();
    c.stiffness_n_per_m = -500.0;
    assert_eq!(config_field(run_trial(&c)), "stiffness_n_per_m");
    let mut c = base.clone();
    c.goal_rad = vec![0.3, 0.5]; // knee q_s - q_t = +0.2: hyperextended
    assert_eq!(config_field(run_trial(&c)), "goal_rad");
    let mut c = base.clone();
    c.goal_rad = vec![f64::NAN, 0.1];
    assert_eq!(config_field(run_trial(&c)), "goal_rad");
    let mut c = base.clone();
    c.model_mass_factor = 0.0;
    assert_eq!(config_field(run_trial(&c)), "model_mass_factor");
    let mut c = base.clone();
    c.world.ragdoll.thigh_mass_kg = f64::INFINITY;
    assert_eq!(config_field(run_trial(&c)), "ragdoll.thigh_mass_kg");
    // Rates and times that could never finish, or never place the leg.
    let mut c = base.clone();
    c.control_rate_hz = 1e-9;
    assert_eq!(config_field(run_trial(&c)), "control_rate_hz");
    let mut c = base.clone();
    c.timeout_s = 1e9;
    assert_eq!(config_field(run_trial(&c)), "timeout_s");
    let mut c = base.clone();
    c.settle_s = c.timeout_s;
    assert_eq!(config_field(run_trial(&c)), "settle_s");
    // Contact distances are checked by validate(), as by the world.
    let mut c = base.clone();
    c.contact_distances_m = vec![0.2, 5.0];
    assert!(
        matches!(c.validate(), Err(SimError::Config { ref field, .. }) if field == "contact_distances_m[1]")
    );
    // Unknown keys, at the top and nested.
    assert!(matches!(TrialConfig::from_toml("goal = [0.5, 0.1]\n"), Err(SimError::Parse(_))));
    assert!(matches!(TrialConfig::from_toml("[world]\ngravity = 9.8\n"), Err(SimError::Parse(_))));
    assert!(matches!(TrialConfig::from_json(r#"{"mpc": {"alpah": 1.0}}"#), Err(SimError::Parse(_))));
    let ok = TrialConfig::from_toml("goal_rad = [0.471, -0.443]\nstiffness_n_per_m = 2000.0\n").unwrap();
    assert_eq!(ok.goal_rad, GOAL_2);
    assert_eq!(ok.mpc, base.mpc);
}

#[test]
fn the_same_config_gives_bit_identical_results() {
    let c = TrialConfig { goal_rad: vec![0.3, -0.2], hold_s: 0.5, settle_s: 0.5, ..TrialConfig::default() };
    let a = run_trial(&c).unwrap();
    let b = run_trial(&c).unwrap();
    assert!(!a.timeseries.is_empty());
    assert_eq!(a.timeseries, b.timeseries);
    assert_eq!(a.summary, b.summary);
}

#[test]
fn results_are_written_with_the_documented_keys() {
    let c = TrialConfig { goal_rad: vec![0.3, -0.2], hold_s: 0.5, settle_s: 0.5, ..TrialConfig::default() };
    let r = run_trial(&c).unwrap();
    let dir = std::env::temp_dir().join(format!("limb-sim-test-{}", std::process::id()));
    r.write(&dir).unwrap();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    for key in [
        "success",
        "status",
        "goal",
        "time_budget_s",
        "lift_time_s",
        "return_time_s",
        "mean_slip_cm",
        "max_slip_cm",
        "r2",
        "max_force_n",
    ] {
        assert!(summary.get(key).is_some(), "summary.json lacks {key}");
    }
    let csv = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    assert!(header.starts_with("t_s,q0_rad,q1_rad,x_eq0_x_m"));
    assert_eq!(lines.count(), r.timeseries.len());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_paper_preset_runs_the_papers_controller_unsupervised() {
    use limb_mpc::{Preset, Response};
    use limb_sim::{EffectorRotation, Stiffness};
    let cfg = TrialConfig::for_preset(Preset::Paper);
    assert!(!cfg.safety.enforce);
    assert!(matches!(cfg.world.effector.rotation, EffectorRotation::Servo { .. }));
    assert_eq!(cfg.mpc.f_break_n, 5.0);
    assert!(TrialConfig::for_preset(Preset::Recommended).safety.enforce);
    // Goal 1 at low stiffness, which the recommended preset's reachability
    // check refuses at t = 0: the paper's controller tries it, and whatever
    // the supervisor sees is recorded only.
    let mut cfg = cfg.with_stiffness(Stiffness::Low);
    cfg.goal_rad = GOAL_1.to_vec();
    let r = run_trial(&cfg).unwrap();
    assert!(!matches!(r.summary.status, TrialStatus::Refused { .. } | TrialStatus::SafetyStop { .. }));
    assert!(r.summary.events.iter().all(|e| e.response == Response::None), "{:?}", r.summary.events);
    // It moved the leg: more than the one tick of a refusal, toward the goal.
    assert!(r.timeseries.len() > 3);
    assert!(r.timeseries.iter().any(|row| row.q_rad[0] > cfg.start_rad[0] + 0.05));
}
