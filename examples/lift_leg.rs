//! Lift the ragdoll leg (or another limb: `--limb arm`, `--limb leg3`,
//! `--limb FILE`) to a goal in the physics simulator, hold it, bring it
//! back; print the metrics beside the paper's Table I; write the summary,
//! the time series and plots.
//!
//! `cargo run --release --example lift_leg -- --help`

use std::path::{Path, PathBuf};

use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};
use limb::model::LimbDescription;
use limb::sim::trial::run_trial_with_progress;
use limb::sim::{LimbPreset, Stiffness, TrialConfig, TrialResult};
use plotters::prelude::*;

use limb_cli::{by_name, draw_legend, register_font, say};

/// Lift the simulated leg (or another limb) with the MPC controller.
#[derive(Debug, Parser)]
#[command(name = "lift_leg", version)]
struct Args {
    /// The limb: `leg` (the ragdoll of the paper's world, the default),
    /// `arm`, `leg3`, `leg3d` (the spatial leg in the 3D world: its angles
    /// are hip flexion, abduction, rotation and knee, relative, rad), or a
    /// limb description file (`.toml` or `.json`, as
    /// `crates/limb-sim/limbs/leg3.toml`).
    #[arg(long, default_value = "leg")]
    limb: String,
    /// Goal link angles in rad, one per link (absolute, from the
    /// horizontal; default the limb's: Goal 1, 0.628,0.385, for the leg).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    goal: Option<Vec<f64>>,
    /// Start link angles in rad, one per link (default the limb's).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    start: Option<Vec<f64>>,
    /// Effector stiffness setting of Section V-B: low, medium (the default)
    /// or high (`limb_sim::Stiffness`, which holds their K and D).
    #[arg(long, value_parser = by_name::<Stiffness>)]
    stiffness: Option<Stiffness>,
    /// Modelled mass error, as a fraction (-0.15 means the model is 15% light).
    #[arg(long, allow_hyphen_values = true)]
    mass_error: Option<f64>,
    /// Modelled length error, as a fraction.
    #[arg(long, allow_hyphen_values = true)]
    length_error: Option<f64>,
    /// A trial file (TOML or JSON `TrialConfig`, e.g. with `[faults]` or
    /// `[safety]`); the options above override it.
    #[arg(long)]
    trial: Option<PathBuf>,
    /// Controller and follower preset: `paper` (the authors' controller:
    /// zero step on QP failure, one waypoint per tick, no integral action)
    /// or `recommended` (ours, the default). A trial file is read on top.
    #[arg(long, value_parser = by_name::<limb::mpc::Preset>)]
    preset: Option<limb::mpc::Preset>,
    /// Output directory.
    #[arg(long, default_value = "out/lift_leg")]
    out: PathBuf,
}

fn main() -> std::process::ExitCode {
    limb_cli::exit_code(run())
}

/// Create `dir` and check that a file can be written in it, before any work.
fn writable_dir(dir: &Path) -> Result<(), Box<dyn std::error::Error>> {
    std::fs::create_dir_all(dir).map_err(|e| format!("--out {}: {e}", dir.display()))?;
    let probe = dir.join(".write-test");
    std::fs::write(&probe, b"").map_err(|e| format!("--out {}: cannot write there: {e}", dir.display()))?;
    let _ = std::fs::remove_file(probe);
    Ok(())
}

