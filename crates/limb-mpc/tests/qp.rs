//! QP correctness without trusting Clarabel: feasibility, KKT conditions,
//! the closed-form unconstrained minimiser and cost scaling.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use approx::abs_diff_eq;
use limb_model::{LimbModel, Stiffness, Vector};
use limb_mpc::{
    ConstraintFamily, Controller, ForceReserve, MpcParams, MpcState, NormalForceReserve, QpData, QpMethod,
    QpSolverUsed, StepStatus,
};
use proptest::prelude::*;

/// Check the KKT conditions of `min 1/2 u'Pu + c'u s.t. Gu <= h` at `u` with
/// multipliers `z`: primal feasibility, dual feasibility, complementarity and
/// stationarity, each relative to the problem's scale.
fn check_kkt(qp: &QpData, u: &Vector, z: &Vector) -> Result<(), String> {
    let viol = qp.max_violation(u);
    if viol > 1e-6 {
        return Err(format!("primal violation {viol}"));
    }
    if z.iter().any(|&zi| zi < -1e-9) {
        return Err(format!("negative multiplier {z}"));
    }
    let slack = qp.slack(u);
    let comp = z.iter().zip(slack.iter()).map(|(a, b)| (a * b).abs()).fold(0.0, f64::max);
    if comp > 1e-6 {
        return Err(format!("complementarity {comp}"));
    }
    let grad = &qp.p * u + &qp.c + qp.g.transpose() * z;
    let scale = 1.0 + qp.c.amax() + (&qp.p * u).amax();
    if grad.amax() > 1e-6 * scale {
        return Err(format!("stationarity residual {}", grad.amax()));
    }
    Ok(())
}

/// Objective decrease that counts as a descent, relative: Clarabel stops at
/// a relative duality gap of 1e-8, so its solution may be improvable by
/// about that much.
const DESCENT_TOL: f64 = 1e-7;

/// An independent optimality check that does not use the solver's
/// multipliers: no small feasible move along random directions (projected
/// to keep the active constraints) lowers the objective.
fn no_feasible_descent(qp: &QpData, u: &Vector, seed: u64) -> Result<(), String> {
    let f0 = qp.objective(u);
    let mut state = seed;
    let mut rnd = || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    for _ in 0..200 {
        let d = Vector::from_fn(u.len(), |_, _| rnd());
        for t in [1e-4, 1e-5, 1e-6] {
            let cand = u + &d * t;
            let fc = qp.objective(&cand);
            if qp.max_violation(&cand) <= 1e-12 && fc < f0 - DESCENT_TOL * (1.0 + f0.abs()) {
                return Err(format!("descent {} at t {t}, f0 {f0}", f0 - fc));
            }
        }
    }
    Ok(())
}

