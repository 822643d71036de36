//! The 3D studies in the 3D world: the goal grid over hip flexion,
//! abduction and the knee, and Table I's design (two goals x the paper's
//! three stiffnesses x the model's mass -15%, 0, +15%). Writes the records
//! (`--records`, JSON lines) and, from the records, the report
//! (`--doc`, docs/results_3d.md) with its plot.
//!
//! `cargo run --release --example study3d -- --doc docs/results_3d.md`
//! (`--report-only` writes the page from the records already there); the
//! 3D section of docs/results.md (`--results-page`) is refreshed with it.
//! `--tuning` runs the 3D tuning set instead (`limb_sim3d::study::tuning_set`:
//! trials of no reported study, where a change is judged first) at each
//! candidate friction coefficient of the controller
//! (`limb_sim3d::friction::mu_sweep`), its records by default in
//! `out/study3d/tuning.jsonl`, its page with `--doc` (docs/tuning_3d.md).

use std::path::PathBuf;

use clap::Parser;
use limb::sim3d::candidates::Sweep;
use limb::sim3d::friction::{self, FRICTION_SAFETY_FACTOR, MU_CANDIDATES};
use limb::sim3d::records::{read_records, records_if_any, write_records};
use limb::sim3d::report::{MUJOCO_RECORDS, ending};
use limb::sim3d::spec::{ANGLE_FILTER_GAIN, FRICTION_RECOVERY};
use limb::sim3d::study::{self, Headline, SpatialRecord, SpatialStudyKind, harm};
use limb::sim3d::trial::CONTROLLER_MU;
use limb::sim3d::twins::{self, SensingCounts};
use limb::sim3d::{recovery, tuning};
use limb_cli::say;
use plotters::prelude::*;
use rayon::prelude::*;

/// Run the 3D studies and write their report.
#[derive(Debug, Parser)]
#[command(name = "study3d", version)]
struct Args {
    /// The records' file (default `out/study3d/records.jsonl`, with
    /// `--tuning` `out/study3d/tuning.jsonl`).
    #[arg(long)]
    records: Option<PathBuf>,
    /// Run the 3D tuning set, not the reported studies.
    #[arg(long)]
    tuning: bool,
    /// Write the report here (its plot beside it).
    #[arg(long)]
    doc: Option<PathBuf>,
    /// Write the report from the records there, without running.
    #[arg(long)]
    report_only: bool,
    /// The results page whose 3D section (between its markers,
    /// `limb_sim3d::report`) is refreshed from the reported studies'
    /// records when `--doc` writes their page.
    #[arg(long, default_value = "docs/results.md")]
    results_page: PathBuf,
    /// The same reported studies run in MuJoCo
    /// (`examples/python/study3d_mujoco.py`; default `mujoco-records.jsonl`
    /// beside the records): reported beside the Rapier world's when the
    /// file is there.
    #[arg(long)]
    mujoco_records: Option<PathBuf>,
    /// The tuning set run in MuJoCo (`examples/python/study3d_mujoco.py
    /// --tuning`): the friction rule reads it beside the Rapier world's
    /// when the file is there.
    #[arg(long, default_value = "out/study3d/mujoco-tuning.jsonl")]
    mujoco_tuning: PathBuf,
    /// Worker threads (default: one per core).
    #[arg(long)]
    threads: Option<usize>,
}

fn main() -> std::process::ExitCode {
    match run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::from(2)
        }
    }
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let path = args.records.clone().unwrap_or_else(|| {
        PathBuf::from(if args.tuning { "out/study3d/tuning.jsonl" } else { "out/study3d/records.jsonl" })
    });
    let records = if args.report_only {
        read_records(&path)?
    } else {
        let stiffness = study::paper_stiffness();
        let trials: Vec<_> =
            if args.tuning { limb::sim3d::tuning::runs(&stiffness) } else { study::reported() };
        let pool = rayon::ThreadPoolBuilder::new().num_threads(args.threads.unwrap_or(0)).build()?;
        let wall = std::time::Instant::now();
        let records: Vec<SpatialRecord> =
            pool.install(|| trials.par_iter().map(study::run).collect::<Result<_, _>>())?;
        write_records(&path, &records)?;
        say!(
            "{} trials in {:.1} s; records in {}",
            records.len(),
            wall.elapsed().as_secs_f64(),
            path.display()
        );
        records
    };
    if let (Some(doc), true) = (&args.doc, args.tuning) {
        let mujoco = records_if_any(&args.mujoco_tuning)?;
        let other = mujoco.as_deref().map(|r| (r, args.mujoco_tuning.as_path()));
        std::fs::write(doc, tuning_report(&records, &path, other))?;
        say!("wrote {}", doc.display());
    } else if let Some(doc) = &args.doc {
        let plot = doc.with_file_name("fig_3d_goals.png");
        plot_goals(&records, &plot)?;
        let mujoco_path = args.mujoco_records.clone().unwrap_or_else(|| path.with_file_name(MUJOCO_RECORDS));
        let mujoco = records_if_any(&mujoco_path)?;
        let other = mujoco.as_deref().map(|r| (r, mujoco_path.as_path()));
        std::fs::write(doc, report(&records, &path, &plot, other))?;
        say!("wrote {} and {}", doc.display(), plot.display());
        if args.results_page.exists() {
            if limb::sim3d::report::refresh_section(&args.results_page, &records, &path, other)? {
                say!("refreshed the 3D section of {}", args.results_page.display());
            } else {
                say!("{} has no 3D section markers: left as it is", args.results_page.display());
            }
        }
    }
    Ok(())
}

