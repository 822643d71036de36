//! The methods that take a [`Pose`] give exactly what the methods that take
//! `q` give (the same arithmetic on the same directions), reuse storage of
//! any shape, and refuse a pose of another limb.

use limb_model::{
    ContactSet, LimbDescription, LimbModel, LimbParams, Matrix, ModelError, PassiveModel, Pose,
    StabilityScratch, Stiffness, Vector,
};

/// The leg with Riener & Edrich's passive moments scaled (every term
/// non-zero), the arm and a three-link chain.
fn models() -> Vec<LimbModel> {
    let mut p = LimbParams::leg();
    p.passive = PassiveModel::RienerEdrich1999;
    p.passive_scale = 1.3;
    let leg = LimbModel::new(p, ContactSet::leg()).expect("leg");
    let arm = LimbDescription::arm().model().expect("arm");
    let leg3: LimbDescription =
        toml::from_str(include_str!("../../limb-sim/limbs/leg3.toml")).expect("leg3 description");
    vec![leg, arm, leg3.model().expect("leg3")]
}

#[test]
fn pose_methods_equal_the_methods_of_q_bit_for_bit() {
    // One pose and one set of buffers reused across limbs of different
    // sizes: the buffers take each limb's shape.
    let mut pose = Pose::default();
    let (mut jac, mut jac_at, mut g, mut h, mut dh) =
        (Matrix::zeros(0, 0), Matrix::zeros(5, 1), Vector::zeros(0), Vector::zeros(7), Matrix::zeros(1, 1));
    let mut scratch = StabilityScratch::default();
    for model in models() {
        let (m, n) = (model.num_links(), model.num_contacts());
        let k = Stiffness::isotropic(n, 800.0).expect("stiffness");
        for a in [-0.7, 0.2, 1.1] {
            let q = Vector::from_fn(m, |j, _| a - 0.35 * j as f64);
            model.pose_into(&q, &mut pose).expect("pose");
            assert_eq!(pose.q(), &q);
            assert_eq!(pose.joints(), model.joint_positions(&q).expect("joints").as_slice());
            for j in 0..m {
                assert_eq!(pose.along(j).x, q[j].cos());
                assert_eq!(pose.normal(j).x, q[j].sin());
            }
            model.contact_jacobian_into(&pose, None, &mut jac).expect("J");
            assert_eq!(jac, model.contact_jacobian(&q).expect("J"));
            let x = model.contact_positions(&q).expect("x") + Vector::from_fn(2 * n, |r, _| 0.01 * r as f64);
            model.contact_jacobian_into(&pose, Some(&x), &mut jac_at).expect("J at x");
            assert_eq!(jac_at, model.contact_jacobian_at(&q, &x).expect("J at x"));
            model.gravity_into(&pose, &mut g).expect("g");
            assert_eq!(g, model.gravity(&q).expect("g"));
            model.passive_torque_into(&pose, &mut h).expect("h");
            assert_eq!(h, model.passive_torque(&q).expect("h"));
            model.passive_jacobian_into(&pose, &mut dh).expect("dh");
            assert_eq!(dh, model.passive_jacobian(&q).expect("dh"));
            let mut both = dh.clone();
            model.add_gravity_jacobian_at(&pose, &mut both).expect("dg");
            assert_eq!(
                both,
                model.passive_jacobian(&q).expect("dh") + model.gravity_jacobian(&q).expect("dg")
            );
            let f = Vector::from_fn(2 * n, |r, _| if r % 2 == 0 { 3.0 } else { -40.0 - r as f64 });
            let at = model.min_stability_at(&pose, &k, &f, &mut scratch).expect("stability");
            assert_eq!(at, model.min_stability(&q, &k, &f).expect("stability"));
            // The smallest eigenvalue of the full computation, to rounding.
            let full = model.stability(&q, &k, &f).expect("stability").min_eigenvalue_nm_per_rad;
            assert!((at - full).abs() <= 1e-9 * full.abs().max(1.0), "{at} vs {full}");
        }
    }
}

#[test]
fn a_pose_of_another_limb_or_a_bad_q_is_refused() {
    let models = models();
    let (leg, leg3) = (&models[0], &models[2]);
    let pose = leg3.pose(&Vector::from_element(3, 0.1)).expect("pose");
    let mut out = Matrix::zeros(0, 0);
    let err = leg.contact_jacobian_into(&pose, None, &mut out).expect_err("a three-link pose");
    assert!(matches!(err, ModelError::DimensionMismatch { what: "pose", expected: 2, got: 3 }), "{err}");
    let mut g = Vector::zeros(0);
    assert!(leg.gravity_into(&pose, &mut g).is_err());
    assert!(leg.pose(&Vector::from_vec(vec![0.1, f64::NAN])).is_err());
    assert!(leg.pose(&Vector::from_vec(vec![0.1])).is_err());
    let leg_pose = leg.pose(&Vector::from_vec(vec![0.1, 0.2])).expect("pose");
    let mut small = Matrix::zeros(1, 2);
    assert!(leg.add_gravity_jacobian_at(&leg_pose, &mut small).is_err());
    let bad_x = Vector::zeros(3);
    assert!(leg.contact_jacobian_into(&leg_pose, Some(&bad_x), &mut out).is_err());
}
