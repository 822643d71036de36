//! The leg from body mass, height and sex against de Leva's table itself.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use approx::{abs_diff_eq, assert_abs_diff_eq};
use limb_model::anthropometry::segment_table;
use limb_model::{LimbParams, Sex};

#[test]
fn the_reference_subjects_reproduce_the_table() {
    for sex in [Sex::Male, Sex::Female] {
        let t = segment_table(sex);
        let p = LimbParams::leg_from_body(t.body_mass_kg, t.stature_m, sex).unwrap();
        let (th, sh) = (p.links[0], p.links[1]);
        assert_abs_diff_eq!(th.length_m, t.length_m[0], epsilon = 1e-12);
        assert_abs_diff_eq!(sh.length_m, t.length_m[1], epsilon = 1e-12);
        assert_abs_diff_eq!(th.mass_kg, t.mass_fraction[0] * t.body_mass_kg, epsilon = 1e-12);
        assert_abs_diff_eq!(
            sh.mass_kg,
            (t.mass_fraction[1] + t.mass_fraction[2]) * t.body_mass_kg,
            epsilon = 1e-12
        );
        assert_abs_diff_eq!(th.com_m, t.com_fraction[0] * t.length_m[0], epsilon = 1e-12);
        // The shank's centre of mass moves toward the ankle with the foot.
        assert!(sh.com_m > t.com_fraction[1] * t.length_m[1] && sh.com_m < sh.length_m);
    }
}

#[test]
fn lengths_scale_with_height_and_masses_with_body_mass() {
    let a = LimbParams::leg_from_body(70.0, 1.70, Sex::Male).unwrap();
    let b = LimbParams::leg_from_body(140.0, 1.87, Sex::Male).unwrap();
    for j in 0..2 {
        assert_abs_diff_eq!(b.links[j].length_m / a.links[j].length_m, 1.87 / 1.70, epsilon = 1e-12);
        assert_abs_diff_eq!(b.links[j].mass_kg / a.links[j].mass_kg, 2.0, epsilon = 1e-12);
    }
    assert!(LimbParams::leg_from_body(f64::NAN, 1.7, Sex::Female).is_err());
    assert!(LimbParams::leg_from_body(70.0, 3.0, Sex::Female).is_err());
}

#[test]
fn the_arm_of_the_reference_subjects_reproduces_the_table() {
    // The forearm carries the hand: mass theirs together, centre of mass
    // theirs together (the hand's beyond the wrist at its own fraction).
    use limb_model::ContactSet;
    use limb_model::arm::{ARM_RADIUS_M, arm_table};
    for sex in [Sex::Male, Sex::Female] {
        let t = arm_table(sex);
        let p = LimbParams::arm_from_body(t.body_mass_kg, t.stature_m, sex).unwrap();
        let [mu, mf, mh] = t.mass_fraction.map(|f| f * t.body_mass_kg);
        let [lu, lf, lh] = t.length_m;
        assert_abs_diff_eq!(p.links[0].length_m, lu, epsilon = 1e-12);
        assert_abs_diff_eq!(p.links[1].length_m, lf, epsilon = 1e-12);
        assert_abs_diff_eq!(p.links[0].mass_kg, mu, epsilon = 1e-12);
        assert_abs_diff_eq!(p.links[1].mass_kg, mf + mh, epsilon = 1e-12);
        assert_abs_diff_eq!(p.links[0].com_m, t.com_fraction[0] * lu, epsilon = 1e-12);
        let com_f = (mf * t.com_fraction[1] * lf + mh * (lf + t.com_fraction[2] * lh)) / (mf + mh);
        assert_abs_diff_eq!(p.links[1].com_m, com_f, epsilon = 1e-12);
        // The pads on the links, 60% and 50% along.
        let c = ContactSet::arm(&p);
        assert!(abs_diff_eq!(c.contacts[0].distance_m, 0.6 * lu, epsilon = 1e-12) && c.contacts[1].link == 1);
    }
    // The reference male's radii are the stated circumferences'.
    let male = LimbParams::arm();
    assert_abs_diff_eq!(male.links[0].radius_m, ARM_RADIUS_M[0], epsilon = 1e-12);
    assert_abs_diff_eq!(male.links[1].radius_m, ARM_RADIUS_M[1], epsilon = 1e-12);
    // A person twice as heavy at the same height: masses double, radii grow
    // by sqrt(2).
    let t = arm_table(Sex::Male);
    let heavy = LimbParams::arm_from_body(2.0 * t.body_mass_kg, t.stature_m, Sex::Male).unwrap();
    assert_abs_diff_eq!(heavy.links[1].mass_kg / male.links[1].mass_kg, 2.0, epsilon = 1e-12);
    assert_abs_diff_eq!(heavy.links[0].radius_m / male.links[0].radius_m, 2f64.sqrt(), epsilon = 1e-12);
    let err = LimbParams::arm_from_body(f64::NAN, 1.7, Sex::Female).unwrap_err();
    assert!(err.to_string().contains("body_mass_kg"), "{err}");
}