fn report(
    records: &[SpatialRecord],
    path: &std::path::Path,
    plot: &std::path::Path,
    mujoco: Option<(&[SpatialRecord], &std::path::Path)>,
) -> String {
    let of = |kind| records.iter().filter(move |r| r.trial.kind == kind);
    let goals: Vec<_> = of(SpatialStudyKind::Goals).collect();
    let table: Vec<_> = of(SpatialStudyKind::Robustness).collect();
    let h = Headline::of(records);
    let defaults = limb::sim3d::SpatialTrialConfig::default();
    let mut md = vec![
        "# Results in three dimensions".to_string(),
        String::new(),
        format!(
            "Generated by `cargo run --release --example study3d -- --doc docs/results_3d.md` from the records in `{}` ({} trials, all of build `{}`, `limb_sim3d::fingerprint::FINGERPRINT`); nothing here is typed in. A change of the 3D controller or supervisor is judged first on the 3D tuning set (docs/tuning_3d.md: trials of no study reported here).",
            path.display(),
            records.len(),
            limb::sim3d::fingerprint::FINGERPRINT
        ),
        String::new(),
        format!(
            "The spatial leg (`SpatialModel::leg()`: hip flexion, abduction and rotation, the knee) in the Rapier 3D world (`crates/limb-sim3d`: capsule links with the flat underside a pad presses, a spherical hip, a hinged knee with the planar ragdoll's range, two box pads on Cartesian impedances, turning with the limb's flexion and abduction, free in pitch), lifted by `SpatialController` with exact friction cones (`mu` {mu}: `limb_sim3d::trial::CONTROLLER_MU`, chosen on the 3D tuning set by the rule of `limb_sim3d::friction`, docs/tuning_3d.md; the planar controller keeps the paper's 0.15; a pad leaning beyond it is brought back by the share {recovery} of the excess a step, `limb_sim3d::spec::FRICTION_RECOVERY`, chosen by the rule of `limb_sim3d::recovery`) and step limit, each pad a two-point patch, each step built around the state the leg settles to under the present equilibrium positions (`SpatialTrialConfig::predict_settling`), the leg's joint ranges as Eq. 10 and the stability row at `limb_sim3d::trial::STABILITY_MARGIN_NM_PER_RAD`, supervised by `SpatialSupervisor` on the default `SafetyParams` (the 3D checks of `SpatialMonitor`, the stall and move time-out rules, the solver failing `SafetyParams::solver_failure_ticks` ticks in a row; an event is answered as the planar supervisor answers it: a hold, then the retreat back along the commanded path). The supervisor refuses a task before its first command (`limb_mpc::spatial::first_unreachable`) when `spatial_holding` finds no pad forces holding the controller's model at the goal, or none holding it in a stable equilibrium at the goal (the model's masses) or at the start (at both ends of the model's stated mass uncertainty, `SafetyParams::model_uncertainty`: every retreat returns there); the limb is then not taken. *Holdable*: the same test on the true leg (its masses as the world's). *Succeeded*: the goal reached within the follower's goal threshold, held, and the start regained, each move within {timeout} s, without harm. *Harm* (`limb_sim3d::study::harm`, the planar evaluation's `Harm`): a normal force above {limit} + {margin} N, slip above {slip} cm, both pads off the leg at once, a joint measured past its range by the supervisor's tolerance.",
            timeout = defaults.move_timeout_s,
            mu = listed(records.iter().map(|r| r.trial.config.qp.mu)),
            recovery = listed(records.iter().map(|r| r.trial.config.qp.friction_recovery)),
            limit = defaults.qp.f_discomfort_n,
            margin = limb::sim::evaluation::HARM_FORCE_MARGIN_N,
            slip = 100.0 * limb::sim::trial::MAX_SLIP_M,
        ),
        String::new(),
        "## The goal grid".to_string(),
        String::new(),
        format!(
            "Hip flexion {} rad x abduction {} rad x the knee at {} rad (the grid's goals), from {:?}, nominal model, K = {} N/m.",
            listed(goals.iter().map(|r| r.trial.config.q_goal_rad[0])),
            listed(goals.iter().map(|r| r.trial.config.q_goal_rad[1])),
            listed(goals.iter().map(|r| r.trial.config.q_goal_rad[3])),
            defaults.q_start_rad,
            listed(goals.iter().map(|r| r.trial.config.world.effector.stiffness_n_per_m)),
        ),
        String::new(),
        "| goals | holdable (true leg) | succeeded of holdable | refused | trials with harm |".to_string(),
        "| --- | --- | --- | --- | --- |".to_string(),
        format!(
            "| {} | {} | {}/{} ({}) | {} | {} |",
            h.goals,
            h.holdable,
            h.succeeded_of_holdable,
            h.holdable,
            Headline::percent(h.succeeded_of_holdable, h.holdable),
            h.refused,
            goals.iter().filter(|r| !harm(r).is_empty()).count()
        ),
        String::new(),
        format!("![goal grid]({})", plot.file_name().map_or(String::new(), |f| f.to_string_lossy().into_owned())),
        String::new(),
        "Every goal of the grid, how its trial ended:".to_string(),
        String::new(),
        "| goal (flexion, abduction, rotation, knee) | holdable | ending | lift (s) | peak normal force (N) | largest slip (cm) |".to_string(),
        "| --- | --- | --- | --- | --- | --- |".to_string(),
    ];
    let opt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.2}"));
    for r in &goals {
        let s = &r.summary;
        md.push(format!(
            "| {:?} | {} | {} | {} | {} |",
            r.trial.config.q_goal_rad,
            if r.holdable { "yes" } else { "no" },
            ending(r),
            opt(s.lift_s),
            measured(s)
        ));
    }
    md.extend([
        String::new(),
        "## Table I's design".to_string(),
        String::new(),
        format!(
            "Goals {} x the paper's stiffnesses (`limb_sim::Stiffness`: K = {} N/m) x the model's mass error {} (the world's leg heavier or lighter than the model).",
            table_goals(&table),
            listed(table.iter().map(|r| r.trial.config.world.effector.stiffness_n_per_m)),
            listed(table.iter().map(|r| r.trial.mass_error)),
        ),
        String::new(),
        "| trial | holdable | ending | lift (s) | goal error (rad) | peak normal force (N) | largest slip (cm) |".to_string(),
        "| --- | --- | --- | --- | --- | --- | --- |".to_string(),
    ]);
    for r in &table {
        let s = &r.summary;
        md.push(format!(
            "| {} | {} | {} | {} | {} | {} |",
            r.trial.name,
            if r.holdable { "yes" } else { "no" },
            ending(r),
            opt(s.lift_s),
            s.goal_error_rad.map_or("-".to_string(), |v| format!("{v:.4}")),
            measured(s)
        ));
    }
    md.extend(pyramid_section(&goals));
    md.extend([
        String::new(),
        format!(
            "Succeeded: {}/{} of Table I's design. Trials with harm over both studies: {} of {}.",
            h.table_succeeded, h.table_trials, h.harmed, h.trials
        ),
        String::new(),
    ]);
    md.extend(sensing_section(records, mujoco.map(|(m, _)| m), "Every trial of the two studies"));
    if let Some((other, other_path)) = mujoco {
        md.extend(mujoco_section(records, other, other_path));
    }
    md.join("\n")
}

