//! The 3D controller (`limb_mpc::spatial::SpatialController`) against a
//! second solver: its active set gives Clarabel's step on the sampled forms
//! and, with cuts, on the exact cones, step after step of a closed loop on
//! the spatial leg's equilibrium; pads as patches of points held by one
//! effector each: a patch of zero width is the point contact it replaces,
//! its prediction is the equilibrium re-solved with the effector moved,
//! and its every point stays compressive.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use approx::assert_abs_diff_eq;
use limb_model::{Matrix, SpatialModel, Vector};
use limb_mpc::QpSolverUsed;
use limb_mpc::spatial::{
    CONE_TOL, SpatialController, SpatialEffectors, SpatialFriction, SpatialMethod, SpatialQpParams,
    SpatialStepLimit, tangent_basis,
};
use nalgebra::Vector3;

/// The leg with each pad a patch of two points `half_width_m` either side
/// of the link's axis (`0`: both at the pad's centre).
fn leg_with_patches(half_width_m: f64) -> SpatialModel {
    SpatialModel::leg().with_patches(half_width_m).unwrap()
}

/// The model at a pose in its plane held by normal forces alone (`J^T f =
/// G`, each pad pushing along its normal, a patch's points sharing its
/// force equally, which the pose's symmetry allows): the angles, the
/// points' forces and the effectors' equilibrium positions they imply with
/// `stiffness`.
fn held(m: &SpatialModel, effectors: &SpatialEffectors, stiffness: &Matrix) -> (Vector, Vector, Vector) {
    let q = Vector::from_row_slice(&[0.3, 0.0, 0.0, -0.2]);
    let (jac, g) = (m.contact_jacobian(&q).unwrap(), m.gravity(&q).unwrap());
    let normals = m.normals(&q).unwrap();
    let ne = effectors.num_effectors();
    // G = sum_e N_e sum_{i in e} J_i^T (-n_i) / p_e.
    let a = Matrix::from_fn(4, ne, |r, e| {
        let p = effectors.contacts_of(e).count() as f64;
        effectors
            .contacts_of(e)
            .map(|i| -(jac.fixed_view::<3, 4>(3 * i, 0).transpose() * normals[i])[r] / p)
            .sum()
    });
    let normal = a.clone().svd(true, true).solve(&g, 1e-12).unwrap();
    assert!((&a * &normal - &g).amax() < 1e-9 && normal.iter().all(|&n| n > 5.0), "{normal}");
    let f = Vector::from_fn(3 * m.num_contacts(), |r, _| {
        let (i, e) = (r / 3, effectors.effector_of(r / 3));
        -normal[e] / effectors.contacts_of(e).count() as f64 * normals[i][r % 3]
    });
    let x_eq = m.contact_positions(&q).unwrap() + stiffness.clone().lu().solve(&f).unwrap();
    (q, f, x_eq)
}

fn params(mu: f64, friction: SpatialFriction, step: SpatialStepLimit) -> SpatialQpParams {
    SpatialQpParams { mu, friction, step, ..SpatialQpParams::default() }
}

#[test]
fn without_and_with_relaxation_the_loop_agrees_where_the_qp_is_infeasible() {
    let (m, e) = (leg_with_patches(0.075), SpatialEffectors::patches(2, 2).unwrap());
    for relax_on_failure in [false, true] {
        let p = SpatialQpParams {
            relax_on_failure,
            ..params(0.03, SpatialFriction::Exact, SpatialStepLimit::Exact)
        };
        // The narrow cone is left within a few steps (the plant's springs
        // hold any tangential force): the loop ends at an infeasible state.
        let (worst, _, solved) = closed_loop(&m, &e, &p, 12);
        assert!(worst < 1e-6 && solved < 12, "relax {relax_on_failure}: {worst} m, {solved} steps");
    }
}

