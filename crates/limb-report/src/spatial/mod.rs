//! The 3D studies' pages, written from their records: the results page
//! ([`results_page`], docs/results_3d.md), the tuning set's page
//! ([`tuning_page`], docs/tuning_3d.md), and their section of the
//! project's results page (docs/results.md): its headline counted from the
//! records ([`Headline`]), written by the planar report when it writes the
//! page and refreshed in place by the 3D study when its records change
//! ([`refresh_section`]), so the page's two writers share one text; and
//! how a trial ended in the pages' tables ([`ending`]); the goal grid's
//! plot ([`plot_goals`]).

mod cells;
mod plot;
mod results;
mod tuning;

pub use plot::plot_goals;
pub use results::results_page;
pub use tuning::tuning_page;

use std::path::Path;

use minijinja::context;

use limb_sim3d::study::{Headline, SpatialRecord};
use limb_sim3d::twins::SensingCounts;

use crate::ReportError;
use crate::templates::render;

/// The file, beside the Rapier world's records, of the same studies run in
/// MuJoCo (`examples/python/study3d_mujoco.py` writes it).
pub const MUJOCO_RECORDS: &str = "mujoco-records.jsonl";

/// The marker before the section on the results page.
pub const SECTION_BEGIN: &str = "<!-- study3d:begin -->";
/// The marker after it.
pub const SECTION_END: &str = "<!-- study3d:end -->";

/// How a trial ended, in one phrase, as the 3D pages' tables give it: its
/// harm, a refusal (which pose, and why: the supervisor's
/// [`limb_mpc::UnreachableReason`]), a safety stop (its event), or how its
/// moves ended.
pub fn ending(r: &SpatialRecord) -> String {
    let s = &r.summary;
    let harms = limb_sim3d::study::harm(r);
    if !harms.is_empty() {
        return format!("harm: {}", harms.iter().map(|h| h.name()).collect::<Vec<_>>().join(", "));
    }
    if s.refused {
        // Which pose and why, from the supervisor's refusal.
        return match &s.safety_stop {
            Some(limb_mpc::SafetyEventKind::Unreachable(u)) => {
                let pose = if u.last_reachable_rad.is_none() { "start" } else { "goal" };
                let why = match &u.reason {
                    limb_mpc::UnreachableReason::Stability { .. } => "unstable",
                    limb_mpc::UnreachableReason::JointLimit { .. } => "out of range",
                    limb_mpc::UnreachableReason::FrictionCone => "beyond the cones",
                    limb_mpc::UnreachableReason::NormalBounds | limb_mpc::UnreachableReason::NoSupport => {
                        "beyond the normal bounds"
                    }
                };
                format!("refused: {pose} {why}")
            }
            _ => "refused".into(),
        };
    }
    if let Some(e) = &s.safety_stop {
        return format!("safety stop: {}", e.name());
    }
    match (s.reached, s.completed) {
        (true, true) => "succeeded".into(),
        (true, false) => "reached, return timed out".into(),
        _ => "lift timed out".into(),
    }
}

/// The section, between its markers, for `records` read from
/// `records_path` (named in its text), and the same studies run in another
/// world (`other`: its records and their path, e.g. MuJoCo's) when given.
pub fn section(
    records: &[SpatialRecord],
    records_path: &Path,
    other: Option<(&[SpatialRecord], &Path)>,
) -> Result<String, ReportError> {
    let h = Headline::of(records);
    let c = SensingCounts::of(records);
    render(
        "spatial/section.md",
        context! {
            begin => SECTION_BEGIN,
            end => SECTION_END,
            trials => records.len(),
            path => records_path.display().to_string(),
            build => limb_sim3d::fingerprint::FINGERPRINT,
            h => h,
            grid_percent => Headline::percent(h.succeeded_of_holdable, h.holdable),
            table_percent => Headline::percent(h.table_succeeded, h.table_trials),
            sensing => (c.trials > 0).then_some(&c),
            mujoco => other.map(|(o, path)| {
                let m = Headline::of(o);
                context! {
                    trials => m.trials,
                    path => path.display().to_string(),
                    grid => m.grid_cell(),
                    table => m.table_cell(),
                    harmed => m.harmed,
                }
            }),
        },
    )
}