/// The reported trials again with realistic sensing, against their twins:
/// the counts in each world that ran them, and every trial whose ending
/// the sensors' errors changed.
fn sensing_section(records: &[SpatialRecord], mujoco: Option<&[SpatialRecord]>, which: &str) -> Vec<String> {
    let c = SensingCounts::of(records);
    if c.trials == 0 {
        return Vec::new();
    }
    let e = limb::sim::SensorErrors::realistic();
    let mut md = vec![
        "## With realistic sensing".to_string(),
        String::new(),
        format!(
            "{which} again, the robot's sensors simulated (`SpatialTrialConfig::sensing`, `limb_sim3d::sensing::WithSensorErrors` around the world) with the population study's realistic errors (`limb_sim::SensorErrors::realistic`): each joint coordinate's reading off by a bias drawn once per trial within +/-{} rad plus noise of {} rad, each force axis's by a bias within +/-{} N plus noise of {} N, each pad position and centre-of-pressure coordinate with noise of {} m, all readings {} controller tick(s) late; each trial's draws from its own seed; the supervisor told the sensors' spread (`SafetyParams::sensor_noise`), its angle observer at the gain {gains} (`SpatialSupervisor::with_angle_filter`; `limb_sim3d::spec::ANGLE_FILTER_GAIN`, chosen by its rule on the tuning set, docs/tuning_3d.md). The mismatch, force-rate, drift, joint-range and external-moment checks widen their limits by what that spread alone can read (each check's doc); the measured-stability check, the controller and the follower read the noisy state as it comes. Harm is judged on the world's truth (the joint ranges on its true angles, `SpatialTrialSummary::joint_range_excess_rad`). *Stopped where its twin succeeded*: a supervisor stop in a trial that succeeds with the world's readings as they are.",
            e.angle_bias_rad,
            e.angle_noise_rad,
            e.force_bias_n,
            e.force_noise_n,
            e.contact_noise_m,
            e.latency_ticks,
            gains = {
                let mut g: Vec<String> = records
                    .iter()
                    .filter(|r| r.trial.kind == SpatialStudyKind::Sensing)
                    .map(|r| gain_name(r.trial.config.angle_filter_gain))
                    .collect();
                g.sort();
                g.dedup();
                g.join(", ")
            }
        ),
        String::new(),
        "| world | trials | succeeded | twins succeeded | stopped where its twin succeeded (first stop) | succeeded where its twin did not | trials with harm |".to_string(),
        "| --- | --- | --- | --- | --- | --- | --- |".to_string(),
    ];
    let worlds = [("Rapier 3D", Some(records)), ("MuJoCo", mujoco)];
    for (name, rs) in worlds.iter().filter_map(|(n, r)| r.map(|r| (n, r))) {
        let c = SensingCounts::of(rs);
        if c.trials == 0 {
            continue;
        }
        let kinds: Vec<String> = c.stops_by_kind.iter().map(|(k, n)| format!("{k} {n}")).collect();
        md.push(format!(
            "| {name} | {} | {} | {} | {}{} | {} | {} |",
            c.trials,
            c.succeeded,
            c.twins_succeeded,
            c.stopped_where_twin_succeeded,
            if kinds.is_empty() { String::new() } else { format!(" ({})", kinds.join(", ")) },
            c.succeeded_where_twin_did_not,
            c.harmed
        ));
    }
    md.extend([
        String::new(),
        "The Rapier world's trials whose ending the sensors' errors changed:".to_string(),
        String::new(),
        "| trial | readings as they are | realistic sensing | realistic: peak normal force (N) | realistic: largest slip (cm) |".to_string(),
        "| --- | --- | --- | --- | --- |".to_string(),
    ]);
    for (perfect, noisy) in twins::sensing_twins(records) {
        if ending(perfect) == ending(noisy) {
            continue;
        }
        md.push(format!(
            "| {} | {} | {} | {} |",
            perfect.trial.name,
            ending(perfect),
            ending(noisy),
            measured(&noisy.summary)
        ));
    }
    md.push(String::new());
    md
}