/// Lift the thigh and swing the leg outwards: friction-limited at low mu.
fn dq_des() -> Vector {
    Vector::from_row_slice(&[0.01, 0.02, 0.0, 0.0])
}

/// Up to `steps` steps of a closed loop: the controller's command applied
/// to the effectors and the leg's equilibrium re-solved (the quasistatic
/// plant in 3D), each step also solved by Clarabel from scratch at the same
/// state. The plant's springs hold any tangential force, so the loop can
/// carry a pad's force out of a narrow cone (the linear model's error) to
/// a state from which no step gets back inside: there both controllers
/// must take the same relaxed QP's step (or none, without relaxation), and
/// the loop ends; it ends as
/// well where the plant finds no next equilibrium. Returns the largest
/// difference between the two commands, m, how many steps the active set
/// answered and how many were solved.
fn closed_loop(
    m: &SpatialModel,
    e: &SpatialEffectors,
    p: &SpatialQpParams,
    steps: usize,
) -> (f64, usize, usize) {
    let k = e.shared_stiffness(&vec![1000.0; e.num_effectors()]).unwrap();
    let (mut q, mut f, mut x_eq) = held(m, e, &k);
    let mut warm =
        SpatialController::new(m.clone(), e.clone(), k.clone(), p.clone(), SpatialMethod::WarmActiveSet)
            .unwrap();
    let mut clarabel =
        SpatialController::new(m.clone(), e.clone(), k.clone(), p.clone(), SpatialMethod::Clarabel).unwrap();
    let (mut worst, mut by_active_set, mut solved) = (0.0f64, 0, 0);
    for _ in 0..steps {
        let a = warm.step(&q, &f, &dq_des()).unwrap();
        let b = clarabel.step(&q, &f, &dq_des()).unwrap();
        if b.relaxed || b.solver == QpSolverUsed::None {
            // Infeasible: both take the same relaxed QP's step, or none.
            assert_eq!((a.relaxed, a.solver), (b.relaxed, b.solver));
            assert_abs_diff_eq!(a.dx_eq, b.dx_eq, epsilon = 1e-12);
            break;
        }
        assert_eq!(b.solver, QpSolverUsed::Clarabel);
        solved += 1;
        worst = worst.max((&a.dx_eq - &b.dx_eq).amax());
        by_active_set += usize::from(a.solver == QpSolverUsed::ActiveSet);
        for i in 0..m.num_contacts() {
            let de = a.dx_eq.fixed_rows::<3>(3 * e.effector_of(i)).into_owned();
            let mut xi = x_eq.fixed_rows_mut::<3>(3 * i);
            xi += de;
        }
        // The plant's damped Newton may not find the next equilibrium (a
        // patch's roll near its limit): the loop ends there too.
        let Ok((q2, f2)) = m.equilibrium(&q, &k, &x_eq, 1e-11, 100) else { break };
        (q, f) = (q2, f2);
    }
    (worst, by_active_set, solved)
}

#[test]
fn the_active_set_gives_clarabels_step_on_every_form_step_after_step() {
    let points = (SpatialModel::leg(), SpatialEffectors::one_per_contact(2));
    let patches = (leg_with_patches(0.075), SpatialEffectors::patches(2, 2).unwrap());
    for (m, e) in [points, patches] {
        every_form_agrees(&m, &e);
    }
}

fn every_form_agrees(m: &SpatialModel, e: &SpatialEffectors) {
    for friction in [SpatialFriction::Exact, SpatialFriction::Pyramid { facets: 8 }] {
        for step in [SpatialStepLimit::Exact, SpatialStepLimit::Sampled { directions: 26 }] {
            // mu 0.03: the cone binds on the abduction; 0.5: it does not.
            for mu in [0.03, 0.5] {
                let (worst, by_active_set, solved) = closed_loop(m, e, &params(mu, friction, step), 12);
                let what = format!("{} points, {friction:?} {step:?} mu {mu}", m.num_contacts());
                // Clarabel's own tolerance (1e-8 on scaled data) bounds the gap.
                assert!(worst < 1e-6, "{what}: {worst} m apart");
                assert!(solved >= 5 && by_active_set + 1 >= solved, "{what}: {by_active_set} of {solved}");
            }
        }
    }
}

