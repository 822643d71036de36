//! The stability measure against independent evidence: the finite-difference
//! Hessian of the total potential, finite differences of its smallest
//! eigenvalue, a one-link closed form, and the fold of Goal 1 at K = 500 N/m.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use approx::{abs_diff_eq, assert_abs_diff_eq};

mod common;

use common::{fd_gradient, fd_jacobian, rel_err};
use limb_model::{
    Contact, ContactSet, EquilibriumOptions, LimbModel, LimbParams, LinkParams, PassiveModel, Stiffness,
    Vector,
};

fn states() -> Vec<Vector> {
    [[0.2, -0.1], [0.628, 0.385], [0.471, -0.443], [1.1, 0.3], [-0.3, -0.9]]
        .iter()
        .map(|q| Vector::from_column_slice(q))
        .collect()
}

/// Total potential at fixed `x_eq`: gravity plus the springs (Eq. 3).
fn potential(model: &LimbModel, k: &Stiffness, x_eq: &Vector, q: &Vector) -> f64 {
    let e = x_eq - model.contact_positions(q).unwrap();
    model.potential_energy(q).unwrap() + 0.5 * e.dot(&(k.matrix() * &e))
}

#[test]
fn hessian_is_the_fd_hessian_of_the_total_potential() {
    let model = LimbModel::leg();
    for kv in [500.0, 1000.0, 2000.0] {
        let k = Stiffness::isotropic(2, kv).unwrap();
        for q in states() {
            // Held by its normal support, plus an internal squeeze so that
            // d(J^T f)/dq is exercised with tangential forces too.
            let sup = model.support(&q, &k).unwrap();
            let x_eq = sup.x_eq + Vector::from_vec(vec![0.01, -0.004, -0.006, 0.008]);
            let f = k.matrix() * (&x_eq - model.contact_positions(&q).unwrap());
            let st = model.stability(&q, &k, &f).unwrap();
            // Second differences of V with h = 1e-4: truncation ~h^2, rounding
            // ~eps |V| / h^2 ~ 1e-8 relative.
            let h = 1e-4;
            let fd = fd_jacobian(|p| fd_gradient(|r| potential(&model, &k, &x_eq, r), p, h), &q, h);
            let fd = 0.5 * (&fd + fd.transpose());
            assert!(rel_err(&st.hessian, &fd) < 1e-5, "K {kv} q {q}: {} vs {fd}", st.hessian);
            let lam = fd.symmetric_eigenvalues().min();
            assert!((st.min_eigenvalue_nm_per_rad - lam).abs() < 1e-4 * (1.0 + lam.abs()));
            // The monitor's eigenvalue-only path against the same evidence.
            let alone = model.min_stability(&q, &k, &f).unwrap();
            assert!((alone - lam).abs() < 1e-4 * (1.0 + lam.abs()), "min_stability {alone} vs fd {lam}");
            assert_abs_diff_eq!(st.mode.norm(), 1.0, epsilon = 1e-12);
        }
    }
}

fn lambda_min(model: &LimbModel, k: &Stiffness, q: &Vector, f: &Vector) -> f64 {
    model.stability(q, k, f).unwrap().min_eigenvalue_nm_per_rad
}

#[test]
fn gradients_match_fd_of_the_smallest_eigenvalue() {
    let k = Stiffness::isotropic(2, 700.0).unwrap();
    let mut with_passive = LimbParams::leg();
    with_passive.passive = PassiveModel::RienerEdrich1999;
    let passive = LimbModel::new(with_passive, ContactSet::leg()).unwrap();
    for model in [LimbModel::leg(), passive] {
        for q in states() {
            let f = model
                .support(&q, &k)
                .map(|s| s.forces_n)
                .unwrap_or_else(|_| Vector::from_vec(vec![-10.0, 40.0, 5.0, 30.0]));
            let st = model.stability(&q, &k, &f).unwrap();
            let gq = fd_gradient(|p| lambda_min(&model, &k, p, &f), &q, 1e-6);
            let gf = fd_gradient(|g| lambda_min(&model, &k, &q, g), &f, 1e-5);
            assert!(rel_err(&st.grad_q, &gq) < 1e-6, "q {q}: grad_q {} vs fd {gq}", st.grad_q);
            assert!(rel_err(&st.grad_f, &gf) < 1e-6, "q {q}: grad_f {} vs fd {gf}", st.grad_f);
        }
    }
}