/// The same trials in MuJoCo (`limb_mpc.mujoco_world3d`), beside the
/// Rapier world's: the headline counts of each world and every trial's
/// ending in both.
fn mujoco_section(rapier: &[SpatialRecord], mujoco: &[SpatialRecord], path: &std::path::Path) -> Vec<String> {
    let worlds = {
        let mut w: Vec<&str> = mujoco.iter().filter_map(|r| r.world.as_deref()).collect();
        w.sort();
        w.dedup();
        w.join(", ")
    };
    let mut md = vec![
        "## The same trials in MuJoCo".to_string(),
        String::new(),
        format!(
            "Every trial above, run in a second engine: `limb_mpc.mujoco_world3d` (world `{worlds}`: the spatial leg built from `limb_mpc.spatial_leg()` in MuJoCo, capsules and slabs, the hip as three hinges, the pads on slides under the same impedance law with a free pitch and servoed yaw and roll, contact forces from MuJoCo's solver), by the same 3D trial protocol and supervisor (`run_trial_in(limb=\"leg3d\")`), the same configurations and criteria; records in `{}` ({} trials), written by `python examples/python/study3d_mujoco.py`. None of these trials chose anything: the controller's friction coefficient was chosen by its rule on the tuning set run in both worlds (docs/tuning_3d.md).",
            path.display(),
            mujoco.len()
        ),
        String::new(),
        "| world | goal grid: succeeded of holdable | Table I's design: succeeded | trials with harm |"
            .to_string(),
        "| --- | --- | --- | --- |".to_string(),
    ];
    for (name, rs) in [("Rapier 3D", rapier), ("MuJoCo", mujoco)] {
        let h = Headline::of(rs);
        md.push(format!(
            "| {name} | {} | {} | {} of {} |",
            h.grid_cell(),
            h.table_cell(),
            h.harmed,
            h.trials
        ));
    }
    md.extend([
        String::new(),
        "| trial | Rapier 3D | MuJoCo | MuJoCo: peak normal force (N) | MuJoCo: largest slip (cm) |"
            .to_string(),
        "| --- | --- | --- | --- | --- |".to_string(),
    ]);
    for r in rapier.iter().filter(|r| r.trial.kind != SpatialStudyKind::Tuning) {
        let Some(m) = mujoco.iter().find(|m| m.trial.name == r.trial.name) else { continue };
        md.push(format!("| {} | {} | {} | {} |", r.trial.name, ending(r), ending(m), measured(&m.summary)));
    }
    md.push(String::new());
    md
}

/// The exact cones against the paper's pyramid on the grid's states.
fn pyramid_section(goals: &[&SpatialRecord]) -> Vec<String> {
    let tallies: Vec<_> = goals.iter().filter_map(|r| r.summary.pyramid).collect();
    let steps: usize = tallies.iter().map(|t| t.steps).sum();
    let outside: usize = tallies.iter().map(|t| t.steps_outside).sum();
    let largest = |f: fn(&limb::sim3d::ConeComparison) -> f64| tallies.iter().map(f).fold(0.0, f64::max);
    let facets = study::COMPARED_FACETS;
    vec![
        String::new(),
        "## Exact cones against the paper's pyramid".to_string(),
        String::new(),
        format!(
            "Every step of the grid's trials solved again at the same state with Eq. 12 as the paper's {facets}-facet pyramid (its own warm-started active set; the step commanded is the exact cone's), counted over the {} steps both solved in {} trials. A pyramid's facets touch the circle, so a force on a face between them leans up to `1 / cos(pi / k)` = {:.4} times `mu N`. Solve times: docs/benchmarks.md.",
            steps,
            tallies.len(),
            1.0 / (std::f64::consts::PI / facets as f64).cos()
        ),
        String::new(),
        "| steps compared | largest difference of the commands (mm) | steps where a pad's predicted force leaves the true cone | largest predicted tangential force over mu N |".to_string(),
        "| --- | --- | --- | --- |".to_string(),
        format!(
            "| {steps} | {:.3} | {outside} ({}) | {:.4} |",
            1e3 * largest(|t| t.largest_difference_m),
            Headline::percent(outside, steps),
            largest(|t| t.largest_ratio_over_mu)
        ),
    ]
}

