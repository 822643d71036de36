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
        scratch.prepare(&model, &pose, &s.x, &s.f, false).unwrap();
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

/// The bias band against the residual itself: readings biased by the
/// realistic sensing's bounds, each with the sign that changes the residual
/// most, at a lift's first and last pose. The change the biases make,
/// computed from [`ExternalMomentCheck::residual`] at the biased readings,
/// is the band's bias term to first order (the terms bilinear in the two
/// biases are left out), and the band is not zero: the bias does not
/// cancel across a move.
#[test]
fn the_bias_band_is_what_the_worst_bias_adds_across_a_move() {
    let model = LimbModel::leg();
    let k = Stiffness::isotropic(2, 1000.0).unwrap();
    let noise = crate::SensorNoise::REALISTIC;
    let params = SafetyParams { sensor_noise: noise, ..SafetyParams::default() };
    let sample = |q: &Vector, s: &crate::MpcState| {
        let pose = model.pose(q).unwrap();
        let mut scratch = Scratch::default();
        scratch.prepare(&model, &pose, &s.x, &s.f, true).unwrap();
        let mut out = Sample::default();
        let normal = [20.0, 20.0];
        ExternalMomentCheck::sample_into(
            &mut out,
            &model,
            &params,
            &pose,
            &mut scratch,
            &s.f,
            &normal,
            true,
            true,
        )
        .unwrap();
        out
    };
    let (q0, q1) = (Vector::from_row_slice(&[0.2, -0.1]), Vector::from_row_slice(&[0.7, 0.35]));
    let (s0, s1) = (
        crate::MpcState::at_rest(&model, &k, &q0).unwrap(),
        crate::MpcState::at_rest(&model, &k, &q1).unwrap(),
    );
    let (then, now) = (sample(&q0, &s0), sample(&q1, &s1));
    let width = Sample::bias_width(2, 2);
    for j in 0..2 {
        let band = ExternalMomentCheck::bias_band(&noise, &then, &now, j, 2, 2);
        assert!(band > 0.05, "joint {j}: {band}");
        // The worst biases: each at its bound with the sign of its
        // coefficient's change at joint j.
        let sign = |r: usize| (now.bias[j * width + r] - then.bias[j * width + r]).signum();
        let b_f = Vector::from_iterator(4, (0..4).map(|r| noise.force_bias_n * sign(r)));
        let b_q = Vector::from_iterator(2, (0..2).map(|c| noise.angle_bias_rad * sign(4 + c)));
        let biased = |q: &Vector, s: &crate::MpcState| {
            ExternalMomentCheck::residual(&model, &(q + &b_q), &s.x, &(&s.f + &b_f)).unwrap()[j]
                - ExternalMomentCheck::residual(&model, q, &s.x, &s.f).unwrap()[j]
        };
        let added = biased(&q1, &s1) - biased(&q0, &s0);
        assert!((added - band).abs() < 0.05 * band, "joint {j}: the bias adds {added}, the band {band}");
    }
}