fn run() -> Result<bool, Box<dyn std::error::Error>> {
    let args = Args::parse();
    if args.limb == "leg3d" {
        return run_3d(&args);
    }
    let preset = args.preset.unwrap_or_default();
    let base = limb_trial(&args.limb, preset)?;
    let mut cfg = match &args.trial {
        Some(path) => base.with_overrides(read_doc(path)?).map_err(|e| format!("{}: {e}", path.display()))?,
        None => base,
    };
    let m = cfg.world.num_links();
    for (what, given, into) in
        [("--goal", &args.goal, &mut cfg.goal_rad), ("--start", &args.start, &mut cfg.start_rad)]
    {
        if let Some(q) = given {
            if q.len() != m {
                return Err(format!("{what} needs one angle per link ({m}), got {q:?}").into());
            }
            *into = q.clone();
        }
    }
    if let Some(s) = args.stiffness {
        cfg = cfg.with_stiffness(s);
    }
    if let Some(e) = args.mass_error {
        cfg.model_mass_factor = 1.0 + e;
    }
    if let Some(e) = args.length_error {
        cfg.model_length_factor = 1.0 + e;
    }
    cfg.validate()?;
    writable_dir(&args.out)?;

    let limb = cfg.world.limb_description(&cfg.contact_distances_m)?;
    say!(
        "Lifting the {} from {:?} to {:?} rad (K = {} N/m, mass error {:+}%, length error {:+}%)",
        if cfg.world.limb.is_some() { limb.name.as_str() } else { "leg" },
        cfg.start_rad,
        cfg.goal_rad,
        cfg.stiffness_n_per_m,
        100.0 * (cfg.model_mass_factor - 1.0),
        100.0 * (cfg.model_length_factor - 1.0)
    );
    let bar = ProgressBar::new(1000);
    bar.set_style(ProgressStyle::with_template("{bar:40} {percent:>3}% {elapsed_precise} {msg}")?);
    let wall = std::time::Instant::now();
    let result = run_trial_with_progress(&cfg, |p| bar.set_position((p * 1000.0) as u64))?;
    bar.finish_and_clear();
    let wall_s = wall.elapsed().as_secs_f64();
    let s = &result.summary;

    say!("\n{:<26} {:>18} {:>22}", "metric", "this run", "paper, Table I");
    // Table I is the paper's leg's (the ragdoll world), with its start pose.
    let paper_world = cfg.world.limb.is_none() && cfg.start_rad == limb::sim::trial::START;
    let paper =
        limb::sim::paper::TABLE_I.iter().find(|r| paper_world && cfg.goal_rad == r.goal_rad).map(|r| {
            let pm = |(m, sd): (f64, f64)| format!("{m} +/- {sd}");
            [
                format!("{}/{}", r.successes, limb::sim::paper::TABLE_I_TRIALS),
                pm(r.slip_cm),
                pm(r.r2),
                pm(r.mean_max_force_n),
            ]
        });
    let p = |k: usize| paper.as_ref().map_or("-".to_string(), |r| r[k].clone());
    let opt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.2}"));
    say!("{:<26} {:>18} {:>22}", "success", s.success, p(0));
    say!("{:<26} {:>18.3} {:>22}", "slip, mean (cm)", s.mean_slip_cm, p(1));
    let r2 = s.r2.map_or("-".to_string(), |v| format!("{v:.4}"));
    say!("{:<26} {:>18} {:>22}", "linear fit R^2", r2, p(2));
    let max_force = s.max_force_n.iter().copied().fold(0.0, f64::max);
    say!("{:<26} {:>18.2} {:>22}", "max force (N)", max_force, p(3));
    say!("{:<26} {:>18} {:>22}", "lift time (s)", opt(s.lift_time_s), format!("< {:.2}", s.time_budget_s));
    say!(
        "{:<26} {:>18} {:>22}",
        "return time (s)",
        opt(s.return_time_s),
        format!("< {:.2}", s.time_budget_s)
    );
    say!("{:<26} {:>18.2e} {:>22}", "trunk displacement (m)", s.max_trunk_displacement_m, "(fixed base)");
    say!("{:<26} {:>18} {:>22}", "steps at stability limit", s.stability_limited_steps, "");
    say!("{:<26} {:>18} {:>22}", "status", s.status.describe(), "");
    let peak = s.max_normal_force_n.iter().copied().fold(0.0, f64::max);
    say!("{:<26} {:>18.2} {:>22}", "peak normal force (N)", peak, "limit 150");
    for e in &s.events {
        say!("safety event at t = {:.2} s: {:?} -> {:?}", e.t_s, e.kind, e.response);
    }
    say!("{:<26} {:>18} {:>22}", "came to rest", format!("{} at {:.3?}", s.at_rest, s.final_q_rad), "");
    if let Some(f) = &s.failure {
        say!("failed: {f}");
    }
    say!(
        "simulated {:.1} s in {:.2} s of wall time ({:.0}x real time)",
        s.simulated_s,
        wall_s,
        s.simulated_s / wall_s
    );

    result.write(&args.out)?;
    plot_all(&result, &limb, &args.out)?;
    say!(
        "wrote {}/summary.json, timeseries.csv, angles.png, forces.png, slip.png, poses.png",
        args.out.display()
    );
    Ok(s.success)
}

