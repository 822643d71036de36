//! Every default chosen by measuring outcomes is what its tuning code
//! printed: the "Chosen" tables of docs/controller_tuning.md
//! (`cargo run --release --example tune_controller`) and
//! docs/safety_tuning.md (`cargo run --release --example tune_safety`) give
//! each constant's value by its rule, and the code must hold that value.
//! Re-tune, and this fails until the default follows.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use std::collections::HashMap;

/// The rows of a document's "## Chosen" table: constant name -> the rule's
/// value.
fn chosen(doc: &str) -> HashMap<String, f64> {
    let text = std::fs::read_to_string(format!("{}/docs/{doc}", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let section = text.split("## Chosen").nth(1).unwrap_or_else(|| panic!("{doc} has no Chosen section"));
    section
        .lines()
        .filter(|l| l.starts_with("| `"))
        .map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            let value = cells[2].parse::<f64>().unwrap_or_else(|_| panic!("{doc}: {l}"));
            (cells[1].trim_matches('`').to_string(), value)
        })
        .collect()
}

fn check(doc: &str, defaults: &[(&str, f64)]) {
    let rows = chosen(doc);
    for (name, default) in defaults {
        let rule = rows.get(*name).unwrap_or_else(|| panic!("{doc} does not give {name}"));
        assert_eq!(rule, default, "{doc}: the rule gives {name} = {rule}, the code has {default}");
    }
    assert_eq!(rows.len(), defaults.len(), "{doc} chooses constants this test does not know: {rows:?}");
}

#[test]
fn the_controllers_tuned_defaults_are_what_tune_controller_chose() {
    let leg3 = limb::sim::LimbPreset::Leg3.description().unwrap().min_normal_force_n.unwrap();
    check(
        "controller_tuning.md",
        &[
            ("RECOMMENDED_MIN_STABILITY_NM_PER_RAD", limb::mpc::RECOMMENDED_MIN_STABILITY_NM_PER_RAD),
            ("RECOMMENDED_FRICTION_RESERVE", limb::mpc::RECOMMENDED_FRICTION_RESERVE),
            ("ARM_MIN_STABILITY_NM_PER_RAD", limb::sim::limb::ARM_MIN_STABILITY_NM_PER_RAD),
            ("LEG3_MIN_STABILITY_NM_PER_RAD", limb::sim::limb::LEG3_MIN_STABILITY_NM_PER_RAD),
            ("ARM_MIN_NORMAL_FORCE_N", limb::model::description::ARM_MIN_NORMAL_FORCE_N),
            ("leg3 min_normal_force_n", leg3),
        ],
    );
}

#[test]
fn the_supervisors_measured_defaults_are_what_tune_safety_chose() {
    check(
        "safety_tuning.md",
        &[
            ("DEFAULT_MISMATCH_RAD", limb::mpc::safety::DEFAULT_MISMATCH_RAD),
            ("DEFAULT_STALL_S", limb::mpc::safety::DEFAULT_STALL_S),
            ("DEFAULT_SLIP_M", limb::mpc::safety::DEFAULT_SLIP_M),
        ],
    );
}