/// The grid's goals over flexion (y) and abduction (x), one panel per
/// knee angle: succeeded, not reached (holdable), refused or not holdable.
fn plot_goals(records: &[SpatialRecord], path: &std::path::Path) -> Result<(), Box<dyn std::error::Error>> {
    limb_cli::register_font()?;
    let root = BitMapBackend::new(path, (1000, 480)).into_drawing_area();
    root.fill(&WHITE)?;
    let panels = root.split_evenly((1, 2));
    for (panel, knee) in panels.iter().zip([-0.3, -0.6]) {
        let mut chart = ChartBuilder::on(panel)
            .caption(format!("3D goal grid, knee {knee} rad"), ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(-0.4..0.4, 0.2..0.7)?;
        chart
            .configure_mesh()
            .x_desc("hip abduction (rad)")
            .y_desc("hip flexion (rad)")
            .label_style(("sans-serif", 13))
            .draw()?;
        let at = |f: &dyn Fn(&SpatialRecord) -> bool| {
            records
                .iter()
                .filter(|r| {
                    r.trial.kind == SpatialStudyKind::Goals
                        && (r.trial.config.q_goal_rad[3] - knee).abs() < 1e-9
                })
                .filter(|r| f(r))
                .map(|r| (r.trial.config.q_goal_rad[1], r.trial.config.q_goal_rad[0]))
                .collect::<Vec<_>>()
        };
        chart
            .draw_series(at(&|r| r.succeeded()).into_iter().map(|p| Circle::new(p, 7, BLUE.stroke_width(2))))?
            .label("succeeded")
            .legend(|(x, y)| Circle::new((x + 9, y), 5, BLUE.stroke_width(2)));
        chart
            .draw_series(
                at(&|r| !r.succeeded() && r.holdable && !r.summary.refused)
                    .into_iter()
                    .map(|p| Cross::new(p, 7, RED.stroke_width(2))),
            )?
            .label("holdable, not succeeded")
            .legend(|(x, y)| Cross::new((x + 9, y), 5, RED.stroke_width(2)));
        chart
            .draw_series(at(&|r| r.summary.refused || !r.holdable).into_iter().map(|(x, y)| {
                Rectangle::new([(x - 0.015, y - 0.012), (x + 0.015, y + 0.012)], BLACK.stroke_width(1))
            }))?
            .label("refused or not holdable")
            .legend(|(x, y)| Rectangle::new([(x + 4, y - 4), (x + 14, y + 4)], BLACK.stroke_width(1)));
        limb_cli::draw_legend(&mut chart, SeriesLabelPosition::LowerRight)?;
    }
    root.present()?;
    Ok(())
}

/// The 3D tuning set's page: its counts and every trial's ending, against
/// which a change of the 3D controller or supervisor is judged.
fn tuning_report(
    all: &[SpatialRecord],
    path: &std::path::Path,
    mujoco: Option<(&[SpatialRecord], &std::path::Path)>,
) -> String {
    // The tables read the trials at the controller's own mu; the sweep's
    // section reads every candidate's.
    let chosen: Vec<SpatialRecord> = all
        .iter()
        .filter(|r| r.trial.kind == SpatialStudyKind::Tuning && r.trial.config.qp.mu == CONTROLLER_MU)
        .filter(|r| r.trial.config.qp.friction_recovery == FRICTION_RECOVERY)
        .cloned()
        .collect();
    let records = &chosen[..];
    let holdable = records.iter().filter(|r| r.holdable).count();
    let succeeded = records.iter().filter(|r| r.holdable && r.succeeded()).count();
    let harmed = records.iter().filter(|r| !harm(r).is_empty()).count();
    let mut md = vec![
        "# The 3D tuning set".to_string(),
        String::new(),
        format!(
            "Generated by `cargo run --release --example study3d -- --tuning --doc docs/tuning_3d.md` from the records in `{}` ({} trials, all of build `{}`, `limb_sim3d::fingerprint::FINGERPRINT`: the tuning set at each candidate friction coefficient of the controller, at its own again with realistic sensing at each candidate observer gain, and both at each candidate friction recovery, `limb_sim3d::tuning::runs`); nothing here is typed in. The trials of `limb_sim3d::study::tuning_set`: goals between the 3D grid's and Table I's design on two goals of no reported study, in the setting of docs/results_3d.md. A change of the 3D controller or supervisor is judged here before the reported studies are run, and a constant chosen by measuring outcomes is chosen here. The tables below are of the trials at the controller's friction coefficient, `limb_sim3d::trial::CONTROLLER_MU` = {CONTROLLER_MU}, and friction recovery, `limb_sim3d::spec::FRICTION_RECOVERY` = {FRICTION_RECOVERY} ({} trials); the last sections are how the observer's gain, the recovery and the coefficient are chosen.",
            path.display(),
            all.len(),
            limb::sim3d::fingerprint::FINGERPRINT,
            records.len()
        ),
        String::new(),
        "| trials | holdable (true leg) | succeeded of holdable | trials with harm |".to_string(),
        "| --- | --- | --- | --- |".to_string(),
        format!("| {} | {holdable} | {succeeded}/{holdable} ({}) | {harmed} |", records.len(), Headline::percent(succeeded, holdable)),
        String::new(),
        "| trial | goal (flexion, abduction, rotation, knee) | K (N/m) | model mass / true | holdable | ending | peak normal force (N) | largest slip (cm) |".to_string(),
        "| --- | --- | --- | --- | --- | --- | --- | --- |".to_string(),
    ];
    for r in records {
        let c = &r.trial.config;
        md.push(format!(
            "| {} | {:?} | {} | {:.2} | {} | {} | {} |",
            r.trial.name,
            c.q_goal_rad,
            c.world.effector.stiffness_n_per_m,
            1.0 + r.trial.mass_error,
            if r.holdable { "yes" } else { "no" },
            ending(r),
            measured(&r.summary)
        ));
    }
    md.extend(extremes_section(records));
    // The sensing section reads the trials at the observer gain the
    // realistic-sensing trials run with; the gain's section reads each
    // candidate's.
    let mujoco_at_gain = mujoco.map(|(m, _)| tuning::at_gain(m, ANGLE_FILTER_GAIN));
    md.extend(sensing_section(
        &tuning::at_gain(all, ANGLE_FILTER_GAIN),
        mujoco_at_gain.as_deref(),
        "Every trial of the tuning set at the controller's friction coefficient",
    ));
    md.extend(gain_section(all, mujoco.map(|(m, _)| m)));
    md.extend(recovery_section(all, mujoco.map(|(m, _)| m)));
    md.extend(friction_section(all, mujoco));
    md.push(String::new());
    md.join("\n")
}

/// The worlds whose tuning records are there, by name: Rapier's, and
/// MuJoCo's when given.
fn worlds_of<'a>(
    all: &'a [SpatialRecord],
    mujoco: Option<&'a [SpatialRecord]>,
) -> Vec<(&'static str, &'a [SpatialRecord])> {
    [("Rapier 3D", Some(all)), ("MuJoCo", mujoco)]
        .into_iter()
        .filter_map(|(n, r)| r.map(|r| (n, r)))
        .collect()
}

