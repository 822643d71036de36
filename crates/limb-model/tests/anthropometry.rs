//! The leg from body mass, height and sex against de Leva's table itself.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use limb_model::anthropometry::segment_table;
use limb_model::{LimbParams, Sex};

#[test]
fn the_reference_subjects_reproduce_the_table() {
    for sex in [Sex::Male, Sex::Female] {
        let t = segment_table(sex);
        let p = LimbParams::leg_from_body(t.body_mass_kg, t.stature_m, sex).unwrap();
        let (th, sh) = (p.links[0], p.links[1]);
        assert!((th.length_m - t.length_m[0]).abs() < 1e-12 && (sh.length_m - t.length_m[1]).abs() < 1e-12);
        assert!((th.mass_kg - t.mass_fraction[0] * t.body_mass_kg).abs() < 1e-12);
        assert!((sh.mass_kg - (t.mass_fraction[1] + t.mass_fraction[2]) * t.body_mass_kg).abs() < 1e-12);
        assert!((th.com_m - t.com_fraction[0] * t.length_m[0]).abs() < 1e-12);
        // The shank's centre of mass moves toward the ankle with the foot.
        assert!(sh.com_m > t.com_fraction[1] * t.length_m[1] && sh.com_m < sh.length_m);
    }
}

#[test]
fn lengths_scale_with_height_and_masses_with_body_mass() {
    let a = LimbParams::leg_from_body(70.0, 1.70, Sex::Male).unwrap();
    let b = LimbParams::leg_from_body(140.0, 1.87, Sex::Male).unwrap();
    for j in 0..2 {
        assert!((b.links[j].length_m / a.links[j].length_m - 1.87 / 1.70).abs() < 1e-12);
        assert!((b.links[j].mass_kg / a.links[j].mass_kg - 2.0).abs() < 1e-12);
    }
    assert!(LimbParams::leg_from_body(f64::NAN, 1.7, Sex::Female).is_err());
    assert!(LimbParams::leg_from_body(70.0, 3.0, Sex::Female).is_err());
}
