//! The 3D QP (`limb_mpc::spatial`) on the spatial leg held in its plane:
//! every limit holds on the exact cones; the paper's sampled pyramid lets
//! the tangential force leave the true cone by up to 1 / cos(pi / k) and
//! converges to the exact cone's solution as its facets grow; a failed
//! solve commands no step; bad input is an error naming the field.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use limb_model::{Matrix, SpatialModel, Vector};
use limb_mpc::spatial::{
    SpatialFriction, SpatialQpParams, SpatialStepLimit, solve_spatial_step, tangent_basis,
};
use nalgebra::Vector3;

/// The spatial leg held at a pose in its plane by normal forces alone (the
/// effectors of 1000 N/m placed so that each pad pushes along its normal
/// with the force statics asks, `J^T f = G`): inside every friction cone,
/// as a controller starts. The model, its joint angles, the stiffness and
/// the forces on the limb.
fn held() -> (SpatialModel, Vector, Matrix, Vector) {
    let m = SpatialModel::leg();
    let q = Vector::from_row_slice(&[0.3, 0.0, 0.0, -0.2]);
    let (jac, g) = (m.contact_jacobian(&q).unwrap(), m.gravity(&q).unwrap());
    let normals = m.normals(&q).unwrap();
    // G = sum_i N_i J_i^T (-n_i): two unknowns, solved in least squares
    // (the abduction and rotation rows are zero by symmetry).
    let a = Matrix::from_fn(4, 2, |r, i| -(jac.fixed_view::<3, 4>(3 * i, 0).transpose() * normals[i])[r]);
    let normal = a.clone().svd(true, true).solve(&g, 1e-12).unwrap();
    assert!((&a * &normal - &g).amax() < 1e-9 && normal.iter().all(|&n| n > 5.0), "{normal}");
    let f = Vector::from_fn(6, |r, _| -normal[r / 3] * normals[r / 3][r % 3]);
    (m, q, Matrix::identity(6, 6) * 1000.0, f)
}

/// Each contact's compressive normal force and tangential magnitude.
fn normal_and_tangential(m: &SpatialModel, q: &Vector, f: &Vector) -> Vec<(f64, f64)> {
    m.normals(q)
        .unwrap()
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let fi = Vector3::new(f[3 * i], f[3 * i + 1], f[3 * i + 2]);
            let (t1, t2) = tangent_basis(n);
            (-n.dot(&fi), (t1.dot(&fi).powi(2) + t2.dot(&fi).powi(2)).sqrt())
        })
        .collect()
}

/// Lift the thigh and swing the leg outwards (abduction), which the pads
/// can only follow with tangential forces.
fn dq_des() -> Vector {
    Vector::from_row_slice(&[0.01, 0.02, 0.0, 0.0])
}

/// A friction coefficient low enough that the cone binds on this step.
const LOW_MU: f64 = 0.03;

#[test]
fn the_exact_cones_step_keeps_every_limit() {
    let (m, q, k, f) = held();
    let params = SpatialQpParams { mu: LOW_MU, ..SpatialQpParams::default() };
    let s = solve_spatial_step(&m, &q, &k, &f, &dq_des(), &params).unwrap();
    assert!(matches!(s.status, limb_mpc::QpStatus::Solved), "{:?}", s.status);
    for i in 0..2 {
        assert!(s.dx_eq.fixed_rows::<3>(3 * i).norm() <= params.step_limit_m + 1e-9, "{}", s.dx_eq);
    }
    let forces = normal_and_tangential(&m, &q, &s.forces_pred_n);
    for &(n, t) in &forces {
        assert!(n >= params.f_break_n - 1e-6 && n <= params.f_discomfort_n + 1e-6, "{forces:?}");
        assert!(t <= LOW_MU * n + 1e-6, "{forces:?}");
    }
    // The cone binds: the step is friction-limited on some pad.
    assert!(forces.iter().any(|&(n, t)| t > 0.99 * LOW_MU * n), "{forces:?}");
    // It still moves the way it was asked, less than asked.
    assert!(s.dq_pred[1] > 0.0 && s.dq_pred[1] < 0.02, "{}", s.dq_pred);
}

