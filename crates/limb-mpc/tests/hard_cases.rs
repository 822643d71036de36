//! Hard cases: infeasible states, joint limits, bad input, solver failure.
//! In all of them the command satisfies the step limits exactly.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use approx::{abs_diff_eq, assert_abs_diff_eq};
use limb_model::{LimbModel, Stiffness, Vector};
use limb_mpc::quasistatic::{QuasistaticPlant, run_closed_loop};
use limb_mpc::{
    ConstraintFamily, Controller, FollowerParams, MpcError, MpcParams, MpcState, QpMethod, QpSolverUsed,
    StepResult, StepStatus, Task,
};

fn setup() -> (Controller, MpcState) {
    let model = LimbModel::leg();
    let k = Stiffness::isotropic(2, 1000.0).unwrap();
    let state = MpcState::at_rest(&model, &k, &Vector::from_vec(vec![0.2, -0.1])).unwrap();
    (Controller::new(model, k, MpcParams::default()).unwrap(), state)
}

fn assert_step_limits(r: &StepResult) {
    for v in r.dx_eq.iter() {
        assert!(v.abs() <= 0.01, "step {v} beyond 0.01 m in {}", r.dx_eq);
    }
}

fn normal_force(state: &MpcState, i: usize, f: &Vector) -> f64 {
    let a = state.q[i];
    -(a.sin() * f[2 * i] - a.cos() * f[2 * i + 1])
}

#[test]
fn state_outside_friction_cone_is_relaxed_and_safe() {
    let (mut ctl, mut state) = setup();
    // Add 40 N of distal shear on the thigh: |ft| / fn = 40 / 127 > 0.15.
    let t = Vector::from_vec(vec![0.2f64.cos(), 0.2f64.sin()]);
    state.f[0] += 40.0 * t[0];
    state.f[1] += 40.0 * t[1];
    let r = ctl.step(&state, &Vector::from_vec(vec![0.01, 0.01])).unwrap();
    assert_step_limits(&r);
    match &r.status {
        StepStatus::Relaxed { violated, .. } => {
            assert!(violated.contains(&ConstraintFamily::Friction), "{violated:?}")
        }
        other => panic!("expected a relaxed step, got {other:?}"),
    }
    // The relaxed step moves the shear toward the cone.
    let ft_before = t[0] * state.f[0] + t[1] * state.f[1];
    let ft_after = t[0] * r.predicted_f[0] + t[1] * r.predicted_f[1];
    assert!(ft_after < ft_before, "shear {ft_before} -> {ft_after}");
}

#[test]
fn force_above_discomfort_is_relaxed_and_reduced() {
    let (mut ctl, mut state) = setup();
    // Squeeze the thigh: 200 N normal, above f_discomfort = 150 N.
    let n = Vector::from_vec(vec![0.2f64.sin(), -(0.2f64.cos())]);
    let extra = 200.0 - normal_force(&state, 0, &state.f);
    state.f[0] -= extra * n[0];
    state.f[1] -= extra * n[1];
    assert_abs_diff_eq!(normal_force(&state, 0, &state.f), 200.0, epsilon = 1e-9);
    let r = ctl.step(&state, &Vector::from_vec(vec![0.0, 0.0])).unwrap();
    assert_step_limits(&r);
    assert!(matches!(r.status, StepStatus::Relaxed { .. }), "{:?}", r.status);
    assert!(normal_force(&state, 0, &r.predicted_f) < 200.0 - 1.0, "{}", r.predicted_f);
}

#[test]
fn goal_beyond_joint_limits_stops_at_the_limit() {
    let (_, state) = setup();
    // A knee limit that keeps the knee flexed by at least 0.25 rad (a
    // patient-specific limit; the default -0.01 rad one is approached only
    // with the knee nearly straight, where the quasistatic plant's
    // equilibrium is singular), and a goal with the knee at -0.15 rad.
    let mut params = MpcParams::default();
    params.joint_limits[1].max_rad = -0.25;
    let k = Stiffness::isotropic(2, 1000.0).unwrap();
    let mut ctl = Controller::new(LimbModel::leg(), k.clone(), params).unwrap();
    let mut plant = QuasistaticPlant::at_rest(LimbModel::leg(), k, &state.q).unwrap();
    let goal = Vector::from_vec(vec![0.45, 0.3]);
    let mut task = Task::lift_and_return(&state.q, &goal, 1.0, FollowerParams::default()).unwrap();
    let log = run_closed_loop(&mut ctl, &mut plant, &mut task, 3.0, 150, |_| {}).unwrap();
    assert!(!task.is_done(), "the goal cannot be reached");
    let last = log.last().unwrap();
    assert!(last.step.at_joint_limit(), "status should report the joint limit: {:?}", last.step.active);
    for t in &log {
        assert_step_limits(&t.step);
        let knee = t.step.predicted_q[1] - t.step.predicted_q[0];
        assert!(knee <= -0.25 + 1e-6, "predicted knee {knee}");
    }
    let knee = plant.state().q[1] - plant.state().q[0];
    assert!(abs_diff_eq!(knee, -0.25, epsilon = 0.01), "the leg stops at the knee limit, knee {knee}");
}

