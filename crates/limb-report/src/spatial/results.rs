//! The 3D results page (docs/results_3d.md): the goal grid, Table I's
//! design, the exact cones against the paper's pyramid, the same trials
//! with realistic sensing and in MuJoCo, every number counted from the
//! records, the prose in `templates/spatial/`.

use minijinja::context;

use super::cells::{gain_name, listed, measured, table_goals};
use super::ending;
use crate::ReportError;
use crate::templates::render;
use limb_sim3d::study::{self, Headline, SpatialRecord, SpatialStudyKind, harm};
use limb_sim3d::twins::{self, SensingCounts};

/// The 3D results page (docs/results_3d.md) of the reported studies' `records`,
/// read from `path` (named in its text), with the goal grid's plot at `plot`
/// (its file name linked) and the same studies in another world (`mujoco`:
/// its records and their path) when given.
pub fn results_page(
    records: &[SpatialRecord],
    path: &std::path::Path,
    plot: &std::path::Path,
    mujoco: Option<(&[SpatialRecord], &std::path::Path)>,
) -> Result<String, ReportError> {
    let of = |kind| records.iter().filter(move |r| r.trial.kind == kind);
    let goals: Vec<_> = of(SpatialStudyKind::Goals).collect();
    let table: Vec<_> = of(SpatialStudyKind::Robustness).collect();
    let h = Headline::of(records);
    let defaults = limb_sim3d::SpatialTrialConfig::default();
    let opt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.2}"));
    let yes = |b: bool| if b { "yes" } else { "no" };
    let grid: Vec<_> = goals
        .iter()
        .map(|r| {
            context! {
                goal => format!("{:?}", r.trial.config.q_goal_rad),
                holdable => yes(r.holdable),
                ending => ending(r),
                lift => opt(r.summary.lift_s),
                measured => measured(&r.summary),
            }
        })
        .collect();
    let table_rows: Vec<_> = table
        .iter()
        .map(|r| {
            context! {
                name => &r.trial.name,
                holdable => yes(r.holdable),
                ending => ending(r),
                lift => opt(r.summary.lift_s),
                goal_error => r.summary.goal_error_rad.map_or("-".to_string(), |v| format!("{v:.4}")),
                measured => measured(&r.summary),
            }
        })
        .collect();
    let mut md = render(
        "spatial/results.md",
        context! {
            path => path.display().to_string(),
            trials => records.len(),
            build => limb_sim3d::fingerprint::FINGERPRINT,
            mu => listed(records.iter().map(|r| r.trial.config.qp.mu)),
            recovery => listed(records.iter().map(|r| r.trial.config.qp.friction_recovery)),
            timeout => format!("{}", defaults.move_timeout_s),
            force_limit => format!("{}", defaults.qp.f_discomfort_n),
            force_margin => format!("{}", limb_sim::evaluation::HARM_FORCE_MARGIN_N),
            slip => format!("{}", 100.0 * limb_sim::trial::MAX_SLIP_M),
            flexions => listed(goals.iter().map(|r| r.trial.config.q_goal_rad[0])),
            abductions => listed(goals.iter().map(|r| r.trial.config.q_goal_rad[1])),
            knees => listed(goals.iter().map(|r| r.trial.config.q_goal_rad[3])),
            start => format!("{:?}", defaults.q_start_rad),
            grid_stiffness => listed(goals.iter().map(|r| r.trial.config.world.effector.stiffness_n_per_m)),
            h => h,
            grid_percent => Headline::percent(h.succeeded_of_holdable, h.holdable),
            grid_harmed => goals.iter().filter(|r| !harm(r).is_empty()).count(),
            plot => plot.file_name().map_or(String::new(), |f| f.to_string_lossy().into_owned()),
            grid => grid,
            table_goals => table_goals(&table),
            table_stiffness => listed(table.iter().map(|r| r.trial.config.world.effector.stiffness_n_per_m)),
            mass_errors => listed(table.iter().map(|r| r.trial.mass_error)),
            table => table_rows,
        },
    )?;
    md += &pyramid_section(&goals)?;
    md += &render("spatial/succeeded.md", context! { h => h })?;
    md += &sensing_section(records, mujoco.map(|(m, _)| m), "Every trial of the two studies")?;
    if let Some((other, other_path)) = mujoco {
        md += &mujoco_section(records, other, other_path)?;
    }
    // The sections' texts are lines ending in newlines; the page has no
    // newline after its last line.
    md.pop();
    Ok(md)
}

