//! The limb description: the presets are the model's own leg and
//! arm, files round-trip, bad input names the field, and a distal load is
//! taken where it hangs (against the potential energy, differentiated by
//! finite differences).

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use approx::assert_abs_diff_eq;
use limb_model::{ContactSet, DistalLoad, LimbDescription, LimbParams, Vector};

#[test]
fn presets_are_the_models_leg_and_arm() {
    let leg = LimbDescription::leg();
    assert_eq!(leg.params().unwrap(), LimbParams::leg());
    assert_eq!(leg.contact_set(), ContactSet::leg());
    let arm = LimbDescription::arm();
    assert_eq!(arm.params().unwrap(), LimbParams::arm());
    assert_eq!(arm.contact_set(), ContactSet::arm(&LimbParams::arm()));
}

#[test]
fn files_round_trip_and_reject_unknown_keys() {
    for d in [LimbDescription::leg(), LimbDescription::arm()] {
        // Exact (serde_json's `float_roundtrip`: without it 0.18155119820627802
        // read back as 0.181551198206278).
        let text = toml::to_string(&d).unwrap();
        assert_eq!(toml::from_str::<LimbDescription>(&text).unwrap(), d, "{text}");
        let json = serde_json::to_string(&d).unwrap();
        assert_eq!(serde_json::from_str::<LimbDescription>(&json).unwrap(), d);
    }
    let mut v = serde_json::to_value(LimbDescription::leg()).unwrap();
    v["links"][0]["colour"] = serde_json::json!("red");
    let e = serde_json::from_value::<LimbDescription>(v).unwrap_err().to_string();
    assert!(e.contains("colour"), "{e}");
}

#[test]
fn bad_values_name_their_field() {
    type Edit = fn(&mut LimbDescription);
    let cases: [(&str, Edit); 6] = [
        ("links[1].mass_kg", |d| d.links[1].mass_kg = -1.0),
        ("links[0].com_m", |d| d.links[0].com_m = 2.0),
        ("links[1].radius_m[1]", |d| d.links[1].radius_m[1] = f64::NAN),
        ("joints[1].range_rad", |d| d.joints[1].range_rad = [0.5, 0.1]),
        ("joints", |d| {
            d.joints.pop();
        }),
        ("distal_load.mass_kg", |d| {
            d.distal_load = Some(DistalLoad { name: "foot".into(), mass_kg: f64::INFINITY })
        }),
    ];
    for (field, edit) in cases {
        let mut d = LimbDescription::leg();
        edit(&mut d);
        let e = d.validate().unwrap_err().to_string();
        assert!(e.contains(field), "{field}: {e}");
        assert!(d.model().is_err());
    }
    let mut d = LimbDescription::leg();
    d.contacts[1].link = 5;
    assert!(d.model().is_err(), "a contact on a link that does not exist");
}

/// Potential energy of a chain with point masses at each link's centre of
/// mass and `load_kg` at the last link's end, J.
fn potential(d: &LimbDescription, load_kg: f64, q: &[f64]) -> f64 {
    let (mut y, mut v) = (0.0, 0.0);
    for (l, a) in d.links.iter().zip(q) {
        v += l.mass_kg * d.gravity_mps2 * (y + l.com_m * a.sin());
        y += l.length_m * a.sin();
    }
    v + load_kg * d.gravity_mps2 * y
}

#[test]
fn a_distal_load_loads_the_last_link_at_its_end() {
    let mut d = LimbDescription::leg();
    d.distal_load = Some(DistalLoad { name: "foot".into(), mass_kg: 1.2 });
    // A tapered shank: the contact's radius is where the pad sits.
    d.links[1].radius_m = [0.05, 0.03];
    let model = d.model().unwrap();
    let p = d.params().unwrap();
    let expected_r = 0.05 + (0.03 - 0.05) * d.contacts[1].distance_m / d.links[1].length_m;
    assert_abs_diff_eq!(p.links[1].radius_m, expected_r, epsilon = 1e-15);
    for q in [[0.2, -0.1], [0.9, 0.4], [-0.3, 1.2]] {
        let g = model.gravity(&Vector::from_row_slice(&q)).unwrap();
        for j in 0..2 {
            let h = 1e-6;
            let (mut a, mut b) = (q, q);
            a[j] += h;
            b[j] -= h;
            let fd = (potential(&d, 1.2, &a) - potential(&d, 1.2, &b)) / (2.0 * h);
            assert!((g[j] - fd).abs() < 1e-6 * (1.0 + fd.abs()), "q {q:?} joint {j}: {} vs {fd}", g[j]);
        }
    }
}