#[test]
fn the_sequential_qps_keep_the_exact_cones_to_their_tolerance() {
    let m = SpatialModel::leg();
    let e = SpatialEffectors::one_per_contact(2);
    let p = params(0.03, SpatialFriction::Exact, SpatialStepLimit::Exact);
    let k = e.shared_stiffness(&[1000.0, 1000.0]).unwrap();
    let (q, f, _) = held(&m, &e, &k);
    let mut c = SpatialController::new(m.clone(), e, k, p.clone(), SpatialMethod::WarmActiveSet).unwrap();
    let s = c.step(&q, &f, &dq_des()).unwrap();
    assert_eq!(s.solver, QpSolverUsed::ActiveSet);
    let normals = m.normals(&q).unwrap();
    let mut binding = false;
    for (i, n) in normals.iter().enumerate() {
        let fi = Vector3::from_iterator(s.pad_forces_pred_n.fixed_rows::<3>(3 * i).iter().copied());
        let (t1, t2) = tangent_basis(n);
        let (normal, t) = (-n.dot(&fi), t1.dot(&fi).hypot(t2.dot(&fi)));
        let radius = p.mu * normal;
        assert!(t - radius <= CONE_TOL * (1.0 + radius), "pad {i}: {t} N against {radius} N");
        binding |= t > 0.999 * radius;
        assert!(s.dx_eq.fixed_rows::<3>(3 * i).norm() <= p.step_limit_m + 1e-15);
    }
    assert!(binding, "the cone does not bind on this step: {}", s.pad_forces_pred_n);
}

#[test]
fn a_patch_of_zero_width_is_the_point_contact_it_replaces() {
    // Two springs of k / 2 at one point are one spring of k: the same
    // equilibrium, the same linear model per effector, the same step.
    let p = params(0.03, SpatialFriction::Exact, SpatialStepLimit::Exact);
    let step_of = |m: SpatialModel, e: SpatialEffectors| {
        let k = e.shared_stiffness(&[1000.0, 1000.0]).unwrap();
        let (q, f, _) = held(&m, &e, &k);
        let mut c = SpatialController::new(m, e, k, p.clone(), SpatialMethod::WarmActiveSet).unwrap();
        let s = c.step(&q, &f, &dq_des()).unwrap();
        assert_eq!(s.solver, QpSolverUsed::ActiveSet);
        s
    };
    let point = step_of(SpatialModel::leg(), SpatialEffectors::one_per_contact(2));
    let patch = step_of(leg_with_patches(0.0), SpatialEffectors::patches(2, 2).unwrap());
    assert_abs_diff_eq!(point.dx_eq, patch.dx_eq, epsilon = 1e-7);
    assert_abs_diff_eq!(point.pad_forces_pred_n, patch.pad_forces_pred_n, epsilon = 1e-4);
}