/// Predicted smallest eigenvalue of Eq. 16's exact matrix after the step,
/// from the QP's (linearised) stability row.
fn predicted_stability(ctl: &Controller, before: f64, r: &StepResult) -> f64 {
    let qp = ctl.last_qp().unwrap();
    let row = qp.rows.iter().position(|row| row.family == ConstraintFamily::Stability).unwrap();
    before - (qp.g.row(row) * &r.dx_eq)[0]
}

/// A state below the stability margin. Goal 1 held by its normal support at
/// K = 500 N/m is an unstable equilibrium (smallest eigenvalue -2.3 N m/rad):
/// with the recommended margin of 3 N m/rad the controller either finds a
/// step predicted to restore the margin (it does here: near the fold the
/// linear model's response is large) or relaxes. With a margin of 50 N m/rad
/// no step within the step limits can reach it: the controller relaxes, says
/// the stability row is what it violates, and still steps towards
/// stability. The step limits hold in both.
#[test]
fn state_below_the_stability_margin_is_relaxed_and_safe() {
    let model = LimbModel::leg();
    let k = Stiffness::isotropic(2, 500.0).unwrap();
    let q = Vector::from_vec(vec![0.628, 0.385]);
    let state = MpcState::at_rest(&model, &k, &q).unwrap();
    let before = model.stability(&q, &k, &state.f).unwrap().min_eigenvalue_nm_per_rad;
    assert!(before < 0.0);
    let hold = Vector::from_vec(vec![0.0, 0.0]);
    let mut ctl = Controller::new(model.clone(), k.clone(), MpcParams::recommended()).unwrap();
    let r = ctl.step(&state, &hold).unwrap();
    assert_step_limits(&r);
    assert!(r.at_stability_limit());
    let margin = ctl.params().min_stability_nm_per_rad.unwrap();
    match &r.status {
        StepStatus::Solved => assert!(predicted_stability(&ctl, before, &r) >= margin - 1e-6),
        StepStatus::Relaxed { violated, .. } => assert!(violated.contains(&ConstraintFamily::Stability)),
        other => panic!("unexpected {other:?}"),
    }
    let params = MpcParams { min_stability_nm_per_rad: Some(50.0), ..MpcParams::recommended() };
    let mut ctl = Controller::new(model, k, params).unwrap();
    let r = ctl.step(&state, &hold).unwrap();
    assert_step_limits(&r);
    match &r.status {
        StepStatus::Relaxed { violated, .. } => {
            assert!(violated.contains(&ConstraintFamily::Stability), "violated {violated:?}")
        }
        other => panic!("expected a relaxed step, got {other:?}"),
    }
    let predicted = predicted_stability(&ctl, before, &r);
    assert!(predicted > before + 1.0 && predicted < 50.0, "predicted lambda {predicted} from {before}");
}

#[test]
fn non_finite_or_misshapen_inputs_are_errors() {
    let (mut ctl, state) = setup();
    let dq = Vector::from_vec(vec![0.01, 0.0]);
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut s = state.clone();
        s.q[1] = bad;
        assert!(matches!(ctl.step(&s, &dq), Err(MpcError::InvalidState { what: "q", .. })));
        let mut s = state.clone();
        s.f[2] = bad;
        assert!(matches!(ctl.step(&s, &dq), Err(MpcError::InvalidState { what: "f", .. })));
        let mut s = state.clone();
        s.x_eq[0] = bad;
        assert!(matches!(ctl.step(&s, &dq), Err(MpcError::InvalidState { what: "x_eq", .. })));
        let mut s = state.clone();
        s.x[3] = bad;
        assert!(matches!(ctl.step(&s, &dq), Err(MpcError::InvalidState { what: "x", .. })));
        let dq_bad = Vector::from_vec(vec![bad, 0.0]);
        assert!(matches!(ctl.step(&state, &dq_bad), Err(MpcError::InvalidState { what: "dq_des", .. })));
    }
    let short = Vector::from_vec(vec![0.01]);
    assert!(matches!(ctl.step(&state, &short), Err(MpcError::InvalidState { what: "dq_des", .. })));
}

