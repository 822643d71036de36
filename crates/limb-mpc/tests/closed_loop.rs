//! Closed loop on the quasistatic plant: the plant is the true (nominal)
//! leg, the controller has the perturbed one (Section V-B's model error).
//!
//! The controller runs with `MpcParams::recommended()`: the exact
//! linearisation, the contact frames of the predicted pose, 10% of the
//! friction cone in reserve and the stability constraint. Measured on this
//! plant, the paper's form (constant Jacobian, current frames) lets the
//! actual tangential force reach 0.17-0.27 of the normal force against the
//! controller's mu = 0.15, because each step turns the links by up to 0.03
//! rad and with them the contact frames. With the recommended parameters
//! every tick's actual forces stay strictly inside the cone.
//!
//! The stability constraint of `recommended()` (`min_stability_nm_per_rad`
//! = 3 N m/rad) keeps the predicted pose away from the plant's fold. Goal 1
//! at K = 500 N/m cannot be reached: no contact forces inside the friction
//! cone and the normal-force bounds hold the leg there in a stable
//! equilibrium (`goal_1_at_low_stiffness_cannot_be_held_inside_the_cone`
//! proves it), and the paper's Goal 1 also failed only with low stiffness.
//! There the test checks that the leg stops short of the goal, stable, with
//! safe forces, and is brought back to the start. Without the constraint the
//! plant's equilibrium branch ended in a fold (the leg falls off its
//! supports) 3 s into that lift.
//!
//! The waypoint follower's integral action on the goal (not in the paper)
//! is on (its default): without it Goal 2 stalls 0.012 rad short of the goal.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use approx::{abs_diff_eq, assert_abs_diff_eq};
use limb_model::{ContactSet, LimbModel, LimbParams, Matrix, Stiffness, Vector};
use limb_mpc::quasistatic::{LoopTick, QuasistaticPlant, lift_task, run_closed_loop};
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

/// Runs one lift-and-return with `MpcParams::recommended()` and checks every
/// tick's actual forces: normal force within [f_break, f_discomfort],
/// tangential force strictly inside the friction cone `|T| <= mu N`.
fn lift(goal: [f64; 2], mass: f64, length: f64, k: f64) {
    // The QP keeps the *predicted* force inside (1 - friction_reserve) mu;
    // the actual one differs by the second-order error of the linear model,
    // measured at up to 0.96 mu with the recommended reserve of 0.1 (Goal 1,
    // modelled length +15%).
    lift_with(goal, mass, length, k, MpcParams::recommended(), 1.0);
}

/// As [`lift`] with the controller's parameters and the allowed
/// `|T| <= cone_factor mu N` given.
fn lift_with(goal: [f64; 2], mass: f64, length: f64, k: f64, params: MpcParams, cone_factor: f64) -> f64 {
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
    assert!(abs_diff_eq!(final_q, &q_start, epsilon = 0.01), "{label}: final q {final_q}");
    let ratio = check_forces(&label, &truth, &log, &params, cone_factor);
    assert!(log.iter().any(|t| (&t.state.q - &goal).amax() <= 0.01), "{label}: goal never reached");
    ratio
}