/// The reported trials again with realistic sensing, against their twins:
/// the counts in each world that ran them, and every trial whose ending
/// the sensors' errors changed (nothing when no trial ran with them).
pub(crate) fn sensing_section(
    records: &[SpatialRecord],
    mujoco: Option<&[SpatialRecord]>,
    which: &str,
) -> Result<String, ReportError> {
    if SensingCounts::of(records).trials == 0 {
        return Ok(String::new());
    }
    let e = limb_sim::SensorErrors::realistic();
    let mut gains: Vec<String> = records
        .iter()
        .filter(|r| r.trial.kind == SpatialStudyKind::Sensing)
        .map(|r| gain_name(r.trial.config.angle_filter_gain))
        .collect();
    gains.sort();
    gains.dedup();
    let worlds: Vec<_> = [("Rapier 3D", Some(records)), ("MuJoCo", mujoco)]
        .into_iter()
        .filter_map(|(n, r)| r.map(|r| (n, SensingCounts::of(r))))
        .filter(|(_, c)| c.trials > 0)
        .map(|(name, c)| {
            let kinds: Vec<String> = c.stops_by_kind.iter().map(|(k, n)| format!("{k} {n}")).collect();
            let kinds = if kinds.is_empty() { String::new() } else { format!(" ({})", kinds.join(", ")) };
            context! { name => name, c => c, kinds => kinds }
        })
        .collect();
    let changed: Vec<_> = twins::sensing_twins(records)
        .into_iter()
        .filter(|(perfect, noisy)| ending(perfect) != ending(noisy))
        .map(|(perfect, noisy)| {
            context! {
                name => &perfect.trial.name,
                perfect => ending(perfect),
                noisy => ending(noisy),
                measured => measured(&noisy.summary),
            }
        })
        .collect();
    render(
        "spatial/sensing.md",
        context! {
            which => which,
            e => context! {
                angle_bias_rad => format!("{}", e.angle_bias_rad),
                angle_noise_rad => format!("{}", e.angle_noise_rad),
                force_bias_n => format!("{}", e.force_bias_n),
                force_noise_n => format!("{}", e.force_noise_n),
                contact_noise_m => format!("{}", e.contact_noise_m),
                latency_ticks => format!("{}", e.latency_ticks),
            },
            gains => gains.join(", "),
            worlds => worlds,
            changed => changed,
        },
    )
}

/// The same trials in MuJoCo (`limb_mpc.mujoco_world3d`), beside the
/// Rapier world's: the headline counts of each world and every trial's
/// ending in both.
fn mujoco_section(
    rapier: &[SpatialRecord],
    mujoco: &[SpatialRecord],
    path: &std::path::Path,
) -> Result<String, ReportError> {
    let mut worlds: Vec<&str> = mujoco.iter().filter_map(|r| r.world.as_deref()).collect();
    worlds.sort();
    worlds.dedup();
    let headlines: Vec<_> = [("Rapier 3D", rapier), ("MuJoCo", mujoco)]
        .into_iter()
        .map(|(name, rs)| {
            let h = Headline::of(rs);
            context! { name => name, grid => h.grid_cell(), table => h.table_cell(), harmed => h.harmed, trials => h.trials }
        })
        .collect();
    let rows: Vec<_> = rapier
        .iter()
        .filter(|r| r.trial.kind != SpatialStudyKind::Tuning)
        .filter_map(|r| mujoco.iter().find(|m| m.trial.name == r.trial.name).map(|m| (r, m)))
        .map(|(r, m)| {
            context! { name => &r.trial.name, rapier => ending(r), mujoco => ending(m), measured => measured(&m.summary) }
        })
        .collect();
    render(
        "spatial/mujoco.md",
        context! {
            worlds => worlds.join(", "),
            path => path.display().to_string(),
            trials => mujoco.len(),
            headlines => headlines,
            rows => rows,
        },
    )
}

/// The exact cones against the paper's pyramid on the grid's states.
fn pyramid_section(goals: &[&SpatialRecord]) -> Result<String, ReportError> {
    let tallies: Vec<_> = goals.iter().filter_map(|r| r.summary.pyramid).collect();
    let steps: usize = tallies.iter().map(|t| t.steps).sum();
    let outside: usize = tallies.iter().map(|t| t.steps_outside).sum();
    let largest = |f: fn(&limb_sim3d::ConeComparison) -> f64| tallies.iter().map(f).fold(0.0, f64::max);
    let facets = study::COMPARED_FACETS;
    render(
        "spatial/pyramid.md",
        context! {
            facets => facets,
            steps => steps,
            trials => tallies.len(),
            lean_bound => format!("{:.4}", 1.0 / (std::f64::consts::PI / facets as f64).cos()),
            largest_difference_mm => format!("{:.3}", 1e3 * largest(|t| t.largest_difference_m)),
            outside => outside,
            outside_percent => Headline::percent(outside, steps),
            largest_ratio => format!("{:.4}", largest(|t| t.largest_ratio_over_mu)),
        },
    )
}