#[test]
fn forced_solver_failure_gives_a_zero_step() {
    let (_, state) = setup();
    let model = LimbModel::leg();
    let k = Stiffness::isotropic(2, 1000.0).unwrap();
    // One interior-point iteration cannot converge: both problems fail.
    let params = MpcParams { qp_method: QpMethod::Clarabel, ..MpcParams::default() };
    let mut ctl = Controller::with_max_iter(model.clone(), k.clone(), params, 1).unwrap();
    let r = ctl.step(&state, &Vector::from_vec(vec![0.05, 0.05])).unwrap();
    assert!(matches!(r.status, StepStatus::ZeroStep { .. }), "{:?}", r.status);
    assert_eq!(r.solver, QpSolverUsed::None);
    assert_eq!(r.dx_eq, Vector::zeros(4));
    assert_eq!(r.x_eq, state.x_eq);
    assert_eq!(r.solver_status, limb_mpc::QpStatus::MaxIterations);
    assert_eq!(r.solver_status.to_string(), "MaxIterations");
    assert_eq!(serde_json::to_value(r.solver_status).unwrap(), serde_json::json!("MaxIterations"));
    // With the active-set solve first, the feasible QP is still solved and
    // certified without Clarabel ...
    let mut ctl = Controller::with_max_iter(model, k, MpcParams::default(), 1).unwrap();
    let r = ctl.step(&state, &Vector::from_vec(vec![0.05, 0.05])).unwrap();
    assert_eq!((&r.status, r.solver), (&StepStatus::Solved, QpSolverUsed::ActiveSet));
    // ... but an infeasible one (a force far above f_discomfort) has no KKT
    // point: it goes to Clarabel, which fails at one iteration, and the
    // command is a zero step.
    let mut hot = state.clone();
    hot.f[1] += 400.0;
    let r = ctl.step(&hot, &Vector::from_vec(vec![0.05, 0.05])).unwrap();
    assert!(matches!(r.status, StepStatus::ZeroStep { .. }), "{:?}", r.status);
    assert_eq!(r.dx_eq, Vector::zeros(4));
}

#[test]
fn infeasible_without_relaxation_gives_a_zero_step() {
    let (_, mut state) = setup();
    let params = MpcParams { relax_on_failure: false, ..MpcParams::default() };
    let mut ctl =
        Controller::new(LimbModel::leg(), Stiffness::isotropic(2, 1000.0).unwrap(), params).unwrap();
    state.f[0] += 60.0;
    let r = ctl.step(&state, &Vector::from_vec(vec![0.01, 0.0])).unwrap();
    assert!(matches!(r.status, StepStatus::ZeroStep { .. }), "{:?}", r.status);
    assert_step_limits(&r);
}

#[test]
fn params_reject_bad_values_and_unknown_keys() {
    assert!(toml::from_str::<MpcParams>("alpha = 1e8\nbeta = [1.0, 2.0]\n").is_ok());
    let e = toml::from_str::<MpcParams>("alpah = 1e8\n").unwrap_err();
    assert!(e.to_string().contains("alpah"), "{e}");
    assert!(serde_json::from_str::<MpcParams>(r#"{"mu": 0.2, "colour": 1}"#).is_err());
    let d = MpcParams::default();
    assert_eq!(
        (d.alpha, d.beta.clone(), d.gamma, d.step_limit_m, d.mu),
        (5e8, vec![500.0, 500.0], 1.0, 0.01, 0.15)
    );
    assert_eq!((d.f_break_n, d.f_discomfort_n), (5.0, 150.0));
    let field = |p: MpcParams| match p.validate_for(2, 2) {
        Err(MpcError::InvalidParameter { field, .. }) => field,
        other => panic!("expected InvalidParameter, got {other:?}"),
    };
    assert_eq!(field(MpcParams { alpha: -1.0, ..d.clone() }), "alpha");
    assert_eq!(field(MpcParams { alpha: f64::NAN, ..d.clone() }), "alpha");
    assert_eq!(field(MpcParams { beta: vec![500.0], ..d.clone() }), "beta");
    assert_eq!(field(MpcParams { beta: vec![500.0, -1.0], ..d.clone() }), "beta[1]");
    assert_eq!(field(MpcParams { step_limit_m: 0.0, ..d.clone() }), "step_limit_m");
    assert_eq!(field(MpcParams { mu: -0.1, ..d.clone() }), "mu");
    assert_eq!(field(MpcParams { friction_reserve: 1.0, ..d.clone() }), "friction_reserve");
    assert_eq!(field(MpcParams { friction_reserve: -0.1, ..d.clone() }), "friction_reserve");
    assert_eq!(field(MpcParams { f_break_n: 200.0, ..d.clone() }), "f_break_n");
    for bad in [-1.0, f64::NAN, f64::INFINITY] {
        let p = MpcParams { min_stability_nm_per_rad: Some(bad), ..d.clone() };
        assert_eq!(field(p), "min_stability_nm_per_rad");
    }
    assert_eq!(field(MpcParams { step_directions: vec![[1.0, 1.0]], ..d.clone() }), "step_directions[0]");
    let mut lim = d.clone();
    lim.joint_limits[1].min_rad = 1.0;
    assert_eq!(field(lim), "joint_limits[1]");
    let mut lim = d.clone();
    lim.joint_limits[0].coefficients = vec![1.0];
    assert_eq!(field(lim), "joint_limits[0].coefficients");
    // The controller refuses invalid parameters.
    let bad = MpcParams { mu: f64::INFINITY, ..d };
    assert!(Controller::new(LimbModel::leg(), Stiffness::isotropic(2, 1000.0).unwrap(), bad).is_err());
}
