//! The 3D controller's friction coefficient is the one its rule chose: the
//! tuning page (docs/tuning_3d.md, written from the sweep's records by
//! `study3d --tuning`) says which candidate the rule took and that it is
//! `CONTROLLER_MU`; a change of the constant without the sweep run again
//! fails here.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use limb_sim3d::friction::MU_CANDIDATES;
use limb_sim3d::trial::CONTROLLER_MU;

#[test]
fn the_controllers_mu_is_the_rules_choice_on_the_tuning_page() {
    let page = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/tuning_3d.md");
    let text = std::fs::read_to_string(&page).unwrap();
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
