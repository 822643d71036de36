//! A controller step at the nominal start state, kept as a JSON fixture so
//! that the Python bindings can be checked against the Rust controller
//! (`crates/limb-py/tests/test_limb_mpc.py::test_step_equals_rust`).
//! Regenerate with `LIMB_UPDATE_FIXTURES=1 cargo test -p limb-mpc --test fixture`.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use limb_model::{LimbModel, Stiffness, Vector};
use limb_mpc::{Controller, MpcParams, MpcState};

#[test]
fn step_fixture_matches() {
    let model = LimbModel::leg();
    let k = Stiffness::isotropic(2, 1000.0).unwrap();
    let q = Vector::from_vec(vec![0.2, -0.1]);
    let state = MpcState::at_rest(&model, &k, &q).unwrap();
    let dq = Vector::from_vec(vec![0.05, 0.05]);
    let r = Controller::new(model, k, MpcParams::default()).unwrap().step(&state, &dq).unwrap();
    let v = |x: &Vector| x.iter().copied().collect::<Vec<f64>>();
    let json = serde_json::json!({
        "q": v(&state.q), "x": v(&state.x), "f": v(&state.f), "x_eq": v(&state.x_eq), "dq_des": v(&dq),
        "dx_eq": v(&r.dx_eq), "predicted_q": v(&r.predicted_q), "iterations": r.iterations,
    });
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/step_start.json");
    if std::env::var("LIMB_UPDATE_FIXTURES").is_ok() {
        std::fs::write(&path, serde_json::to_string_pretty(&json).unwrap()).unwrap();
    }
    let stored: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    for key in ["q", "x", "f", "x_eq", "dq_des", "dx_eq", "predicted_q"] {
        let a: Vec<f64> = serde_json::from_value(json[key].clone()).unwrap();
        let b: Vec<f64> = serde_json::from_value(stored[key].clone()).unwrap();
        for (x, y) in a.iter().zip(&b) {
            // Tolerance for other CPUs' floating point (FMA); on one machine
            // the step is bit-identical.
            assert!((x - y).abs() <= 1e-9 * (1.0 + y.abs()), "{key}: {a:?} vs stored {b:?}");
        }
    }
}