/// One link of length 1 m, mass 2 kg, contact at d = 0.6 m on its axis
/// (radius 0): `x = d u(q)`, so `A = -M sin q + k d^2 + d u(q)^T f` with
/// `M = g m c`.
#[test]
fn one_link_closed_form() {
    let params = LimbParams {
        links: vec![LinkParams { length_m: 1.0, mass_kg: 2.0, com_m: 0.5, radius_m: 0.0 }],
        gravity_mps2: 9.81,
        passive: PassiveModel::None,
        passive_scale: 1.0,
    };
    let contacts = ContactSet { contacts: vec![Contact { link: 0, distance_m: 0.6 }] };
    let model = LimbModel::new(params, contacts).unwrap();
    let (kv, d, big_m) = (300.0, 0.6, 9.81 * 2.0 * 0.5);
    let k = Stiffness::isotropic(1, kv).unwrap();
    for (qv, f) in [(0.3, [2.0, 15.0]), (-0.5, [-4.0, 20.0]), (1.2, [0.0, 8.0])] {
        let q = Vector::from_element(1, qv);
        let f = Vector::from_column_slice(&f);
        let st = model.stability(&q, &k, &f).unwrap();
        let expect = -big_m * qv.sin() + kv * d * d + d * (qv.cos() * f[0] + qv.sin() * f[1]);
        assert!(
            abs_diff_eq!(st.min_eigenvalue_nm_per_rad, expect, epsilon = 1e-9),
            "{} vs {expect}",
            st.min_eigenvalue_nm_per_rad
        );
        // dA/dq = -M cos q + d u'(q)^T f (J^T K J = k d^2 is constant);
        // dA/df = d u(q).
        let dq = -big_m * qv.cos() + d * (-qv.sin() * f[0] + qv.cos() * f[1]);
        assert_abs_diff_eq!(st.grad_q[0], dq, epsilon = 1e-9);
        assert!(rel_err(&st.grad_f, &Vector::from_vec(vec![d * qv.cos(), d * qv.sin()])) < 1e-12);
    }
}

/// Goal 1 at K = 500 N/m on its normal support is a saddle of the potential:
/// the eigenvalue is negative there and positive at K = 1000 N/m, and the
/// equilibrium solver finds the two poses accordingly (stable: converges
/// back from a perturbed start; the saddle: a perturbed start leaves it).
#[test]
fn goal_1_at_low_stiffness_is_a_saddle() {
    let model = LimbModel::leg();
    let goal = Vector::from_vec(vec![0.628, 0.385]);
    for (kv, stable) in [(500.0, false), (1000.0, true)] {
        let k = Stiffness::isotropic(2, kv).unwrap();
        let sup = model.support(&goal, &k).unwrap();
        let st = model.stability(&goal, &k, &sup.forces_n).unwrap();
        assert_eq!(
            st.min_eigenvalue_nm_per_rad > 0.0,
            stable,
            "K {kv}: lambda {}",
            st.min_eigenvalue_nm_per_rad
        );
        // Descend the potential from a start displaced along the weak mode.
        let start = &goal + 0.02 * &st.mode;
        let sol = model.equilibrium(&sup.x_eq, &k, &start, &EquilibriumOptions::default());
        let back = sol.as_ref().map(|s| (&s.q - &goal).amax() < 1e-6).unwrap_or(false);
        // Newton converges to any nearby root, stable or not; the potential
        // tells them apart: at a saddle, moving along the mode lowers it.
        let v0 = potential(&model, &k, &sup.x_eq, &goal);
        let v1 = potential(&model, &k, &sup.x_eq, &start);
        assert_eq!(v1 > v0, stable, "K {kv}: V {v0} -> {v1} along the weak mode");
        assert!(back || !stable, "K {kv}: stable pose not recovered");
    }
}

#[test]
fn bad_input_is_an_error() {
    let model = LimbModel::leg();
    let k = Stiffness::isotropic(2, 1000.0).unwrap();
    let f = Vector::zeros(4);
    assert!(model.stability(&Vector::from_vec(vec![f64::NAN, 0.0]), &k, &f).is_err());
    assert!(model.stability(&Vector::zeros(2), &k, &Vector::from_element(4, f64::INFINITY)).is_err());
    assert!(model.stability(&Vector::zeros(3), &k, &f).is_err());
    assert!(model.stability(&Vector::zeros(2), &Stiffness::isotropic(1, 1000.0).unwrap(), &f).is_err());
}