/// A TOML or JSON file as a document (the key-by-key overrides of a trial
/// file).
fn read_doc(path: &Path) -> Result<serde_json::Value, Box<dyn std::error::Error>> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(if path.extension().is_some_and(|e| e == "json") {
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?
    } else {
        limb::sim::parse::toml_value(&text).map_err(|e| format!("{}: {e}", path.display()))?
    })
}

/// The trial of `--limb`: a preset's by name, or a limb file's
/// ([`TrialConfig::for_any_limb`]).
fn limb_trial(name: &str, preset: limb::mpc::Preset) -> Result<TrialConfig, Box<dyn std::error::Error>> {
    let path = Path::new(name);
    if !path.extension().is_some_and(|e| e == "toml" || e == "json") {
        return Ok(LimbPreset::from_name(name)?.trial(preset)?);
    }
    let desc: LimbDescription =
        limb::sim::parse::from_value(read_doc(path)?).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(TrialConfig::for_any_limb(&desc, preset).map_err(|e| format!("{}: {e}", path.display()))?)
}

type PlotResult = Result<(), Box<dyn std::error::Error>>;

/// One line of a plot: label, points, colour, dashed (thin).
type Series = (String, Vec<(f64, f64)>, RGBColor, bool);

fn line_plot(path: &Path, title: &str, y_label: &str, series: &[Series]) -> PlotResult {
    let root = BitMapBackend::new(path, (900, 500)).into_drawing_area();
    root.fill(&WHITE)?;
    let all = series.iter().flat_map(|s| s.1.iter());
    let (mut x1, mut y0, mut y1) = (1e-9f64, f64::INFINITY, f64::NEG_INFINITY);
    for &(x, y) in all {
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let pad = 0.05 * (y1 - y0).max(1e-6);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..x1, (y0 - pad)..(y1 + pad))?;
    chart.configure_mesh().x_desc("time (s)").y_desc(y_label).label_style(("sans-serif", 14)).draw()?;
    for (name, pts, color, dashed) in series {
        let style =
            ShapeStyle { color: color.to_rgba(), filled: false, stroke_width: if *dashed { 1 } else { 2 } };
        let c = *color;
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), style))?
            .label(name.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c));
    }
    draw_legend(&mut chart, SeriesLabelPosition::MiddleRight)?;
    root.present()?;
    Ok(())
}

/// A colour per line: tab10's first colours.
const COLOURS: [RGBColor; 4] =
    [RGBColor(31, 119, 180), RGBColor(255, 127, 14), RGBColor(44, 160, 44), RGBColor(148, 103, 189)];

