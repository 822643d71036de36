//! Drawn bodies: reproducible, inside their ranges, valid worlds that can be
//! saved and loaded, and trials whose controller knows only mass, height
//! and sex.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use approx::assert_abs_diff_eq;
use limb_sim::{Body, BodyDistribution, SimWorld, TrialConfig, run_trial};

#[test]
fn draws_are_reproducible_in_range_and_valid() {
    let d = BodyDistribution::default();
    let mut females = 0;
    for i in 0..200 {
        let b = d.draw(7, i).unwrap();
        assert_eq!(b, d.draw(7, i).unwrap(), "body {i} not reproducible");
        assert!((d.body_mass_kg[0]..=d.body_mass_kg[1]).contains(&b.body_mass_kg));
        assert!((d.height_m[0]..=d.height_m[1]).contains(&b.height_m));
        let f = b.world.effector.friction;
        assert!((d.friction[0]..=d.friction[1]).contains(&f));
        females += usize::from(b.sex == limb_model::Sex::Female);
        // The world builds with the leg at the start pose and its pads.
        SimWorld::new(&b.world, &[0.2, -0.1], &b.contact_distances_m).unwrap();
    }
    assert!((60..140).contains(&females), "{females} of 200 female");
    assert_ne!(d.draw(7, 0).unwrap(), d.draw(8, 0).unwrap());
    // Saved and loaded, the same body.
    let b = d.draw(3, 5).unwrap();
    assert_eq!(Body::from_toml(&b.to_toml().unwrap()).unwrap(), b);
    // Bad distributions are refused, naming the field.
    let bad = BodyDistribution { friction: [0.8, 0.3], ..BodyDistribution::default() };
    assert!(bad.draw(1, 1).unwrap_err().to_string().contains("friction"));
}

#[test]
fn a_drawn_body_runs_a_trial_with_a_model_from_mass_height_and_sex() {
    let b = BodyDistribution::default().draw(11, 0).unwrap();
    let cfg = b.trial(&TrialConfig { goal_rad: vec![0.4, 0.0], hold_s: 1.0, ..TrialConfig::default() });
    let model = cfg.model_params().unwrap();
    assert_abs_diff_eq!(model.links[0].length_m, b.world.ragdoll.thigh_length_m, epsilon = 1e-9);
    // The model knows mass, height and sex, not the drawn variation.
    assert_eq!(model, limb_model::LimbParams::leg_from_body(b.body_mass_kg, b.height_m, b.sex).unwrap());
    let r = run_trial(&cfg).unwrap();
    assert!(r.summary.events.iter().all(|e| e.kind.name() != "sensor"), "{:?}", r.summary.events);
    assert!(r.summary.max_normal_force_n.iter().all(|&f| f < 155.0), "{:?}", r.summary.max_normal_force_n);
}