/// The leg at rest with thigh angle `qt`, knee angle `knee` and effector
/// stiffness `k` N/m; rejected (not failed) where no normal support exists.
fn leg_at_rest(qt: f64, knee: f64, k: f64) -> Result<(LimbModel, Stiffness, MpcState), TestCaseError> {
    let model = LimbModel::leg();
    let stiff = Stiffness::isotropic(2, k).unwrap();
    let q = Vector::from_vec(vec![qt, qt + knee]);
    let state = MpcState::at_rest(&model, &stiff, &q).map_err(|_| TestCaseError::reject("no support"))?;
    Ok((model, stiff, state))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn random_feasible_states_satisfy_constraints_and_kkt(
        qt in 0.1f64..0.9, knee in -1.2f64..-0.05,
        dqt in -0.05f64..0.05, dqs in -0.05f64..0.05,
        k in prop::sample::select(vec![500.0, 1000.0, 2000.0]),
        stability in prop::bool::ANY,
    ) {
        let (model, stiff, state) = leg_at_rest(qt, knee, k)?;
        // The start must be feasible for the QP (u = 0 satisfies every row).
        let dq = Vector::from_vec(vec![dqt, dqs]);
        let mut commands = Vec::new();
        let mut qp_h = limb_model::Matrix::zeros(4, 4);
        // Both solvers: Clarabel, and the active-set solve (from no warm
        // start) that must reach the same minimiser.
        for method in [QpMethod::Clarabel, QpMethod::WarmActiveSet] {
            // Half the cases carry the stability row (not in the paper),
            // with a margin most of these states satisfy at u = 0.
            let min_stability_nm_per_rad = stability.then_some(1.0);
            let params = MpcParams { qp_method: method, min_stability_nm_per_rad, ..MpcParams::default() };
            let mut ctl = Controller::new(model.clone(), stiff.clone(), params).unwrap();
            let qp0 = ctl.build_qp(&state, &dq).unwrap();
            prop_assume!(qp0.max_violation(&Vector::zeros(4)) == 0.0);
            let res = ctl.step(&state, &dq).unwrap();
            let qp = ctl.last_qp().unwrap();
            prop_assert!(qp.max_violation(&res.dx_eq) <= 1e-6, "violation {}", qp.max_violation(&res.dx_eq));
            prop_assert_eq!(res.solver, if method == QpMethod::Clarabel { QpSolverUsed::Clarabel } else { QpSolverUsed::ActiveSet });
            if method == QpMethod::Clarabel && matches!(&res.status, StepStatus::Relaxed { violated, .. } if violated.is_empty()) {
                // Clarabel stalls on a few of these feasible QPs (e.g. q_t =
                // 0.374, knee -0.252, K = 500: MaxIterations even with 1000
                // iterations); the controller then solves the relaxed QP,
                // which violates nothing here. That command is compared
                // with the active set's below; it has no hard multipliers.
            } else {
                prop_assert_eq!(&res.status, &StepStatus::Solved);
                let z = ctl.last_multipliers().unwrap();
                if let Err(e) = check_kkt(qp, &res.dx_eq, &z) { return Err(TestCaseError::fail(e)); }
            }
            if let Err(e) = no_feasible_descent(qp, &res.dx_eq, (qt * 1e6) as u64) { return Err(TestCaseError::fail(e)); }
            // The unscaled cost's Hessian: the solver's P times its scale.
            qp_h = &qp.p * qp.scale;
            commands.push((res.dx_eq, res.cost.total()));
        }
        // Two independent solvers agree. The active set's answer u* is an
        // exact KKT point; Clarabel stops at a relative duality gap of 1e-8,
        // which bounds its cost, not its point: for a feasible u,
        // f(u) - f(u*) >= 1/2 (u - u*)' H (u - u*) (H the cost's Hessian), so
        // the points agree in the metric of the cost, and can differ more
        // along directions the cost hardly sees (1.1e-6 m seen with a nearly
        // straight knee at K = 500).
        let (clarabel, active_set) = (&commands[0], &commands[1]);
        let d = &clarabel.0 - &active_set.0;
        let hess = &qp_h * 1.0;
        let dist2 = 0.5 * (d.transpose() * &hess * &d)[(0, 0)];
        // The exact minimiser costs no more than Clarabel's point (which
        // may cost up to ~2e-7 relative more, its stopping tolerance on the
        // QP's variable part, seen 1.55 in 7.3e6).
        let tol = 1e-9 * clarabel.1.abs().max(1.0);
        prop_assert!(active_set.1 <= clarabel.1 + tol, "costs {} (AS) > {} (Clarabel)", active_set.1, clarabel.1);
        prop_assert!(dist2 <= (clarabel.1 - active_set.1).max(0.0) + tol, "H-distance^2 {dist2}");
        // As points they agree only as far as the cost's curvature says:
        // |d|^2 <= 2 gap / lambda_min(H), which the H-distance above
        // implies. A fixed bound on |d| would be a guess: along a direction
        // the cost hardly sees Clarabel's point drifts by more than the
        // cost gap suggests (3.1e-5 m at q_t 0.760, knee -0.082, K = 1000,
        // no desired motion; 1.1e-4 m on other seeds). Each point is within
        // the step limit and every constraint (max_violation above), which
        // is what a command must keep.
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    /// States already slightly outside the friction cone (a shear force
    /// added at the thigh contact), as the simulator's measured states
    /// sometimes are: `u = 0` violates a row, so the active set needs its
    /// phase-1 start. Whenever Clarabel solves the hard QP, the active set
    /// must solve it too, to a KKT point with the same minimiser.
    #[test]
    fn infeasible_start_states_are_solved_by_the_active_set_as_by_clarabel(
        qt in 0.1f64..0.9, knee in -1.2f64..-0.05,
        dqt in -0.05f64..0.05, dqs in -0.05f64..0.05,
        shear in -30.0f64..30.0,
        k in prop::sample::select(vec![500.0, 1000.0, 2000.0]),
    ) {
        let (model, stiff, mut state) = leg_at_rest(qt, knee, k)?;
        let q = state.q.clone();
        let c = model.tangents(&q).unwrap();
        state.f[0] += shear * c[0];
        state.f[1] += shear * c[1];
        let dq = Vector::from_vec(vec![dqt, dqs]);
        let mut clarabel = Controller::new(
            model.clone(), stiff.clone(), MpcParams { qp_method: QpMethod::Clarabel, ..MpcParams::default() },
        ).unwrap();
        let qp0 = clarabel.build_qp(&state, &dq).unwrap();
        prop_assume!(qp0.max_violation(&Vector::zeros(4)) > 0.0);
        let reference = clarabel.step(&state, &dq).unwrap();
        prop_assume!(reference.status == StepStatus::Solved);
        let mut ctl = Controller::new(model, stiff, MpcParams::default()).unwrap();
        let res = ctl.step(&state, &dq).unwrap();
        prop_assert_eq!(res.solver, QpSolverUsed::ActiveSet);
        let qp = ctl.last_qp().unwrap();
        if let Err(e) = check_kkt(qp, &res.dx_eq, &ctl.last_multipliers().unwrap()) {
            return Err(TestCaseError::fail(e));
        }
        // As in the feasible case above: the exact KKT point costs no more
        // than Clarabel's, which is near it in the cost's metric and along
        // a direction the cost hardly sees may drift further as a point.
        let (ours, theirs) = (res.cost.total(), reference.cost.total());
        let tol = 1e-9 * theirs.abs().max(1.0);
        prop_assert!(ours <= theirs + tol, "costs {} (AS) > {} (Clarabel)", ours, theirs);
        let d = &res.dx_eq - &reference.dx_eq;
        let dist2 = 0.5 * (d.transpose() * (&qp.p * qp.scale) * &d)[(0, 0)];
        prop_assert!(dist2 <= (theirs - ours).max(0.0) + tol, "H-distance^2 {dist2}");
        // Within 10% of the 1 cm step limit as points: 3.7e-4 m at q_t
        // 0.411, knee -0.108, K = 500, 22 N of shear, no desired motion,
        // where the active set's cost is 5.5e-5 relative below Clarabel's and
        // the H-distance within that gap (the case is in
        // qp.proptest-regressions).
        prop_assert!(d.amax() <= 1e-3, "Clarabel and active set differ by {} m", d.amax());
    }
}

#[test]
fn unconstrained_solution_is_least_squares() {
    // A small desired change from the start state: no constraint active, so
    // the QP's minimiser is the closed-form least-squares solution -P^-1 c.
    let model = LimbModel::leg();
    let stiff = Stiffness::isotropic(2, 1000.0).unwrap();
    let state = MpcState::at_rest(&model, &stiff, &Vector::from_vec(vec![0.2, -0.1])).unwrap();
    // Loosen every limit so that none binds (the paper's force term alone
    // drives the step to its 0.01 m limit at the start state).
    let params = MpcParams {
        step_limit_m: 1.0,
        mu: 10.0,
        f_break_n: 0.0,
        f_discomfort_n: 1e4,
        joint_limits: vec![],
        ..MpcParams::default()
    };
    let mut ctl = Controller::new(model, stiff, params).unwrap();
    let dq = Vector::from_vec(vec![0.003, 0.002]);
    let res = ctl.step(&state, &dq).unwrap();
    assert!(res.active.is_empty(), "active: {:?}", res.active);
    let qp = ctl.last_qp().unwrap();
    let closed = -qp.p.clone().lu().solve(&qp.c).unwrap();
    let err = (&res.dx_eq - &closed).amax();
    assert!(err < 1e-7 * (1.0 + closed.amax()), "QP {} vs LS {closed}", res.dx_eq);
}

#[test]
fn cost_scaling_leaves_minimiser_unchanged() {
    let model = LimbModel::leg();
    let stiff = Stiffness::isotropic(2, 1000.0).unwrap();
    let state = MpcState::at_rest(&model, &stiff, &Vector::from_vec(vec![0.2, -0.1])).unwrap();
    for dq in [
        Vector::from_vec(vec![0.01, 0.01]),
        Vector::from_vec(vec![0.05, -0.04]),
        Vector::from_vec(vec![0.002, 0.0]),
    ] {
        let mut scaled = Controller::new(model.clone(), stiff.clone(), MpcParams::default()).unwrap();
        let mut raw = Controller::new(
            model.clone(),
            stiff.clone(),
            MpcParams { scale_cost: false, ..MpcParams::default() },
        )
        .unwrap();
        let a = scaled.step(&state, &dq).unwrap();
        let b = raw.step(&state, &dq).unwrap();
        assert!(scaled.last_qp().unwrap().scale > 1e6, "the paper's cost is of order alpha");
        assert_eq!(raw.last_qp().unwrap().scale, 1.0);
        // Both solved to Clarabel's tolerance; the minimisers agree.
        let diff = (&a.dx_eq - &b.dx_eq).amax();
        assert!(diff < 1e-7, "scaled {} vs raw {} ({diff})", a.dx_eq, b.dx_eq);
        assert!((a.cost.total() - b.cost.total()).abs() <= 1e-6 * b.cost.total().abs().max(1.0));
    }
}

#[test]
fn constraint_rows_have_one_text_form() {
    use limb_mpc::{ConstraintFamily, ConstraintRow};
    let row = |family, index, direction, upper| ConstraintRow { family, index, direction, upper };
    assert_eq!(row(ConstraintFamily::JointLimit, 1, 0, true).to_string(), "joint1+");
    assert_eq!(row(ConstraintFamily::StepLimit, 1, 0, false).to_string(), "step10-");
    assert_eq!(row(ConstraintFamily::Friction, 0, 0, true).to_string(), "friction0+");
    assert_eq!(row(ConstraintFamily::NormalForce, 1, 0, false).to_string(), "normal1-");
    assert_eq!(row(ConstraintFamily::Stability, 0, 0, false).to_string(), "stability");
}

#[test]
fn step_status_and_solver_names_are_their_serde_forms() {
    use limb_mpc::{QpSolverUsed, QpStatus, StepStatus};
    let tag = |v: serde_json::Value| match v {
        serde_json::Value::String(s) => s,
        serde_json::Value::Object(m) => m.keys().next().cloned().unwrap_or_default(),
        other => panic!("unexpected serde form {other}"),
    };
    for s in [
        StepStatus::Solved,
        StepStatus::Relaxed { violated: vec![], max_violation: 0.0, hard_status: QpStatus::Solved },
        StepStatus::ZeroStep { reason: "x".into() },
    ] {
        assert_eq!(s.name(), tag(serde_json::to_value(&s).unwrap()));
    }
    for u in [QpSolverUsed::ActiveSet, QpSolverUsed::Clarabel, QpSolverUsed::None] {
        assert_eq!(u.to_string(), tag(serde_json::to_value(u).unwrap()));
    }
}

#[test]
fn the_normal_force_reserve_is_the_limits_moved_inward() {
    // The reserve is a change of the QP's bounds (Eq. 13) and nothing else:
    // the step with a reserve is the step of the same QP whose f_break and
    // f_discomfort are moved inward by it, including where they bind.
    let model = LimbModel::leg();
    let stiff = Stiffness::isotropic(2, 1000.0).unwrap();
    let state = MpcState::at_rest(&model, &stiff, &Vector::from_vec(vec![0.2, -0.1])).unwrap();
    // No normal force exceeds its contact's force magnitude; bounds from
    // 4 N below it (infeasible today: the step must lower the force, or the
    // relaxed problem softens the row) to well above it.
    let largest_n = (0..2).map(|i| state.f.rows(2 * i, 2).norm()).fold(0.0, f64::max);
    let reserve = NormalForceReserve { above_break_n: 3.0, below_discomfort_n: 10.0 };
    let mut binds = 0;
    for dq in [Vector::from_vec(vec![0.03, 0.02]), Vector::from_vec(vec![-0.03, -0.05])] {
        for above_n in [-14.0, -12.0, -10.0, -8.0, -6.0, -4.0, -2.0, 2.0, 20.0] {
            let with_reserve = MpcParams {
                f_discomfort_n: largest_n + 10.0 + above_n,
                normal_force_reserve: ForceReserve::Fixed(reserve),
                ..MpcParams::recommended()
            };
            let moved = MpcParams {
                f_break_n: with_reserve.f_break_n + 3.0,
                f_discomfort_n: with_reserve.f_discomfort_n - 10.0,
                normal_force_reserve: ForceReserve::None,
                ..with_reserve.clone()
            };
            let a = Controller::new(model.clone(), stiff.clone(), with_reserve)
                .unwrap()
                .step(&state, &dq)
                .unwrap();
            let b = Controller::new(model.clone(), stiff.clone(), moved).unwrap().step(&state, &dq).unwrap();
            assert_eq!(a.status, b.status);
            assert!(abs_diff_eq!(&a.dx_eq, &b.dx_eq, epsilon = 1e-9), "{} vs {}", a.dx_eq, b.dx_eq);
            assert_eq!(a.active, b.active);
            let solved = a.status == StepStatus::Solved;
            binds +=
                usize::from(solved && a.active.iter().any(|r| r.family == ConstraintFamily::NormalForce));
        }
    }
    assert!(binds > 0, "some solved case has a normal-force bound active");
}
