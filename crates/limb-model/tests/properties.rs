//! Property tests over random valid limbs of 1 to 4 links.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

mod common;

use common::{fd_gradient, fd_jacobian, rel_err};
use limb_model::{
    Contact, ContactSet, EquilibriumOptions, LimbModel, LimbParams, Linearization, LinkParams, PassiveModel,
    Stiffness, Vector,
};
use proptest::prelude::*;

/// A random limb with one contact per link, a configuration and a stiffness.
fn limb_and_state() -> impl Strategy<Value = (LimbModel, Vector, Stiffness)> {
    (1usize..=4)
        .prop_flat_map(|m| {
            (
                prop::collection::vec(
                    (0.1f64..0.6, 0.5f64..15.0, 0.05f64..0.95, 0.0f64..0.1, 0.1f64..0.9),
                    m,
                ),
                prop::collection::vec(-1.2f64..1.2, m),
                200.0f64..3000.0,
            )
        })
        .prop_map(|(links, q, k)| {
            let params = LimbParams {
                links: links
                    .iter()
                    .map(|&(l, mass, c, r, _)| LinkParams {
                        length_m: l,
                        mass_kg: mass,
                        com_m: c * l,
                        radius_m: r,
                    })
                    .collect(),
                gravity_mps2: 9.81,
                passive: PassiveModel::None,
                passive_scale: 1.0,
            };
            let contacts = ContactSet {
                contacts: links
                    .iter()
                    .enumerate()
                    .map(|(i, &(l, _, _, _, d))| Contact { link: i, distance_m: d * l })
                    .collect(),
            };
            let n = links.len();
            let model = LimbModel::new(params, contacts).expect("generated limbs are valid");
            (model, Vector::from_vec(q), Stiffness::isotropic(n, k).expect("k > 0"))
        })
}

/// FD step and tolerance as in `model.rs` (smooth trig, O(1) arguments).
const H: f64 = 1e-5;
const FD_TOL: f64 = 1e-7;

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    #[test]
    fn gravity_jacobians_and_positions_agree_with_fd((model, q, _k) in limb_and_state()) {
        let g = model.gravity(&q).unwrap();
        let fd = fd_gradient(|v| model.potential_energy(v).unwrap(), &q, H);
        prop_assert!(rel_err(&g.as_slice(), &fd.as_slice()) < FD_TOL);
        let j = model.contact_jacobian(&q).unwrap();
        let fd = fd_jacobian(|v| model.contact_positions(v).unwrap(), &q, H);
        prop_assert!(rel_err(&j.as_slice(), &fd.as_slice()) < FD_TOL);
        let dg = model.gravity_jacobian(&q).unwrap();
        let fd = fd_jacobian(|v| model.gravity(v).unwrap(), &q, H);
        prop_assert!(rel_err(&dg.as_slice(), &fd.as_slice()) < FD_TOL);
        let f = Vector::from_fn(2 * model.num_contacts(), |i, _| 30.0 * ((i as f64) * 1.7).sin());
        let d = model.jacobian_transpose_derivative(&q, &f).unwrap();
        let fd = fd_jacobian(|v| model.contact_jacobian(v).unwrap().transpose() * &f, &q, H);
        prop_assert!(rel_err(&d.as_slice(), &fd.as_slice()) < FD_TOL);
    }

    #[test]
    fn exact_linearization_matches_fd_of_equilibrium((model, q, k) in limb_and_state()) {
        // An equilibrium at q: the minimum-norm forces with J^T f = g(q), and
        // x_eq = x(q) + K^-1 f.
        let jac = model.contact_jacobian(&q).unwrap();
        let load = model.gravity(&q).unwrap();
        let f = jac.transpose().svd(true, true).solve(&load, 1e-12).unwrap();
        prop_assume!((jac.transpose() * &f - &load).norm() < 1e-9 * (1.0 + load.norm()));
        let x_eq = model.contact_positions(&q).unwrap() + k.compliance().unwrap() * &f;
        let lin = model.linearize(&q, &k, &f, Linearization::Exact);
        prop_assume!(lin.is_ok());
        let lin = lin.unwrap();
        // Skip states near a fold of the equilibrium map (seen: a 2-link
        // state with rcond 2e-3, where x_eq + 1e-4 already has no nearby
        // equilibrium; a 1-link state whose 1x1 matrix was 0.0016 N m/rad
        // against J^T K J = 9 N m/rad): there the FD truncation error,
        // ~h^2 / sigma_min^3, swamps the comparison. The measure is the
        // smallest singular value against the effectors' stiffness term,
        // which also works for m = 1 (where sigma_min / sigma_max is 1).
        let sv = lin.system.singular_values();
        let stiff_scale = (jac.transpose() * k.matrix() * &jac).norm();
        prop_assume!(sv.min() / stiff_scale > 2e-2);
        let solve = |xe: &Vector| model.equilibrium(xe, &k, &q, &EquilibriumOptions::default()).map(|s| s.q);
        let h = 1e-6;
        let mut fd = limb_model::Matrix::zeros(q.len(), x_eq.len());
        for c in 0..x_eq.len() {
            let (mut xp, mut xm) = (x_eq.clone(), x_eq.clone());
            xp[c] += h;
            xm[c] -= h;
            let (Ok(qp), Ok(qm)) = (solve(&xp), solve(&xm)) else { return Err(TestCaseError::reject("solver")) };
            fd.set_column(c, &((qp - qm) / (2.0 * h)));
        }
        let rel = (&lin.dq_dxeq - &fd).norm() / (1e-9 + fd.norm());
        // Equilibrium solved to 1e-13 relative; with the 2e-2 conditioning
        // floor the FD noise is mostly below ~1e-6 relative, at most 1.4e-5
        // seen (a random case of CI: a 2-link limb at [0.988, -0.343] rad,
        // its thigh contact 4.9 cm from the hip, K = 476 N/m; kept in
        // properties.proptest-regressions).
        prop_assert!(rel < 5e-5, "rel {}", rel);
    }
}