#[test]
fn a_patchs_prediction_is_the_equilibrium_with_its_effector_moved() {
    let m = leg_with_patches(0.075);
    let e = SpatialEffectors::patches(2, 2).unwrap();
    let k = e.shared_stiffness(&[1000.0, 1000.0]).unwrap();
    let (q, f, x_eq) = held(&m, &e, &k);
    let p = params(0.5, SpatialFriction::Exact, SpatialStepLimit::Exact);
    let mut c =
        SpatialController::new(m.clone(), e.clone(), k.clone(), p, SpatialMethod::WarmActiveSet).unwrap();
    let s = c.step(&q, &f, &dq_des()).unwrap();
    assert_eq!(s.solver, QpSolverUsed::ActiveSet);
    // Every point of each patch moved by its effector's step.
    let moved = Vector::from_fn(x_eq.len(), |r, _| x_eq[r] + s.dx_eq[3 * e.effector_of(r / 3) + r % 3]);
    let (q2, f2) = m.equilibrium(&q, &k, &moved, 1e-12, 100).unwrap();
    // A linear model over a 1 cm step: second-order terms of its size.
    assert_abs_diff_eq!(&q2 - &q, s.dq_pred.clone(), epsilon = 2e-3);
    assert_abs_diff_eq!(f2, s.forces_pred_n.clone(), epsilon = 0.5);
    // Each point compressive: the centre of pressure stays on the face.
    let normals = m.normals(&q).unwrap();
    for (i, n) in normals.iter().enumerate() {
        let fi = Vector3::from_iterator(s.forces_pred_n.fixed_rows::<3>(3 * i).iter().copied());
        assert!(-n.dot(&fi) >= -1e-6, "point {i} pulls: {}", s.forces_pred_n);
    }
}

#[test]
fn a_patchs_points_stay_compressive_when_the_step_would_tip_it() {
    // Rolling the thigh (the third hip coordinate) loads one side of each
    // patch and unloads the other; the row for each point keeps both
    // pushing, so the step rolls less than asked. A step limit of 5 cm and
    // a roll of 2 rad asked make the unloading, not the step, the bound
    // (at 1 cm the step limit binds first, every point above 18 N).
    const STEP: f64 = 0.05;
    const ROLL: f64 = 2.0;
    let m = leg_with_patches(0.075);
    let e = SpatialEffectors::patches(2, 2).unwrap();
    let k = e.shared_stiffness(&[1000.0, 1000.0]).unwrap();
    let (q, f, _) = held(&m, &e, &k);
    let p = SpatialQpParams {
        step_limit_m: STEP,
        ..params(0.8, SpatialFriction::Exact, SpatialStepLimit::Exact)
    };
    let mut c = SpatialController::new(m.clone(), e, k, p, SpatialMethod::WarmActiveSet).unwrap();
    let roll = Vector::from_row_slice(&[0.0, 0.0, ROLL, 0.0]);
    let s = c.step(&q, &f, &roll).unwrap();
    assert!(matches!(s.status, limb_mpc::QpStatus::Solved), "{:?}", s.status);
    let normals = m.normals(&q).unwrap();
    let smallest = normals
        .iter()
        .enumerate()
        .map(|(i, n)| -n.dot(&Vector3::from_iterator(s.forces_pred_n.fixed_rows::<3>(3 * i).iter().copied())))
        .fold(f64::INFINITY, f64::min);
    assert!(smallest >= -1e-6, "a point pulls: {smallest} N");
    assert!(smallest < 1e-3, "no point's row binds ({smallest} N): the roll was not limited by tipping");
    assert!(s.dq_pred[2] > 0.0 && s.dq_pred[2] < ROLL, "{}", s.dq_pred);
}

#[test]
fn bad_input_is_an_error_naming_the_field() {
    let m = SpatialModel::leg();
    let k = Matrix::identity(6, 6) * 1000.0;
    let new = |e: SpatialEffectors, k: Matrix| {
        SpatialController::new(m.clone(), e, k, SpatialQpParams::default(), SpatialMethod::WarmActiveSet)
            .unwrap_err()
            .to_string()
    };
    assert!(new(SpatialEffectors::patches(2, 2).unwrap(), k.clone()).contains("effectors"));
    assert!(new(SpatialEffectors::one_per_contact(2), Matrix::identity(4, 4)).contains("stiffness"));
    let mut c = SpatialController::new(
        m.clone(),
        SpatialEffectors::one_per_contact(2),
        k,
        SpatialQpParams::default(),
        SpatialMethod::WarmActiveSet,
    )
    .unwrap();
    let q = Vector::from_row_slice(&[0.3, 0.0, 0.0, -0.2]);
    let err = c.step(&q, &Vector::zeros(6), &Vector::zeros(2)).unwrap_err().to_string();
    assert!(err.contains("dq_des"), "{err}");
    let err = c.step(&q, &Vector::from_element(6, f64::NAN), &Vector::zeros(4)).unwrap_err().to_string();
    assert!(err.contains("forces_n"), "{err}");
}

