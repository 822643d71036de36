//! The 3D constants chosen by a rule on the tuning set are the ones their
//! rules chose: the tuning page (docs/tuning_3d.md, written from the
//! tuning runs' records by `study3d --tuning`) says which candidate each
//! rule took and that it is the constant (the controller's friction
//! coefficient `CONTROLLER_MU`, the angle observer's gain
//! `ANGLE_FILTER_GAIN`, the friction recovery `FRICTION_RECOVERY`); a change of a constant without the runs again
//! fails here.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use limb_sim3d::friction::MU_CANDIDATES;
use limb_sim3d::recovery::RECOVERY_CANDIDATES;
use limb_sim3d::spec::{ANGLE_FILTER_GAIN, FRICTION_RECOVERY};
use limb_sim3d::trial::CONTROLLER_MU;
use limb_sim3d::tuning::ANGLE_FILTER_CANDIDATES;

fn page() -> String {
    let page = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/tuning_3d.md");
    std::fs::read_to_string(&page).unwrap()
}

#[test]
fn the_controllers_mu_is_the_rules_choice_on_the_tuning_page() {
    let text = page();
    let said = format!(
        "The rule chooses mu = {CONTROLLER_MU}, the controller's (`CONTROLLER_MU` = {CONTROLLER_MU})."
    );
    assert!(text.contains(&said), "docs/tuning_3d.md does not say {said:?}: run study3d --tuning again");
    assert!(MU_CANDIDATES.contains(&CONTROLLER_MU));
    // Every candidate has its row.
    for mu in MU_CANDIDATES {
        assert!(text.contains(&format!("\n| Rapier 3D | {mu} | ")), "no row for mu {mu}");
    }
}

#[test]
fn the_angle_observers_gain_is_the_rules_choice_on_the_tuning_page() {
    let text = page();
    let name = ANGLE_FILTER_GAIN.map_or("off".to_string(), |g| g.to_string());
    let said = format!(
        "The rule chooses the gain {name}, the realistic-sensing trials' (`ANGLE_FILTER_GAIN` = {name})."
    );
    assert!(text.contains(&said), "docs/tuning_3d.md does not say {said:?}: run study3d --tuning again");
    assert!(ANGLE_FILTER_CANDIDATES.contains(&ANGLE_FILTER_GAIN));
    for g in ANGLE_FILTER_CANDIDATES {
        let g = g.map_or("off".to_string(), |g| g.to_string());
        assert!(text.contains(&format!("\n| Rapier 3D | {g} | ")), "no row for the gain {g}");
    }
}

#[test]
fn the_friction_recovery_is_the_rules_choice_on_the_tuning_page() {
    let text = page();
    let said = format!(
        "The rule chooses r = {FRICTION_RECOVERY}, the controller's (`FRICTION_RECOVERY` = {FRICTION_RECOVERY})."
    );
    assert!(text.contains(&said), "docs/tuning_3d.md does not say {said:?}: run study3d --tuning again");
    assert!(RECOVERY_CANDIDATES.contains(&FRICTION_RECOVERY));
    for r in RECOVERY_CANDIDATES {
        assert!(text.contains(&format!("\n| Rapier 3D | {r} | ")), "no row for the recovery {r}");
    }
}
