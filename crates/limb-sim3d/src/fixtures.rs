//! Records made up for tests, here and in the crates that read 3D records
//! (limb-report's pages): compiled for this crate's tests and with the
//! `test-support` feature, never into a study.

use crate::spec::SpatialTrialConfig;
use crate::study::{SpatialRecord, SpatialStudyKind, SpatialStudyTrial};
use crate::summary::SpatialTrialSummary;

/// A tuning trial's record named `name` (the default configuration, the
/// goal holdable), its lift reached and completed in 1 s each at 100 N,
/// harmed (2 cm of slip) or not (1 mm).
pub fn tuning_record(name: &str, harmed: bool) -> SpatialRecord {
    let summary = SpatialTrialSummary {
        reached: true,
        completed: true,
        lift_s: Some(1.0),
        return_s: Some(1.0),
        max_normal_force_n: 100.0,
        max_slip_m: if harmed { 0.02 } else { 0.001 },
        ..SpatialTrialSummary::default()
    };
    let trial = SpatialStudyTrial {
        name: name.into(),
        kind: SpatialStudyKind::Tuning,
        mass_error: 0.0,
        config: SpatialTrialConfig::default(),
    };
    SpatialRecord { trial, summary, holdable: true, world: None, build: String::new() }
}