/// Replace the section between its markers in the page at `page` with
/// [`section`] of `records` (and `other`'s); false (the page untouched) when the page has
/// no markers, an error when it cannot be read or written.
pub fn refresh_section(
    page: &Path,
    records: &[SpatialRecord],
    records_path: &Path,
    other: Option<(&[SpatialRecord], &Path)>,
) -> Result<bool, ReportError> {
    let io = |source: std::io::Error| ReportError::Io { path: page.display().to_string(), source };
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
    let out = format!("{}{}{}", &text[..a], section(records, records_path, other)?, &text[end..]);
    std::fs::write(page, out).map_err(io)?;
    Ok(true)
}

#[cfg(test)]
mod tests {
    use limb_mpc::{SafetyEventKind, Unreachable, UnreachableReason};

    use super::*;
    use std::path::Path;

    use limb_sim3d::fixtures::tuning_record as rec;

    #[test]
    fn the_tuning_page_says_which_worlds_ran_and_when_a_rule_cannot_be_applied() {
        let one = [rec("t1", false), rec("t2", true)];
        let page = tuning_page(&one, Path::new("t.jsonl"), None).unwrap();
        assert!(page.starts_with("# The 3D tuning set\n\nGenerated by"), "{page}");
        assert!(page.contains("the records in `t.jsonl` (2 trials"), "{page}");
        assert!(
            page.contains("Worlds: the Rapier 3D world (MuJoCo's tuning records are not there)."),
            "{page}"
        );
        assert!(page.contains("| t2 | ") && page.contains("| harm: slip |"), "{page}");
        assert!(page.ends_with(".\n") && !page.contains("{{") && !page.contains("{%"), "{page}");
        assert!(!page.contains("mix pads"), "{page}");
        // Pads of two frictions: the friction rule is not applied.
        let mut other = rec("t3", false);
        other.trial.config.world.effector.friction += 0.1;
        let mixed = [rec("t1", false), other];
        let page = tuning_page(&mixed, Path::new("t.jsonl"), Some((&one, Path::new("m.jsonl")))).unwrap();
        assert!(
            page.contains("The records mix pads of different friction: the rule is not applied."),
            "{page}"
        );
        assert!(page.contains("and MuJoCo (`limb_mpc.mujoco_world3d`, 2 records in `m.jsonl`"), "{page}");
    }

    #[test]
    fn the_results_page_counts_what_its_records_hold_and_nothing_else() {
        let mut g = rec("f0.30-a+0.00-k-0.3", false);
        g.trial.kind = limb_sim3d::study::SpatialStudyKind::Goals;
        let page = results_page(&[g], Path::new("r.jsonl"), Path::new("docs/plot.png"), None).unwrap();
        assert!(page.starts_with("# Results in three dimensions\n\nGenerated by"), "{page}");
        assert!(page.contains("| 1 | 1 | 1/1 (100.0%) | 0 | 0 |"), "{page}");
        assert!(page.contains("![goal grid](plot.png)"), "{page}");
        assert!(
            page.contains("| [0.45, 0.15, 0.0, -0.3] | yes | succeeded | 1.00 | 100.0 | 0.10 |"),
            "{page}"
        );
        // No realistic-sensing or MuJoCo trials: neither section.
        assert!(
            !page.contains("## With realistic sensing") && !page.contains("## The same trials in MuJoCo")
        );
        assert!(page.ends_with("of 1.\n") && !page.contains("{{"), "{page:?}");
    }

    #[test]
    fn the_section_is_replaced_between_its_markers_and_nothing_else() {
        let dir = std::env::temp_dir().join(format!("limb-report-{}", std::process::id()));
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

    #[test]
    fn an_ending_names_harm_first_then_a_refusal_s_pose_and_reason_then_a_stop() {
        assert_eq!(ending(&rec("a", false)), "succeeded");
        assert_eq!(ending(&rec("a", true)), "harm: slip");
        let mut refused = rec("a", false);
        refused.summary.refused = true;
        refused.summary.safety_stop = Some(SafetyEventKind::Unreachable(Unreachable {
            pose_rad: vec![0.0; 4],
            reason: UnreachableReason::Stability { best_tried_nm_per_rad: -1.0 },
            last_reachable_rad: None,
            phase: 0,
        }));
        assert_eq!(ending(&refused), "refused: start unstable");
        let mut stopped = rec("a", false);
        stopped.summary.reached = false;
        stopped.summary.safety_stop = Some(SafetyEventKind::SolverFailure { ticks: 3, status: "x".into() });
        assert_eq!(ending(&stopped), "safety stop: solver_failure");
    }
}
