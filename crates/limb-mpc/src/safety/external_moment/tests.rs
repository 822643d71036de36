//! The residual's derivative against central differences and the layout
//! of a sample's terms.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use super::sample::{Sample, term_offset};
use super::*;
use limb_model::Stiffness;

#[test]
fn the_residual_jacobian_matches_central_differences() {
    let model = LimbModel::leg();
    let k = Stiffness::isotropic(2, 1000.0).unwrap();
    for q in [[0.2, -0.1], [0.6, 0.3], [1.1, -0.7]] {
        let q = Vector::from_row_slice(&q);
        let s = crate::MpcState::at_rest(&model, &k, &q).unwrap();
        // Forces off their equilibrium, so that every term counts.
        let f = &s.f + Vector::from_row_slice(&[3.0, -7.0, 5.0, 11.0]);
        let p = &s.x + Vector::from_row_slice(&[0.01, -0.004, -0.02, 0.003]);
        let d = ExternalMomentCheck::residual_jacobian(&model, &q, &f).unwrap();
        let h = 1e-6;
        for c in 0..2 {
            let (mut up, mut down) = (q.clone(), q.clone());
            up[c] += h;
            down[c] -= h;
            let fd = (ExternalMomentCheck::residual(&model, &up, &p, &f).unwrap()
                - ExternalMomentCheck::residual(&model, &down, &p, &f).unwrap())
                / (2.0 * h);
            for r in 0..2 {
                assert!((d[(r, c)] - fd[r]).abs() < 1e-6 * (1.0 + fd[r].abs()), "{d} vs {fd} at ({r}, {c})");
            }
        }
    }
}

#[test]
fn a_sample_holds_every_joints_terms_at_its_offset() {
    let leg3: limb_model::LimbDescription =
        toml::from_str(include_str!("../../../../limb-sim/limbs/leg3.toml")).unwrap();
    for model in
        [LimbModel::leg(), limb_model::LimbDescription::arm().model().unwrap(), leg3.model().unwrap()]
    {
        let m = model.num_links();
        let k = Stiffness::isotropic(model.num_contacts(), 1000.0).unwrap();
        let q = Vector::from_element(m, 0.3);
        let s = crate::MpcState::at_rest(&model, &k, &q).unwrap();
        let normal = vec![10.0; model.num_contacts()];
        let params = SafetyParams::default();
        let pose = model.pose(&q).unwrap();
        let mut scratch = Scratch::default();
        model.contact_jacobian_into(&pose, Some(&s.x), &mut scratch.jac).unwrap();
        let mut sample = Sample::default();
        ExternalMomentCheck::sample_into(
            &mut sample,
            &model,
            &params,
            &pose,
            &mut scratch,
            &s.f,
            &normal,
            false,
        )
        .unwrap();
        // Gravity, passive, one distal length term and one per proximal link.
        let count: usize = (0..m).map(|j| 3 + j).sum();
        assert_eq!(sample.terms.len(), count);
        assert_eq!(term_offset(m), count);
        for j in 0..m {
            assert_eq!(sample.terms[term_offset(j)], model.gravity(&q).unwrap()[j]);
        }
    }
}