#[test]
fn the_sampled_pyramid_leaves_the_true_cone_between_facets_and_converges_to_it() {
    let (m, q, k, f) = held();
    let exact = SpatialQpParams { mu: LOW_MU, ..SpatialQpParams::default() };
    let e = solve_spatial_step(&m, &q, &k, &f, &dq_des(), &exact).unwrap();
    let mut previous_gap = f64::INFINITY;
    for facets in [4, 8, 16, 64] {
        let p = SpatialQpParams { friction: SpatialFriction::Pyramid { facets }, ..exact.clone() };
        let s = solve_spatial_step(&m, &q, &k, &f, &dq_des(), &p).unwrap();
        assert!(matches!(s.status, limb_mpc::QpStatus::Solved), "{facets}: {:?}", s.status);
        let worst = normal_and_tangential(&m, &q, &s.forces_pred_n)
            .iter()
            .map(|&(n, t)| t / (LOW_MU * n))
            .fold(0.0, f64::max);
        // Within the pyramid: at most 1 / cos(pi / k) of the cone's radius.
        let bound = 1.0 / (std::f64::consts::PI / facets as f64).cos();
        assert!(worst <= bound + 1e-6, "{facets} facets: {worst} of the cone against {bound}");
        let gap = (&s.dx_eq - &e.dx_eq).amax();
        assert!(gap <= previous_gap + 1e-9, "{facets} facets: {gap} after {previous_gap}");
        previous_gap = gap;
        if facets == 4 {
            assert!(worst > 1.0 + 1e-3, "the 4-facet pyramid stayed inside the cone: {worst}");
        }
    }
    assert!(previous_gap < 2e-4, "64 facets are {previous_gap} m from the exact cone's step");
}

#[test]
fn the_sampled_step_limit_is_clipped_to_the_norm() {
    let (m, q, k, f) = held();
    let big = Vector::from_row_slice(&[0.2, 0.1, 0.05, -0.1]);
    for step in [SpatialStepLimit::Sampled { directions: 20 }, SpatialStepLimit::Exact] {
        let p = SpatialQpParams { step, ..SpatialQpParams::default() };
        let s = solve_spatial_step(&m, &q, &k, &f, &big, &p).unwrap();
        for i in 0..2 {
            assert!(s.dx_eq.fixed_rows::<3>(3 * i).norm() <= p.step_limit_m + 1e-12, "{step:?}: {}", s.dx_eq);
        }
        // A large request is cut at the step limit: some effector moves the whole way.
        let longest = (0..2).map(|i| s.dx_eq.fixed_rows::<3>(3 * i).norm()).fold(0.0, f64::max);
        assert!(longest > 0.9 * p.step_limit_m, "{step:?}: {longest}");
    }
}

#[test]
fn an_infeasible_step_commands_nothing_or_the_relaxed_step() {
    let (m, q, k, f) = held();
    // No pad can be pressed at 140 N or more within one step from here.
    let hard = SpatialQpParams { f_break_n: 140.0, ..SpatialQpParams::default() };
    assert!(!hard.relax_on_failure);
    let s = solve_spatial_step(&m, &q, &k, &f, &dq_des(), &hard).unwrap();
    assert!(!matches!(s.status, limb_mpc::QpStatus::Solved), "{:?}", s.status);
    assert_eq!(s.dx_eq, Vector::zeros(6));
    assert!(!s.relaxed);
    // Relaxed: the step cuts the bound's total violation (the L1 penalty's
    // sum) as far as the step limit lets it; the pads share the weight, so
    // pressing the thigh harder lifts some of it off the shank.
    let soft = SpatialQpParams { relax_on_failure: true, ..hard };
    let r = solve_spatial_step(&m, &q, &k, &f, &dq_des(), &soft).unwrap();
    assert!(r.relaxed && matches!(r.status, limb_mpc::QpStatus::Solved), "{r:?}");
    let violation =
        |f: &Vector| normal_and_tangential(&m, &q, f).iter().map(|&(n, _)| (140.0 - n).max(0.0)).sum::<f64>();
    let (before, after) = (violation(&f), violation(&r.forces_pred_n));
    assert!(after < before - 5.0, "{before} N short of the bound -> {after} N");
    for i in 0..2 {
        let step = r.dx_eq.fixed_rows::<3>(3 * i).norm();
        assert!(step <= soft.step_limit_m + 1e-12 && step > 0.9 * soft.step_limit_m, "{}", r.dx_eq);
    }
}

#[test]
fn bad_input_is_an_error_naming_the_field() {
    let (m, q, k, f) = held();
    let err =
        |p: SpatialQpParams, dq: &Vector| solve_spatial_step(&m, &q, &k, &f, dq, &p).unwrap_err().to_string();
    let d = SpatialQpParams::default();
    assert!(
        err(SpatialQpParams { friction: SpatialFriction::Pyramid { facets: 2 }, ..d.clone() }, &dq_des())
            .contains("friction.facets")
    );
    assert!(
        err(SpatialQpParams { step: SpatialStepLimit::Sampled { directions: 3 }, ..d.clone() }, &dq_des())
            .contains("step.directions")
    );
    assert!(err(SpatialQpParams { mu: -1.0, ..d.clone() }, &dq_des()).contains("mu"));
    assert!(
        err(SpatialQpParams { joint_limits_rad: vec![[0.0, 1.0]], ..d.clone() }, &dq_des())
            .contains("joint_limits_rad")
    );
    assert!(err(d.clone(), &Vector::zeros(3)).contains("dq_des"));
    assert!(err(d, &Vector::from_row_slice(&[f64::NAN, 0.0, 0.0, 0.0])).contains("dq_des"));
}