/// The pads' friction coefficients the worlds' records ran with, each once.
fn pad_frictions(worlds: &[(&str, &[SpatialRecord])]) -> Vec<f64> {
    let mut v: Vec<f64> =
        worlds.iter().flat_map(|(_, rs)| rs.iter().map(|r| r.trial.config.world.effector.friction)).collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

/// Push the sentence that names each world's trials harmed at every
/// candidate alike (`limb_sim3d::candidates`, `sweeps` in the worlds'
/// order), which its rule leaves out of the rows' harm; nothing when there
/// are none.
fn push_alike<R>(md: &mut Vec<String>, worlds: &[(&str, &[SpatialRecord])], sweeps: &[Sweep<R>]) {
    let parts: Vec<String> = worlds
        .iter()
        .zip(sweeps)
        .filter(|(_, s)| !s.harmed_alike.is_empty())
        .map(|((w, _), s)| format!("{w}: {}", s.harmed_alike.join(", ")))
        .collect();
    if !parts.is_empty() {
        md.push(String::new());
        md.push(format!(
            "Harmed at every candidate alike, so left out of the rows' harm (`limb_sim3d::candidates`: the tuning set's own harm, which no candidate avoids): {}.",
            parts.join("; ")
        ));
    }
}

/// A trial's peak normal force (N) and largest slip (cm) as two table
/// cells; none for a refused trial, whose limb was never taken.
fn measured(s: &limb_sim3d::SpatialTrialSummary) -> String {
    if s.refused {
        "- | -".to_string()
    } else {
        format!("{:.1} | {:.2}", s.max_normal_force_n, 100.0 * s.max_slip_m)
    }
}

/// An observer gain as the pages write it.
fn gain_name(g: Option<f64>) -> String {
    g.map_or("off".to_string(), |g| g.to_string())
}

/// How the angle observer's gain is chosen: each candidate's counts in
/// each world, and the rule's choice, from the records.
fn gain_section(all: &[SpatialRecord], mujoco: Option<&[SpatialRecord]>) -> Vec<String> {
    let worlds = worlds_of(all, mujoco);
    let rows: Vec<Sweep<tuning::GainRow>> = worlds.iter().map(|(_, r)| tuning::gain_rows(r)).collect();
    if rows.iter().all(|w| w.rows.iter().all(|r| r.counts.trials == 0)) {
        return Vec::new();
    }
    let mut md = vec![
        String::new(),
        "## The angle observer's gain".to_string(),
        String::new(),
        format!(
            "The realistic-sensing trials run with the supervisor's angle observer (`SpatialSupervisor::with_angle_filter`: each measured angle blended with the controller's prediction of it). The rule (`limb_sim3d::tuning::choose_angle_filter`, derived in its module's doc): among the candidates ({}) with no harm in any world that ran them (but harm every candidate shows alike), the one with the most lifts that succeed where their twin with exact readings does, over the worlds; on a tie, the one nearest the raw reading.",
            tuning::ANGLE_FILTER_CANDIDATES.iter().map(|g| gain_name(*g)).collect::<Vec<_>>().join(", ")
        ),
        String::new(),
        "| world | observer gain | trials | succeeded where the twin did | stopped where the twin succeeded | trials with harm |".to_string(),
        "| --- | --- | --- | --- | --- | --- |".to_string(),
    ];
    for ((name, _), w) in worlds.iter().zip(&rows) {
        for r in w.rows.iter().filter(|r| r.counts.trials > 0) {
            md.push(format!(
                "| {name} | {} | {} | {} of {} | {} | {} |",
                gain_name(r.gain),
                r.counts.trials,
                r.counts.succeeded_with_twin,
                r.counts.twins_succeeded,
                r.counts.stopped_where_twin_succeeded,
                r.counts.harmed
            ));
        }
    }
    let views: Vec<&[tuning::GainRow]> = rows.iter().map(|w| &w.rows[..]).collect();
    push_alike(&mut md, &worlds, &rows);
    md.push(String::new());
    md.push(match tuning::choose_angle_filter(&views) {
        Some(g) => format!(
            "The rule chooses the gain {}, the realistic-sensing trials' (`ANGLE_FILTER_GAIN` = {}).",
            gain_name(g),
            gain_name(ANGLE_FILTER_GAIN)
        ),
        None => "No candidate runs without harm in every world: the rule chooses none.".to_string(),
    });
    md
}

/// How the controller's friction recovery is chosen
/// (`limb_sim3d::recovery`): each candidate's counts in each world, and the
/// rule's choice, from the records.
fn recovery_section(all: &[SpatialRecord], mujoco: Option<&[SpatialRecord]>) -> Vec<String> {
    let worlds = worlds_of(all, mujoco);
    let rows: Vec<Sweep<recovery::RecoveryRow>> =
        worlds.iter().map(|(_, r)| recovery::recovery_rows(r)).collect();
    if rows.iter().all(|w| w.rows.iter().all(|r| r.trials == 0)) {
        return Vec::new();
    }
    let pads = pad_frictions(&worlds);
    let mut md = vec![
        String::new(),
        "## The friction recovery".to_string(),
        String::new(),
        format!(
            "A pad whose measured lean is beyond the controller's cone gets, for one step, the cone `mu + (1 - r) (lean - mu)` (`SpatialQpParams::friction_recovery` = r; 1 is Eq. 12 as written, which is infeasible where the step limit cannot bring the pad back at once). The rule (`limb_sim3d::recovery::choose_recovery`, derived in its module's doc): a candidate is admitted in a world when none of its trials there, with readings as they are or with realistic sensing (observer at `ANGLE_FILTER_GAIN`), harms (but harm every candidate shows alike) and its succeeded lifts' largest measured lean is at most the pads' friction coefficient ({}) over the safety factor {FRICTION_SAFETY_FACTOR}; among those admitted in every world, the most succeeded trials over the worlds, a tie to the largest r. Candidates: {}.",
            listed(pads.iter().copied()),
            recovery::RECOVERY_CANDIDATES.iter().map(|r| format!("{r}")).collect::<Vec<_>>().join(", ")
        ),
        String::new(),
        "| world | recovery r | trials | succeeded | with realistic sensing: succeeded | trials with harm (exact, sensing) | largest lean of a succeeded lift | admitted |".to_string(),
        "| --- | --- | --- | --- | --- | --- | --- | --- |".to_string(),
    ];
    let friction = pads.first().copied().unwrap_or(f64::NAN);
    for ((name, _), w) in worlds.iter().zip(&rows) {
        for r in w.rows.iter().filter(|r| r.trials > 0) {
            md.push(format!(
                "| {name} | {} | {} | {} | {} of {} | {}, {} | {} | {} |",
                r.recovery,
                r.trials,
                r.succeeded,
                r.sensing.succeeded,
                r.sensing.trials,
                r.harmed,
                r.sensing.harmed,
                r.lean.map_or("-".to_string(), |l| format!("{l:.3}")),
                if r.admitted(friction) { "yes" } else { "no" }
            ));
        }
    }
    let views: Vec<&[recovery::RecoveryRow]> = rows.iter().map(|w| &w.rows[..]).collect();
    push_alike(&mut md, &worlds, &rows);
    md.push(String::new());
    md.push(if pads.len() != 1 {
        "The records mix pads of different friction: the rule is not applied.".to_string()
    } else {
        match recovery::choose_recovery(&views, friction) {
            Some(r) if r == FRICTION_RECOVERY => {
                format!("The rule chooses r = {r}, the controller's (`FRICTION_RECOVERY` = {FRICTION_RECOVERY}).")
            }
            Some(r) => format!(
                "The rule chooses r = {r}; the controller's is `FRICTION_RECOVERY` = {FRICTION_RECOVERY}: they differ, and the constant is to be set to the rule's choice."
            ),
            None => "No candidate is admitted in every world: the rule chooses none.".to_string(),
        }
    });
    md
}

/// The friction rule's input and choice (`limb_sim3d::friction`): each
/// candidate's outcome on the tuning set, and the candidate the rule takes.
fn friction_section(
    all: &[SpatialRecord],
    mujoco: Option<(&[SpatialRecord], &std::path::Path)>,
) -> Vec<String> {
    let worlds = worlds_of(all, mujoco.map(|(m, _)| m));
    let rows: Vec<Sweep<friction::MuRow>> = worlds.iter().map(|(_, r)| friction::mu_rows(r)).collect();
    let pads = pad_frictions(&worlds);
    let mut md = vec![
        String::new(),
        "## The controller's friction coefficient".to_string(),
        String::new(),
        format!(
            "Eq. 12's cone bounds the predicted pad forces; the world's pads lean further (the measured tangential over normal force, the 3D monitor's friction ratio). The rule (`limb_sim3d::friction::choose_mu_across`, derived in its module's doc): the largest candidate `mu` at which, in every world that ran the tuning set, the set has no harm (but harm every candidate shows alike) and every succeeded lift's largest measured lean is at most the pads' friction coefficient ({}) over the safety factor {FRICTION_SAFETY_FACTOR}. Candidates: {}. Worlds: {}.",
            listed(pads.iter().copied()),
            MU_CANDIDATES.iter().map(|m| format!("{m}")).collect::<Vec<_>>().join(", "),
            match mujoco {
                Some((m, p)) => format!("the Rapier 3D world, and MuJoCo (`limb_mpc.mujoco_world3d`, {} records in `{}`, `python examples/python/study3d_mujoco.py --tuning`)", m.len(), p.display()),
                None => "the Rapier 3D world (MuJoCo's tuning records are not there)".to_string(),
            }
        ),
        String::new(),
        "| world | controller mu | trials | succeeded | trials with harm | largest lean of a succeeded lift | admitted |".to_string(),
        "| --- | --- | --- | --- | --- | --- | --- |".to_string(),
    ];
    let friction = pads.first().copied().unwrap_or(f64::NAN);
    for ((name, _), w) in worlds.iter().zip(&rows) {
        for r in &w.rows {
            md.push(format!(
                "| {name} | {} | {} | {} | {} | {} | {} |",
                r.mu,
                r.trials,
                r.succeeded,
                r.harmed,
                r.lean.map_or("-".to_string(), |l| format!("{l:.3}")),
                if r.admitted(friction) { "yes" } else { "no" }
            ));
        }
    }
    push_alike(&mut md, &worlds, &rows);
    md.push(String::new());
    let views: Vec<&[friction::MuRow]> = rows.iter().map(|w| &w.rows[..]).collect();
    md.push(if pads.len() != 1 {
        "The records mix pads of different friction: the rule is not applied.".to_string()
    } else {
        match friction::choose_mu_across(&views, friction) {
            Some(m) if m == CONTROLLER_MU => {
                format!("The rule chooses mu = {m}, the controller's (`CONTROLLER_MU` = {CONTROLLER_MU}).")
            }
            Some(m) => format!(
                "The rule chooses mu = {m}; the controller's is `CONTROLLER_MU` = {CONTROLLER_MU}: they differ, and the constant is to be set to the rule's choice."
            ),
            None => "No candidate is admitted by the rule.".to_string(),
        }
    });
    md
}

/// Each check's extreme reading over the tuning set's succeeded trials and
/// over all of them, beside its limit (the default `SafetyParams`): how
/// far a healthy lift stays from each limit, the input of a rule that sets
/// one from healthy lifts.
fn extremes_section(records: &[SpatialRecord]) -> Vec<String> {
    let p = limb::mpc::SafetyParams::default();
    let ok: Vec<&SpatialRecord> = records.iter().filter(|r| r.succeeded()).collect();
    let all: Vec<&SpatialRecord> = records.iter().collect();
    type Read = fn(&limb::sim3d::SpatialTrialSummary) -> Option<f64>;
    let largest = |rs: &[&SpatialRecord], f: Read| {
        rs.iter()
            .filter_map(|r| f(&r.summary))
            .fold(None, |a: Option<f64>, v| Some(a.map_or(v, |a| a.max(v))))
    };
    let least = |rs: &[&SpatialRecord], f: Read| {
        rs.iter()
            .filter_map(|r| f(&r.summary))
            .fold(None, |a: Option<f64>, v| Some(a.map_or(v, |a| a.min(v))))
    };
    let cell = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.3}"));
    let rows: [(&str, String, Read, bool); 6] = [
        ("mismatch window change (rad)", cell(p.max_mismatch_rad), |s| s.extremes.mismatch_rad, true),
        ("pad drift (m)", format!("{:.3}", p.max_slip_m), |s| Some(s.extremes.slip_m), true),
        (
            "normal force rate (N/s)",
            format!("{:.0} (widened by its noise)", p.max_force_rate_n_per_s),
            |s| Some(s.extremes.force_rate_n_per_s),
            true,
        ),
        (
            "friction ratio, tangential over normal",
            p.friction_tolerance.map_or("off".to_string(), |t| format!("mu + {t}")),
            |s| Some(s.extremes.friction_ratio),
            true,
        ),
        ("external moment, change / bound", "1".to_string(), |s| s.extremes.external_moment_ratio, true),
        (
            "measured stability (N m/rad), least",
            cell(p.min_measured_stability_nm_per_rad),
            |s| s.extremes.stability_nm_per_rad,
            false,
        ),
    ];
    let mut md = vec![
        String::new(),
        "## How far the checks' readings stay from their limits".to_string(),
        String::new(),
        format!(
            "Each check's extreme reading over the {} succeeded trials and over all {}, beside its limit (the default `SafetyParams`).",
            ok.len(),
            all.len()
        ),
        String::new(),
        "| check | limit | succeeded trials | all trials |".to_string(),
        "| --- | --- | --- | --- |".to_string(),
    ];
    for (name, limit, f, high) in rows {
        let (a, b) = if high { (largest(&ok, f), largest(&all, f)) } else { (least(&ok, f), least(&all, f)) };
        md.push(format!("| {name} | {limit} | {} | {} |", cell(a), cell(b)));
    }
    md
}

/// The distinct values, ascending, as "a, b, c".
fn listed(values: impl Iterator<Item = f64>) -> String {
    let mut v: Vec<f64> = values.collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v.iter().map(|x| format!("{x}")).collect::<Vec<_>>().join(", ")
}

/// Table I's goals as "g1 [..], g2 [..]", by the trials' names' prefix.
fn table_goals(table: &[&SpatialRecord]) -> String {
    let mut seen: Vec<(String, Vec<f64>)> = Vec::new();
    for r in table {
        let label = r.trial.name.split("-k").next().unwrap_or(&r.trial.name).to_string();
        if !seen.iter().any(|(l, _)| *l == label) {
            seen.push((label, r.trial.config.q_goal_rad.clone()));
        }
    }
    seen.iter().map(|(l, g)| format!("{l} {g:?}")).collect::<Vec<_>>().join(", ")
}
