//! The 3D studies' section of the project's results page
//! (docs/results.md): their headline counted from the records
//! ([`Headline`]), written by the planar report when it writes the page
//! and refreshed in place by the 3D study when its records change
//! ([`refresh_section`]), so the page's two writers share one text.

use std::fmt::Write as _;
use std::path::Path;

use crate::error::Sim3dError;
use crate::study::{Headline, SpatialRecord};
use crate::twins::SensingCounts;

/// The file, beside the Rapier world's records, of the same studies run in
/// MuJoCo (`examples/python/study3d_mujoco.py` writes it).
pub const MUJOCO_RECORDS: &str = "mujoco-records.jsonl";

/// The marker before the section on the results page.
pub const SECTION_BEGIN: &str = "<!-- study3d:begin -->";
/// The marker after it.
pub const SECTION_END: &str = "<!-- study3d:end -->";

/// The section, between its markers, for `records` read from
/// `records_path` (named in its text), and the same studies run in another
/// world (`other`: its records and their path, e.g. MuJoCo's) when given.
pub fn section(
    records: &[SpatialRecord],
    records_path: &Path,
    other: Option<(&[SpatialRecord], &Path)>,
) -> String {
    let h = Headline::of(records);
    let mut md = format!("{SECTION_BEGIN}\n## Three dimensions: the spatial leg in the 3D world\n\n");
    // Writing to a String cannot fail.
    let _ = writeln!(
        md,
        "The paper's formulation in 3D (Eq. 11 and 12 on the sphere and the exact cones; `limb_mpc::spatial`) \
         on the spatial leg (hip flexion, abduction and rotation, the knee) in the Rapier 3D world \
         (`crates/limb-sim3d`), each pad a two-point patch, supervised by `SpatialSupervisor` (the 3D checks of `SpatialMonitor`, \
         the stall and time-out rules, the solver's failures; a hold, then the retreat along the commanded path). Counted \
         from the {} records in `{}`, of build `{}` (`cargo run --release --example study3d -- --doc docs/results_3d.md`); \
         every trial, the setting and the criteria are on docs/results_3d.md.\n",
        records.len(),
        records_path.display(),
        crate::records::FINGERPRINT
    );
    md.push_str("| study | trials | succeeded | trials with harm |\n| --- | --- | --- | --- |\n");
    let _ = writeln!(
        md,
        "| goal grid (flexion x abduction x knee) | {} ({} holdable by the true leg, {} refused) | {}/{} of holdable ({}) | - |",
        h.goals,
        h.holdable,
        h.refused,
        h.succeeded_of_holdable,
        h.holdable,
        Headline::percent(h.succeeded_of_holdable, h.holdable)
    );
    let _ = writeln!(
        md,
        "| Table I's design (2 goals x 3 stiffnesses x mass -15/0/+15%) | {} | {}/{} ({}) | - |",
        h.table_trials,
        h.table_succeeded,
        h.table_trials,
        Headline::percent(h.table_succeeded, h.table_trials)
    );
    let _ = writeln!(md, "| both | {} | | {} |\n", h.trials, h.harmed);
    let c = SensingCounts::of(records);
    if c.trials > 0 {
        let _ = writeln!(
            md,
            "With the population study's realistic sensing (`limb_sim::SensorErrors::realistic`: noise, biases, a tick's latency; the supervisor told the sensors' spread, its angle observer on), the same {} trials: {} succeeded (with the world's readings as they are, {}); {} stopped where the same trial succeeds without the sensors' errors; trials with harm {}.\n",
            c.trials, c.succeeded, c.twins_succeeded, c.stopped_where_twin_succeeded, c.harmed
        );
    }
    if let Some((o, path)) = other {
        let m = Headline::of(o);
        let _ = writeln!(
            md,
            "The same trials in MuJoCo (`limb_mpc.mujoco_world3d`; {} records in `{}`, `python examples/python/study3d_mujoco.py`): goal grid {} of holdable, Table I's design {}, trials with harm {} of {}; docs/results_3d.md sets the two worlds side by side.\n",
            m.trials,
            path.display(),
            m.grid_cell(),
            m.table_cell(),
            m.harmed,
            m.trials
        );
    }
    md.push_str("![3D goal grid](fig_3d_goals.png)\n");
    md.push_str(SECTION_END);
    md.push('\n');
    md
}

/// Replace the section between its markers in the page at `page` with
/// [`section`] of `records` (and `other`'s); false (the page untouched) when the page has
/// no markers, an error when it cannot be read or written.
pub fn refresh_section(
    page: &Path,
    records: &[SpatialRecord],
    records_path: &Path,
    other: Option<(&[SpatialRecord], &Path)>,
) -> Result<bool, Sim3dError> {
    let io = |e: std::io::Error| Sim3dError::Simulation(format!("{}: {e}", page.display()));
    let text = std::fs::read_to_string(page).map_err(io)?;
    let (Some(a), Some(b)) = (text.find(SECTION_BEGIN), text.find(SECTION_END)) else {
        return Ok(false);
    };
    if b < a {
        return Ok(false);
    }
    let mut end = b + SECTION_END.len();
    if text[end..].starts_with('\n') {
        end += 1;
    }
    let out = format!("{}{}{}", &text[..a], section(records, records_path, other), &text[end..]);
    std::fs::write(page, out).map_err(io)?;
    Ok(true)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_section_is_replaced_between_its_markers_and_nothing_else() {
        let dir = std::env::temp_dir().join(format!("limb-sim3d-report-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let page = dir.join("results.md");
        std::fs::write(
            &page,
            format!("# Page\n\nbefore\n{SECTION_BEGIN}\nOLD-SECTION\n{SECTION_END}\nafter\n"),
        )
        .unwrap();
        assert!(refresh_section(&page, &[], Path::new("r.jsonl"), None).unwrap());
        let text = std::fs::read_to_string(&page).unwrap();
        assert!(text.starts_with("# Page\n\nbefore\n<!-- study3d:begin -->\n## Three dimensions"), "{text}");
        assert!(text.ends_with("<!-- study3d:end -->\nafter\n"), "{text}");
        assert!(!text.contains("OLD-SECTION") && text.contains("the 0 records in `r.jsonl`"), "{text}");
        // Refreshing again changes nothing.
        assert!(refresh_section(&page, &[], Path::new("r.jsonl"), None).unwrap());
        assert_eq!(std::fs::read_to_string(&page).unwrap(), text);
        std::fs::write(&page, "no markers\n").unwrap();
        assert!(!refresh_section(&page, &[], Path::new("r.jsonl"), None).unwrap());
        assert_eq!(std::fs::read_to_string(&page).unwrap(), "no markers\n");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
