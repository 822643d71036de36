//! The Fig. 4 goal study for each preset, against what the paper's text
//! says, with its plots, and the goal study at each platform height.

use std::fmt::Write as _;
use std::path::Path;

use limb_mpc::Preset;
use limb_sim::WorldConfig;
use limb_sim::paper;
use limb_sim::study::TrialRecord;

use super::plot::plot_fig4;
use super::records::{of, ok};
use crate::ReportError;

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

/// The goal study for each preset, against what the paper's text says.
pub(super) fn goal_study(records: &[TrialRecord], ps: &[Preset], md: &mut String, docs: &Path) -> Res<()> {
    let any = ps.iter().any(|p| !of(records, "goals", *p).is_empty());
    if !any {
        return Ok(());
    }
    md.push_str("\n## Fig. 4: goal study (Section V-A)\n\n");
    if let Some(p) = ps.iter().find(|p| !of(records, "goals", **p).is_empty()) {
        let rs = of(records, "goals", *p);
        let t = thighs(&rs);
        writeln!(
            md,
            "**The goal grid is a reconstruction.** The paper's text does not list its {} goals (Fig. 4 shows \
             them); `examples/studies/goals.toml` says how this grid was chosen: {} goals, thigh goals {:?} rad, \
             {} shank goals per thigh goal, none hyperextending the knee, Goals 1 and 2 among them. The height of \
             the platform under the leg (which the paper does not give; {} m here) decides which low-thigh goals \
             can be reached: see \"Platform height\" below.\n",
            paper::FIG4_GOALS,
            rs.len(),
            t,
            rs.len() / t.len().max(1),
            WorldConfig::default().leg_platform_top_m
        )?;
    }
    writeln!(
        md,
        "*paper*: \"{}\" And {} failures at thigh {} rad, also because of the platform. How many goals at each \
         thigh angle failed, and its count of successes, are in Fig. 4 only, so none is compared here.\n",
        paper::FIG4_PLATFORM_FAILED_QUOTE,
        paper::FIG4_FAILURES_AT_0314,
        paper::FIG4_THREE_FAILED_THIGH_RAD
    )?;
    md.push_str("| preset | succeeded | failures by thigh goal (rad) |\n| --- | --- | --- |\n");
    for p in ps {
        let rs = of(records, "goals", *p);
        if rs.is_empty() {
            continue;
        }
        let per: Vec<String> = thighs(&rs)
            .into_iter()
            .filter_map(|t| {
                let at: Vec<&&TrialRecord> = rs.iter().filter(|r| r.trial.config.goal_rad[0] == t).collect();
                let failed = at.iter().filter(|r| !ok(r)).count();
                (failed > 0).then(|| format!("{t}: {failed} of {}", at.len()))
            })
            .collect();
        writeln!(
            md,
            "| `{}` | {}/{} | {} |",
            p.name(),
            rs.iter().filter(|r| ok(r)).count(),
            rs.len(),
            if per.is_empty() { "none".to_string() } else { per.join("; ") }
        )?;
        let title = format!("Goal study, preset {}", p.name());
        plot_fig4(&rs, &docs.join(fig4_file(*p)), &title)?;
    }
    md.push('\n');
    for p in ps {
        if !of(records, "goals", *p).is_empty() {
            writeln!(md, "![goal study, {}]({})\n", p.name(), fig4_file(*p))?;
        }
    }
    Ok(())
}

/// The goal study at each platform height.
pub(super) fn platform(records: &[TrialRecord], ps: &[Preset], md: &mut String) -> Res<()> {
    let any = ps.iter().any(|p| !of(records, "platform", *p).is_empty());
    if !any {
        return Ok(());
    }
    md.push_str("## Platform height: how many goals each allows\n\n");
    md.push_str(
        "The goal study's goals (`examples/studies/platform.toml`) with the top of the platform under the leg at \
         each height (world y; the hip at 0). The paper gives no height.\n\n",
    );
    let mut heights: Vec<f64> = ps
        .iter()
        .flat_map(|p| of(records, "platform", *p))
        .map(|r| r.trial.config.world.leg_platform_top_m)
        .collect();
    heights.sort_by(f64::total_cmp);
    heights.dedup();
    md.push_str("| platform top (m) |");
    for p in ps {
        write!(
            md,
            " `{}` succeeded | failures at thigh {} rad | at {} rad |",
            p.name(),
            paper::FIG4_PLATFORM_FAILED_THIGH_RAD,
            paper::FIG4_THREE_FAILED_THIGH_RAD
        )?;
    }
    md.push_str("\n| --- |");
    for _ in ps {
        md.push_str(" --- | --- | --- |");
    }
    md.push('\n');
    for h in heights {
        write!(md, "| {h} |")?;
        for p in ps {
            let rs: Vec<&TrialRecord> = of(records, "platform", *p)
                .into_iter()
                .filter(|r| r.trial.config.world.leg_platform_top_m == h)
                .collect();
            let failed_at = |t: f64| rs.iter().filter(|r| r.trial.config.goal_rad[0] == t && !ok(r)).count();
            write!(
                md,
                " {}/{} | {} | {} |",
                rs.iter().filter(|r| ok(r)).count(),
                rs.len(),
                failed_at(paper::FIG4_PLATFORM_FAILED_THIGH_RAD),
                failed_at(paper::FIG4_THREE_FAILED_THIGH_RAD)
            )?;
        }
        md.push('\n');
    }
    writeln!(
        md,
        "\n*paper*: at thigh {} rad \"the controller failed to complete the task\" (the platform), and {} failures at {} rad.\n",
        paper::FIG4_PLATFORM_FAILED_THIGH_RAD,
        paper::FIG4_FAILURES_AT_0314,
        paper::FIG4_THREE_FAILED_THIGH_RAD
    )?;
    Ok(())
}