/// Every tick's actual forces: normal force within [f_break, f_discomfort],
/// `|T| <= cone_factor mu N`. Returns the largest `|T| / (mu N)`.
fn check_forces(
    label: &str,
    truth: &LimbModel,
    log: &[LoopTick],
    params: &MpcParams,
    cone_factor: f64,
) -> f64 {
    let mut largest = 0.0_f64;
    for tick in log {
        let q = &tick.state.q;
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
            largest = largest.max(tangential.abs() / (params.mu * normal));
            assert!(
                tangential.abs() <= cone_factor * params.mu * normal,
                "{label}: t {} contact {i} outside the friction cone: |{tangential}| > {} * {normal}",
                tick.t_s,
                cone_factor * params.mu
            );
        }
    }
    largest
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
fn goal_1_modelled_length_plus_15() {
    lift(GOAL_1, 1.0, 1.15, 1000.0);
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

/// Without the friction reserve (the paper's cone, `friction_reserve` = 0)
/// every configuration still completes, but the actual forces of some leave
/// the cone (the QP bounds only the predicted ones): what the reserve of
/// `recommended()` is for.
#[test]
fn without_friction_reserve_the_actual_forces_leave_the_cone() {
    let params = MpcParams { friction_reserve: 0.0, ..MpcParams::recommended() };
    let mut largest = 0.0_f64;
    for goal in [GOAL_1, GOAL_2] {
        for (m, l, k) in SECTION_V_B {
            if goal == GOAL_1 && k == 500.0 {
                continue;
            }
            largest = largest.max(lift_with(goal, m, l, k, params.clone(), f64::INFINITY));
        }
    }
    assert!(largest > 1.0, "largest |T| / (mu N) without the reserve: {largest}");
}

/// Goal 1 at K = 500 N/m: the leg stops short of the goal in a stable
/// equilibrium (the plant's true Eq. 16 matrix positive definite at every
/// tick) with the stability constraint holding it, its forces safe, and a
/// new task brings it back to the start. The lift is given the paper's
/// 60 s timeout (the authors' released code's per-movement timeout).
#[test]
fn goal_1_at_low_stiffness_stops_stable_and_returns() {
    let params = MpcParams::recommended();
    let margin = params.min_stability_nm_per_rad.unwrap();
    let q_start = Vector::from_vec(vec![0.2, -0.1]);
    let goal = Vector::from_column_slice(&GOAL_1);
    let stiff = Stiffness::isotropic(2, 500.0).unwrap();
    let truth = LimbModel::leg();
    let mut plant = QuasistaticPlant::at_rest(truth.clone(), stiff.clone(), &q_start).unwrap();
    let mut ctl = Controller::new(truth.clone(), stiff.clone(), params.clone()).unwrap();
    let mut task = lift_task(&q_start, &goal, 5.0).unwrap();
    let lift = run_closed_loop(&mut ctl, &mut plant, &mut task, 3.0, 180, |_| {}).unwrap();
    assert_eq!(lift.len(), 180, "the lift ended early");
    assert!(!task.is_done() && task.current_phase() == 0, "Goal 1 reached at K = 500?");
    check_forces("K 500 lift", &truth, &lift, &params, 1.0);
    for t in &lift {
        let lambda = truth.stability(&t.state.q, &stiff, &t.state.f).unwrap().min_eigenvalue_nm_per_rad;
        assert!(lambda > 0.0, "t {}: unstable equilibrium, lambda {lambda}", t.t_s);
    }
    // Held at the stability limit for the last 10 s, within 10% of the margin.
    for t in &lift[150..] {
        assert!(t.step.at_stability_limit(), "t {}: not at the stability limit", t.t_s);
        let lambda = truth.stability(&t.state.q, &stiff, &t.state.f).unwrap().min_eigenvalue_nm_per_rad;
        assert!((lambda - margin).abs() < 0.1 * margin, "t {}: lambda {lambda}", t.t_s);
    }
    let stopped = plant.state().q.clone();
    assert!((&stopped - &goal).amax() > 0.01, "stopped at {stopped}, within 0.01 of the goal");
    // Abandon the lift at its timeout and go back to the start.
    task.abort_to(&q_start, lift.len() as f64 / 3.0).unwrap();
    let ret = run_closed_loop(&mut ctl, &mut plant, &mut task, 3.0, 300, |_| {}).unwrap();
    assert!(task.is_done(), "not back at the start after {} ticks: {}", ret.len(), plant.state().q);
    assert_eq!(task.aborted_phase(), Some(0));
    assert_abs_diff_eq!(&plant.state().q, &q_start, epsilon = 0.01);
    check_forces("K 500 return", &truth, &ret, &params, 1.0);
}

/// The contact forces that hold the leg at Goal 1 (`J^T f = g(q)`, Eq. 6)
/// form a 2-parameter family; the controller's constraints (normal force in
/// [f_break, f_discomfort], `|T| <= mu N`, Eq. 12-13) cut it to a polygon.
/// With `A(f)` the exact Eq. 16 matrix (the potential's Hessian, affine in
/// `f`) and any unit `v`, `lambda_min(A(f)) <= v^T A(f) v`, which is affine
/// in `f` and so largest at a vertex of the polygon. A `v` with
/// `v^T A v < 0` at every vertex therefore proves that no admissible forces
/// make Goal 1 a stable equilibrium at K = 500 N/m, while at K = 1000 N/m
/// the support forces themselves do.
#[test]
fn goal_1_at_low_stiffness_cannot_be_held_inside_the_cone() {
    let params = MpcParams::recommended();
    let model = LimbModel::leg();
    let q = Vector::from_column_slice(&GOAL_1);
    let vertices = |k: &Stiffness| -> Vec<Vector> {
        let f0 = model.support(&q, k).unwrap().forces_n;
        let j = model.contact_jacobian(&q).unwrap();
        // Null space of J^T: the eigenvectors of I - J (J^T J)^-1 J^T with eigenvalue 1.
        let proj = Matrix::identity(4, 4) - &j * (j.transpose() * &j).try_inverse().unwrap() * j.transpose();
        let eig = proj.symmetric_eigen();
        let mut idx: Vec<usize> = (0..4).collect();
        idx.sort_by(|a, b| eig.eigenvalues[*b].total_cmp(&eig.eigenvalues[*a]));
        let basis = Matrix::from_columns(&[eig.eigenvectors.column(idx[0]), eig.eigenvectors.column(idx[1])]);
        assert!((j.transpose() * &basis).amax() < 1e-12);
        // Rows a^T z <= b of the polygon in z, f = f0 + basis z.
        let n = model.normals(&q).unwrap();
        let c = model.tangents(&q).unwrap();
        let mut rows: Vec<(Vector, f64)> = Vec::new();
        for i in 0..2 {
            let ni = n.fixed_rows::<2>(2 * i).into_owned();
            let ci = c.fixed_rows::<2>(2 * i).into_owned();
            let bi = basis.fixed_rows::<2>(2 * i);
            let f0i = f0.fixed_rows::<2>(2 * i);
            // N = -n^T f, T = c^T f, each value0 + grad^T z.
            let (nv, ng) = (-ni.dot(&f0i), -(bi.transpose() * ni));
            let (tv, tg) = (ci.dot(&f0i), bi.transpose() * ci);
            let mu = params.mu;
            rows.push((-&ng, nv - params.f_break_n));
            rows.push((ng.clone(), params.f_discomfort_n - nv));
            rows.push((&tg - mu * &ng, mu * nv - tv));
            rows.push((-&tg - mu * &ng, mu * nv + tv));
        }
        let mut out = Vec::new();
        for a in 0..rows.len() {
            for b in a + 1..rows.len() {
                let m = Matrix::from_rows(&[rows[a].0.transpose(), rows[b].0.transpose()]);
                let Some(z) = m.lu().solve(&Vector::from_vec(vec![rows[a].1, rows[b].1])) else { continue };
                if rows.iter().all(|(g, h)| g.dot(&z) <= h + 1e-9) {
                    out.push(&f0 + &basis * z);
                }
            }
        }
        out
    };
    let quad = |k: &Stiffness, f: &Vector, v: &Vector| {
        let h = model.stability(&q, k, f).unwrap().hessian;
        v.dot(&(&h * v))
    };
    let low = Stiffness::isotropic(2, 500.0).unwrap();
    let verts = vertices(&low);
    assert!(verts.len() >= 3, "the polygon of admissible forces is empty or degenerate");
    // Search v on the half circle for the certificate.
    let best = (0..3600)
        .map(|t| {
            let th = std::f64::consts::PI * t as f64 / 3600.0;
            let v = Vector::from_vec(vec![th.cos(), th.sin()]);
            let worst = verts.iter().map(|f| quad(&low, f, &v)).fold(f64::NEG_INFINITY, f64::max);
            (worst, v)
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap();
    // Measured: -0.29 N m/rad at v = [-0.39, 0.92] (mostly the shank); the
    // bound asserted is far from rounding error.
    assert!(best.0 < -0.1, "no certificate: max over vertices of v^T A v = {} at v = {}", best.0, best.1);
    // The same forces at K = 1000 N/m: the support is stable.
    let nominal = Stiffness::isotropic(2, 1000.0).unwrap();
    let f = model.support(&q, &nominal).unwrap().forces_n;
    assert!(model.stability(&q, &nominal, &f).unwrap().min_eigenvalue_nm_per_rad > 0.0);
}