fn plot_all(r: &TrialResult, limb: &LimbDescription, out: &Path) -> PlotResult {
    register_font()?;
    let ts = &r.timeseries;
    let col = |f: &dyn Fn(&limb::sim::TickRow) -> f64| ts.iter().map(|t| (t.t_s, f(t))).collect::<Vec<_>>();
    let goal = &r.config.goal_rad;
    let t_end = ts.last().map_or(1.0, |t| t.t_s);
    let colour = |k: usize| COLOURS[k % COLOURS.len()];
    let link = |j: usize| limb.links.get(j).map_or_else(|| format!("link {j}"), |l| l.name.clone());
    let pad = |i: usize| {
        limb.contacts.get(i).map_or_else(|| format!("effector {i}"), |c| format!("{} effector", link(c.link)))
    };
    let n = r.config.contact_distances_m.len();
    let mut angles: Vec<Series> = Vec::new();
    for (j, &g) in goal.iter().enumerate() {
        angles.push((format!("{} q{j}", link(j)), col(&|t| t.q_rad[j]), colour(j), false));
        angles.push((format!("{} target (waypoint)", link(j)), col(&|t| t.target_rad[j]), colour(j), true));
        let shade = 60 + 40 * (j % 4) as u8;
        angles.push((
            format!("{} goal", link(j)),
            vec![(0.0, g), (t_end, g)],
            RGBColor(shade, shade, shade),
            true,
        ));
    }
    line_plot(&out.join("angles.png"), "Joint angles", "angle (rad)", &angles)?;
    let f_disc = r.config.mpc.f_discomfort_n;
    let mut forces: Vec<Series> = Vec::new();
    for i in 0..n {
        forces.push((format!("{}, normal", pad(i)), col(&|t| t.normal_force_n[i]), colour(i), false));
        forces.push((format!("{}, tangential", pad(i)), col(&|t| t.tangential_force_n[i]), colour(i), true));
    }
    forces.push(("f_discomfort".into(), vec![(0.0, f_disc), (t_end, f_disc)], RED, true));
    line_plot(
        &out.join("forces.png"),
        &format!("Contact forces on the {}", limb.name),
        "force (N)",
        &forces,
    )?;
    let mut slip: Vec<Series> =
        (0..n).map(|i| (pad(i), col(&|t| 100.0 * t.slip_m[i]), colour(i), false)).collect();
    slip.push(("limit 1.5 cm".into(), vec![(0.0, 1.5), (t_end, 1.5)], RED, true));
    line_plot(&out.join("slip.png"), "Slip of each effector along its link", "slip (cm)", &slip)?;
    plot_poses(r, &out.join("poses.png"))
}

/// The pose strip's view, m.
const VIEW_X: [f64; 2] = [-0.1, 1.1];
/// See [`VIEW_X`].
const VIEW_Y: [f64; 2] = [-0.3, 0.6];

/// A strip of leg-and-effector outlines through the trial, side by side.
fn plot_poses(r: &TrialResult, path: &Path) -> PlotResult {
    let n = r.snapshots.len().max(1);
    let root = BitMapBackend::new(path, (220 * n as u32, 200)).into_drawing_area();
    root.fill(&WHITE)?;
    let panels = root.split_evenly((1, n));
    for (panel, (t, outlines)) in panels.iter().zip(&r.snapshots) {
        let mut chart = ChartBuilder::on(panel)
            .caption(format!("t = {t:.0} s"), ("sans-serif", 14))
            .margin(4)
            .build_cartesian_2d(VIEW_X[0]..VIEW_X[1], VIEW_Y[0]..VIEW_Y[1])?;
        // The leg's platform, as the world has it, inside the view.
        let platform = r.config.world.leg_platform();
        let ([x0, x1], [y0, y1]) = (platform.range(0), platform.range(1));
        chart.draw_series(std::iter::once(Rectangle::new(
            [(x0.max(VIEW_X[0]), y0.max(VIEW_Y[0])), (x1.min(VIEW_X[1]), y1)],
            RGBColor(200, 80, 80).filled(),
        )))?;
        // The effectors' outlines come last, one per effector.
        let limb_outlines = outlines.len().saturating_sub(r.config.contact_distances_m.len());
        for (k, o) in outlines.iter().enumerate() {
            let color = if k < limb_outlines { RGBColor(60, 160, 90) } else { RGBColor(90, 90, 90) };
            let mut pts: Vec<(f64, f64)> = o.iter().map(|p| (p[0], p[1])).collect();
            if let Some(&first) = pts.first() {
                pts.push(first);
            }
            chart.draw_series(std::iter::once(Polygon::new(pts.clone(), color.mix(0.5).filled())))?;
            chart.draw_series(std::iter::once(PathElement::new(pts, color)))?;
        }
    }
    root.present()?;
    Ok(())
}

