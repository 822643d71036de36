//! What the run printed: per study and preset, how many succeeded.

use limb::report::planar::records::{of, ok, presets};
use limb::report::planar::{LIMB_STUDIES, POPULATION_STUDIES};
use limb::sim::study::TrialRecord;
use limb_cli::say;

/// Per study and preset: how many succeeded.
pub fn print_summary(records: &[TrialRecord]) {
    for preset in presets(records) {
        let limbs = LIMB_STUDIES.iter().flat_map(|(_, s)| s.iter().copied());
        for study in ["goals", "robustness", "robustness30", "faults", "platform"]
            .into_iter()
            .chain(POPULATION_STUDIES)
            .chain(limbs)
        {
            let rs = of(records, study, preset);
            if !rs.is_empty() {
                let what = if study == "faults" {
                    "reached their goal (the fault criteria: docs/results.md, \"Faults\")"
                } else {
                    "succeeded"
                };
                say!(
                    "{} {study}: {}/{} {what}",
                    preset.name(),
                    rs.iter().filter(|r| ok(r)).count(),
                    rs.len()
                );
            }
        }
    }
}