#[test]
fn the_stability_row_keeps_the_predicted_stability_from_falling() {
    let m = leg_with_patches(0.075);
    let e = SpatialEffectors::patches(2, 2).unwrap();
    let k = e.shared_stiffness(&[1000.0, 1000.0]).unwrap();
    let (q, f, _) = held(&m, &e, &k);
    let (lambda, grad_q, grad_f) = m.stability_gradient(&q, &k, &f).unwrap();
    // The stability each step predicts, to first order.
    let predicted = |s: &limb_mpc::spatial::SpatialStep| {
        let forces_change = &s.forces_pred_n - &f;
        lambda + grad_q.dot(&s.dq_pred) + grad_f.dot(&forces_change)
    };
    let roll = Vector::from_row_slice(&[0.02, 0.0, 0.3, -0.02]);
    let free = params(0.5, SpatialFriction::Exact, SpatialStepLimit::Exact);
    let mut c =
        SpatialController::new(m.clone(), e.clone(), k.clone(), free.clone(), SpatialMethod::WarmActiveSet)
            .unwrap();
    let without = predicted(&c.step(&q, &f, &roll).unwrap());
    assert!(without < lambda - 0.01, "this step does not lower the stability ({lambda} -> {without})");
    // A margin above the stability now: the step may not lower it.
    let guarded = SpatialQpParams { min_stability_nm_per_rad: Some(lambda + 10.0), ..free };
    let mut c = SpatialController::new(m, e, k, guarded, SpatialMethod::WarmActiveSet).unwrap();
    let s = c.step(&q, &f, &roll).unwrap();
    assert_eq!(s.solver, QpSolverUsed::ActiveSet);
    assert!(predicted(&s) >= lambda - 1e-6, "{lambda} -> {}", predicted(&s));
}

/// Settling prediction: effectors moved by `p` whose pads have not followed
/// yet (the limb still at its old equilibrium). Asked for the joint change
/// that `p` will bring, the settling step predicts that change with (almost)
/// none of its own; the plain step, blind to `p`, commands it again.
#[test]
fn a_settling_step_counts_the_displacement_still_to_come() {
    let (m, e) = (leg_with_patches(0.075), SpatialEffectors::patches(2, 2).unwrap());
    let k = e.shared_stiffness(&[1000.0, 1000.0]).unwrap();
    let (q, f, _) = held(&m, &e, &k);
    let p = params(0.5, SpatialFriction::Exact, SpatialStepLimit::Exact);
    let pending = Vector::from_row_slice(&[0.0, 0.01, 0.002, 0.0, 0.008, -0.002]);
    let lin = m.linearize(&q, &k, &f).unwrap();
    let points = Vector::from_fn(3 * m.num_contacts(), |r, _| pending[3 * e.effector_of(r / 3) + r % 3]);
    let coming = &lin.dq_dxeq * &points;
    let new =
        || SpatialController::new(m.clone(), e.clone(), k.clone(), p.clone(), SpatialMethod::WarmActiveSet);
    let mut settling = new().unwrap();
    let s = settling.step_settling(&q, &f, &pending, &coming).unwrap();
    let own = &s.dq_pred - &coming;
    let again = new().unwrap().step(&q, &f, &coming).unwrap();
    assert!(own.norm() < 0.2 * coming.norm(), "{own} against {coming}");
    assert!(again.dq_pred.norm() > 0.8 * coming.norm(), "{} against {coming}", again.dq_pred);
    // A pending displacement of the wrong size is refused by name.
    let err = settling.step_settling(&q, &f, &Vector::zeros(3), &coming).unwrap_err().to_string();
    assert!(err.contains("pending_m"), "{err}");
}