/// `--limb leg3d`: the spatial leg lifted in the 3D world
/// (`limb::sim3d::run_spatial_trial`); `--trial` reads a
/// `SpatialTrialConfig`, `--goal`/`--start` its joint coordinates,
/// `--stiffness` and `--mass-error` as for the planar leg.
fn run_3d(args: &Args) -> Result<bool, Box<dyn std::error::Error>> {
    use limb::sim3d::{SpatialTrialConfig, run_spatial_trial};
    if args.preset.is_some() || args.length_error.is_some() {
        return Err("--preset and --length-error are not offered for leg3d".into());
    }
    let mut cfg: SpatialTrialConfig = match &args.trial {
        Some(path) => {
            limb::sim::parse::from_value(read_doc(path)?).map_err(|e| format!("{}: {e}", path.display()))?
        }
        None => SpatialTrialConfig::default(),
    };
    for (what, given, into) in
        [("--goal", &args.goal, &mut cfg.q_goal_rad), ("--start", &args.start, &mut cfg.q_start_rad)]
    {
        if let Some(q) = given {
            if q.len() != 4 {
                return Err(format!(
                    "{what} needs 4 angles (hip flexion, abduction, rotation; knee), got {q:?}"
                )
                .into());
            }
            *into = q.clone();
        }
    }
    if let Some(s) = args.stiffness {
        cfg.world.effector.stiffness_n_per_m = s.values().0;
        cfg.world.effector.damping_ns_per_m = s.values().1;
    }
    if let Some(e) = args.mass_error {
        // The model is (1 + e) times the true leg: the world's leg is the
        // model's divided by that.
        cfg.world.mass_scale = 1.0 / (1.0 + e);
    }
    writable_dir(&args.out)?;
    say!(
        "Lifting the spatial leg from {:?} to {:?} rad (hip flexion, abduction, rotation; knee; K = {} N/m)",
        cfg.q_start_rad,
        cfg.q_goal_rad,
        cfg.world.effector.stiffness_n_per_m
    );
    let wall = std::time::Instant::now();
    let s = run_spatial_trial(&cfg)?;
    let wall_s = wall.elapsed().as_secs_f64();
    let opt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.2}"));
    say!("{:<28} {:>12}", "reached the goal", s.reached);
    say!("{:<28} {:>12}", "completed (lift, hold, return)", s.completed);
    let opt4 = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.4}"));
    say!("{:<28} {:>12}", "goal error (rad)", opt4(s.goal_error_rad));
    say!("{:<28} {:>12}", "lift time (s)", opt(s.lift_s));
    say!("{:<28} {:>12}", "return time (s)", opt(s.return_s));
    say!("{:<28} {:>12.2}", "peak normal force (N)", s.max_normal_force_n);
    say!("{:<28} {:>12}", "least normal force (N)", opt(s.min_normal_force_n));
    say!("{:<28} {:>12.2}", "largest slip (cm)", 100.0 * s.max_slip_m);
    say!("{:<28} {:>12}", "contact lost", s.contact_lost);
    if s.refused {
        say!("refused: no pad forces inside the controller's limits hold the model at the goal");
    }
    if let Some(e) = &s.safety_stop {
        say!("safety stop: {e:?}");
    }
    say!("{:<28} {:>12}", "steps by the active set", format!("{}/{}", s.active_set_steps, s.control_steps));
    say!(
        "simulated {:.1} s in {:.2} s of wall time ({:.0}x real time)",
        s.duration_s,
        wall_s,
        s.duration_s / wall_s
    );
    let path = args.out.join("summary3d.json");
    std::fs::write(&path, serde_json::to_string_pretty(&s)?)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    say!("wrote {}", path.display());
    Ok(s.reached && s.completed)
}
