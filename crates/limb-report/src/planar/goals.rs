//! The Fig. 4 goal study for each preset, against what the paper's text
//! says, with its plots, and the goal study at each platform height.

use std::path::Path;

use minijinja::context;

use limb_mpc::Preset;
use limb_sim::WorldConfig;
use limb_sim::paper;
use limb_sim::study::TrialRecord;

use super::plot::plot_fig4;
use super::records::{of, ok};
use crate::ReportError;
use crate::templates::render;

type Res<T> = Result<T, ReportError>;

/// Thigh goals of a set of records, ascending, distinct.
fn thighs(rs: &[&TrialRecord]) -> Vec<f64> {
    let mut t: Vec<f64> = rs.iter().map(|r| r.trial.config.goal_rad[0]).collect();
    t.sort_by(f64::total_cmp);
    t.dedup();
    t
}

/// The Fig. 4 plot of a preset, in docs/ (the recommended one keeps the
/// file name it had before there were presets).
fn fig4_file(p: Preset) -> &'static str {
    match p {
        Preset::Recommended => "fig4_goals.png",
        Preset::Paper => "fig4_goals_paper.png",
    }
}

/// The goal study for each preset, against what the paper's text says,
/// its plots drawn into `docs` (nothing without goal records).
pub(super) fn goal_study(records: &[TrialRecord], ps: &[Preset], docs: &Path) -> Res<String> {
    let with: Vec<Preset> = ps.iter().copied().filter(|p| !of(records, "goals", *p).is_empty()).collect();
    let Some(first) = with.first() else { return Ok(String::new()) };
    let rs = of(records, "goals", *first);
    let t = thighs(&rs);
    let grid = context! {
        goals => rs.len(),
        thighs => format!("{t:?}"),
        shanks => rs.len() / t.len().max(1),
        platform => WorldConfig::default().leg_platform_top_m.to_string(),
    };
    let mut presets = Vec::new();
    for p in &with {
        let rs = of(records, "goals", *p);
        let per: Vec<String> = thighs(&rs)
            .into_iter()
            .filter_map(|t| {
                let at: Vec<&&TrialRecord> = rs.iter().filter(|r| r.trial.config.goal_rad[0] == t).collect();
                let failed = at.iter().filter(|r| !ok(r)).count();
                (failed > 0).then(|| format!("{t}: {failed} of {}", at.len()))
            })
            .collect();
        let title = format!("Goal study, preset {}", p.name());
        plot_fig4(&rs, &docs.join(fig4_file(*p)), &title)?;
        presets.push(context! {
            preset => p.name(),
            succeeded => format!("{}/{}", rs.iter().filter(|r| ok(r)).count(), rs.len()),
            failures => if per.is_empty() { "none".to_string() } else { per.join("; ") },
            plot => fig4_file(*p),
        });
    }
    render(
        "planar/goals.md",
        context! {
            grid => grid,
            paper_goals => paper::FIG4_GOALS,
            quote => paper::FIG4_PLATFORM_FAILED_QUOTE,
            failures_at => paper::FIG4_FAILURES_AT_0314,
            failed_thigh => paper::FIG4_THREE_FAILED_THIGH_RAD.to_string(),
            presets => presets,
        },
    )
}

/// The goal study at each platform height (nothing without its records).
pub(super) fn platform(records: &[TrialRecord], ps: &[Preset]) -> Res<String> {
    let any = ps.iter().any(|p| !of(records, "platform", *p).is_empty());
    if !any {
        return Ok(String::new());
    }
    let mut tops: Vec<f64> = ps
        .iter()
        .flat_map(|p| of(records, "platform", *p))
        .map(|r| r.trial.config.world.leg_platform_top_m)
        .collect();
    tops.sort_by(f64::total_cmp);
    tops.dedup();
    let heights: Vec<_> = tops
        .into_iter()
        .map(|h| {
            let cells: Vec<_> = ps
                .iter()
                .map(|p| {
                    let rs: Vec<&TrialRecord> = of(records, "platform", *p)
                        .into_iter()
                        .filter(|r| r.trial.config.world.leg_platform_top_m == h)
                        .collect();
                    let failed_at =
                        |t: f64| rs.iter().filter(|r| r.trial.config.goal_rad[0] == t && !ok(r)).count();
                    context! {
                        succeeded => format!("{}/{}", rs.iter().filter(|r| ok(r)).count(), rs.len()),
                        at_platform_thigh => failed_at(paper::FIG4_PLATFORM_FAILED_THIGH_RAD),
                        at_failed_thigh => failed_at(paper::FIG4_THREE_FAILED_THIGH_RAD),
                    }
                })
                .collect();
            context! { top => h.to_string(), cells => cells }
        })
        .collect();
    render(
        "planar/platform.md",
        context! {
            presets => ps.iter().map(|p| p.name()).collect::<Vec<_>>(),
            platform_thigh => paper::FIG4_PLATFORM_FAILED_THIGH_RAD.to_string(),
            failed_thigh => paper::FIG4_THREE_FAILED_THIGH_RAD.to_string(),
            failures_at => paper::FIG4_FAILURES_AT_0314,
            heights => heights,
        },
    )
}