/// A state whose pads lean beyond the cone (forces measured off the
/// prediction): Eq. 12 as written asks one step to bring them back inside;
/// the leg's balance fixes most of the pads' load along the leg, so that
/// takes more than even a 0.5 m step and the QP is infeasible. With a
/// friction recovery `r` below 1 each pad's predicted lean is at most `mu
/// + (1 - r) (lean - mu)`, by the active set and Clarabel alike.
#[test]
fn a_pad_leaning_beyond_the_cone_is_brought_back_by_the_recovery_share() {
    let m = leg_with_patches(0.075);
    let e = SpatialEffectors::patches(2, 2).unwrap();
    let k = e.shared_stiffness(&[1000.0, 1000.0]).unwrap();
    let (q, mut f, _) = held(&m, &e, &k);
    let normals = m.normals(&q).unwrap();
    let (mu, lean) = (0.1, 0.15);
    for (i, n) in normals.iter().enumerate() {
        let (t1, _) = tangent_basis(n);
        let normal = -n.dot(&f.fixed_rows::<3>(3 * i).into_owned());
        let mut fi = f.fixed_rows_mut::<3>(3 * i);
        fi += t1 * (lean * normal);
    }
    // Each pad's lean, from its points' forces.
    let pad_lean = |forces: &Vector| -> Vec<f64> {
        (0..e.num_effectors())
            .map(|p| {
                let (mut sum, mut n) = (Vector3::zeros(), Vector3::zeros());
                for i in e.contacts_of(p) {
                    sum += forces.fixed_rows::<3>(3 * i);
                    n += normals[i];
                }
                let n = n.normalize();
                let (t1, t2) = tangent_basis(&n);
                t1.dot(&sum).hypot(t2.dot(&sum)) / -n.dot(&sum)
            })
            .collect()
    };
    assert!(pad_lean(&f).iter().all(|&l| (l - lean).abs() < 1e-9), "{:?}", pad_lean(&f));
    let with = |friction_recovery: f64, method: SpatialMethod| {
        let p = SpatialQpParams {
            friction_recovery,
            step_limit_m: 0.5,
            ..params(mu, SpatialFriction::Exact, SpatialStepLimit::Exact)
        };
        let mut c = SpatialController::new(m.clone(), e.clone(), k.clone(), p, method).unwrap();
        c.step(&q, &f, &dq_des()).unwrap()
    };
    for method in [SpatialMethod::WarmActiveSet, SpatialMethod::Clarabel] {
        assert_eq!(with(1.0, method).solver, QpSolverUsed::None, "{method:?}: Eq. 12 as written is feasible");
    }
    for r in [0.0, 0.05, 0.5] {
        let (a, b) = (with(r, SpatialMethod::WarmActiveSet), with(r, SpatialMethod::Clarabel));
        assert_eq!(a.solver, QpSolverUsed::ActiveSet, "r {r}");
        assert_eq!(b.solver, QpSolverUsed::Clarabel, "r {r}");
        // The solvers work in `u / step`: the gap scales with the step
        // (the loop's 1e-6 m at 1 cm).
        assert_abs_diff_eq!(a.dx_eq, b.dx_eq, epsilon = 1e-4 * 0.5);
        let bound = mu + (1.0 - r) * (lean - mu);
        for l in pad_lean(&a.forces_pred_n) {
            assert!(l <= bound * (1.0 + CONE_TOL) + 1e-9, "r {r}: lean {l} over {bound}");
        }
    }
    let bad = SpatialQpParams { friction_recovery: 1.5, ..SpatialQpParams::default() };
    let err =
        SpatialController::new(m.clone(), e.clone(), k.clone(), bad, SpatialMethod::Clarabel).unwrap_err();
    assert!(err.to_string().contains("friction_recovery"), "{err}");
}
