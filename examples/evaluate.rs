//! The paper's evaluation: the Fig. 4 goal study (25 goals) and the Table I
//! robustness study (Goals 1 and 2, nine trials each), in parallel and
//! resumable, with a report.
//!
//! `cargo run --release --example evaluate -- --study all --report`

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Parser, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use limb::sim::study::{MAX_THREADS, StudyFile, StudyTrial, TrialRecord, read_records, run_missing};
use plotters::prelude::*;

#[path = "common/font.rs"]
mod font;
#[path = "common/out.rs"]
#[macro_use]
mod out;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Which {
    Goals,
    Robustness,
    /// The fault study of the supervisor (examples/studies/faults.toml).
    Faults,
    All,
}

/// Run the paper's evaluation in the simulator.
#[derive(Debug, Parser)]
#[command(name = "evaluate", version)]
struct Args {
    /// Which built-in study (examples/studies/*.toml) to run.
    #[arg(long, value_enum, default_value = "all")]
    study: Which,
    /// Run this study file instead (a copy of one in examples/studies/).
    #[arg(long)]
    study_file: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Output directory: trials.jsonl (appended per trial) and run.json.
    #[arg(long, default_value = "out/evaluate")]
    out: PathBuf,
    /// Regenerate docs/results.md and docs/fig4_goals.png from the records.
    #[arg(long)]
    report: bool,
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

fn studies_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/studies")
}

fn load(path: &Path) -> Result<StudyFile, Box<dyn std::error::Error>> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(StudyFile::from_toml(&text).map_err(|e| format!("{}: {e}", path.display()))?)
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let args = Args::parse();
    let files: Vec<PathBuf> = match (&args.study_file, args.study) {
        (Some(f), _) => vec![f.clone()],
        (None, Which::Goals) => vec![studies_dir().join("goals.toml")],
        (None, Which::Robustness) => vec![studies_dir().join("robustness.toml")],
        (None, Which::Faults) => vec![studies_dir().join("faults.toml")],
        (None, Which::All) => vec![
            studies_dir().join("goals.toml"),
            studies_dir().join("robustness.toml"),
            studies_dir().join("faults.toml"),
        ],
    };
    let mut trials: Vec<StudyTrial> = Vec::new();
    for f in &files {
        trials.extend(load(f)?.trials());
    }
    let threads = args.threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if !(1..=MAX_THREADS).contains(&threads) {
        return Err(format!("--threads must be 1 to {MAX_THREADS}, got {threads}").into());
    }
    std::fs::create_dir_all(&args.out).map_err(|e| format!("--out {}: {e}", args.out.display()))?;
    let jsonl = args.out.join("trials.jsonl");
    std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&jsonl)
        .map_err(|e| format!("--out {}: cannot write {}: {e}", args.out.display(), jsonl.display()))?;
    let before = read_records(&jsonl)?.len();
    let bar = ProgressBar::new(trials.len() as u64);
    bar.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} trials {elapsed_precise} {msg}")?);
    let done_already: std::collections::HashSet<String> =
        read_records(&jsonl)?.into_iter().map(|r| r.key).collect();
    bar.set_position(trials.iter().filter(|t| done_already.contains(&t.key())).count() as u64);
    let start = Instant::now();
    let ran = run_missing(&trials, &jsonl, threads, |r| {
        bar.inc(1);
        bar.set_message(format!(
            "{} {}",
            r.trial.id,
            if r.summary.as_ref().is_ok_and(|s| s.success) { "ok" } else { "FAILED" }
        ));
    })?;
    bar.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();
    say!(
        "{} trials: {} were already in {} ({} records before), {} run now in {:.1} s on {} threads",
        trials.len(),
        trials.len() - ran.len(),
        jsonl.display(),
        before,
        ran.len(),
        wall,
        threads
    );
    if ran.len() == trials.len() {
        let run = serde_json::json!({ "trials": ran.len(), "wall_s": wall, "threads": threads });
        std::fs::write(args.out.join("run.json"), serde_json::to_string_pretty(&run)?)?;
    }
    // In the studies' own order (the file's order is the order the threads
    // finished in), so that the report does not change with scheduling.
    let order: std::collections::HashMap<(String, String), usize> =
        trials.iter().enumerate().map(|(k, t)| ((t.study.clone(), t.id.clone()), k)).collect();
    let mut records = read_records(&jsonl)?;
    records.sort_by_key(|r| {
        order.get(&(r.trial.study.clone(), r.trial.id.clone())).copied().unwrap_or(usize::MAX)
    });
    print_summary(&records);
    if args.report {
        report(&records, &args.out)?;
        say!("wrote docs/results.md and docs/fig4_goals.png");
    }
    Ok(())
}

fn ok(r: &TrialRecord) -> bool {
    r.summary.as_ref().is_ok_and(|s| s.success)
}

fn print_summary(records: &[TrialRecord]) {
    for study in ["goals", "robustness", "faults"] {
        let rs: Vec<&TrialRecord> = records.iter().filter(|r| r.trial.study == study).collect();
        if !rs.is_empty() {
            let what = if study == "faults" {
                "reached their goal (the fault criteria: docs/results.md, \"Faults\")"
            } else {
                "succeeded"
            };
            say!("{study}: {}/{} {what}", rs.iter().filter(|r| ok(r)).count(), rs.len());
        }
    }
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 { v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0) } else { 0.0 };
    (m, var.sqrt())
}

fn failure_text(r: &TrialRecord) -> String {
    match &r.summary {
        Ok(s) if s.stability_limited_steps > 0 => format!(
            "{} ({} of its controller steps held at the stability limit)",
            s.failure.clone().unwrap_or_default(),
            s.stability_limited_steps
        ),
        Ok(s) => s.failure.clone().unwrap_or_default(),
        Err(e) => format!("error: {e}"),
    }
}

fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let n = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!("{n} cores (`nproc` = {n}), {cpu}")
}

fn report(records: &[TrialRecord], out: &Path) -> Result<(), Box<dyn std::error::Error>> {
    let mut md = String::new();
    md.push_str("# Results: the paper's evaluation in this simulator\n\n");
    md.push_str("Regenerated by `cargo run --release --example evaluate -- --study all --report` ");
    md.push_str("from `out/evaluate/trials.jsonl`. Controller: `MpcParams::recommended()` (see `docs/controller.md`); ");
    md.push_str("world: `WorldConfig::default()` (impulse joints, 1 kHz, controller at 3 Hz).\n\n");
    if let Ok(text) = std::fs::read_to_string(out.join("run.json")) {
        let v: serde_json::Value = serde_json::from_str(&text)?;
        md.push_str(&format!(
            "Wall time of the whole evaluation ({} trials, {} threads): **{:.1} s** on {}.\n\n",
            v["trials"],
            v["threads"],
            v["wall_s"].as_f64().unwrap_or(f64::NAN),
            machine()
        ));
    }
    // Table I.
    md.push_str("## Table I: robustness (Section V-B)\n\n");
    md.push_str("Nine trials per goal: stiffness low/medium/high, modelled mass -15/0/+15%, modelled length -15/0/+15%, ");
    md.push_str("one factor at a time (the nominal trial appears in each group). Slip, R^2 and force over all nine trials (mean +/- sd); ");
    md.push_str("max force per trial is the larger of the two effectors'. The paper does not say whether its R^2 is over all trials ");
    md.push_str("or the successful ones (Section IV-E), so both are given; a failed trial's R^2 covers only its partial movement.\n\n");
    md.push_str("| goal | | success | mean slip (cm) | R^2, all trials | R^2, successful trials | mean max force (N) | max max force (N) |\n| --- | --- | --- | --- | --- | --- | --- | --- |\n");
    let paper = [
        ("goal1", "8/9", "0.51 +/- 0.098", "0.993 +/- 0.005", "91.996 +/- 10.891", "105.025"),
        ("goal2", "8/9", "0.374 +/- 0.120", "0.998 +/- 0.004", "102.927 +/- 2.121", "105.240"),
    ];
    for (label, ps, pslip, pr2, pf, pmf) in paper {
        let rs: Vec<&TrialRecord> = records
            .iter()
            .filter(|r| r.trial.study == "robustness" && r.trial.goal_label.as_deref() == Some(label))
            .collect();
        if rs.is_empty() {
            continue;
        }
        let sums: Vec<_> = rs.iter().filter_map(|r| r.summary.as_ref().ok()).collect();
        let slip: Vec<f64> = sums.iter().map(|s| s.mean_slip_cm).collect();
        let r2: Vec<f64> = sums.iter().filter_map(|s| s.r2).collect();
        let force: Vec<f64> = sums.iter().map(|s| s.max_force_n[0].max(s.max_force_n[1])).collect();
        let (sm, ss) = mean_sd(&slip);
        let (rm, rsd) = mean_sd(&r2);
        let r2_ok: Vec<f64> =
            rs.iter().filter(|r| ok(r)).filter_map(|r| r.summary.as_ref().ok().and_then(|s| s.r2)).collect();
        let (rom, rosd) = mean_sd(&r2_ok);
        let (fm, fsd) = mean_sd(&force);
        let fmax = force.iter().copied().fold(0.0, f64::max);
        let n_ok = rs.iter().filter(|r| ok(r)).count();
        md.push_str(&format!(
            "| {label} | ours | {n_ok}/{} | {sm:.3} +/- {ss:.3} | {rm:.4} +/- {rsd:.4} | {rom:.4} +/- {rosd:.4} | {fm:.2} +/- {fsd:.2} | {fmax:.2} |\n",
            rs.len()
        ));
        md.push_str(&format!(
            "| {label} | paper | {ps} | {pslip} | {pr2} (not stated which) | | {pf} | {pmf} |\n"
        ));
    }
    md.push_str("\nPer trial:\n\n| trial | success | slip (cm) | R^2 | max force (N) | lift (s) | return (s) | budget (s) |\n| --- | --- | --- | --- | --- | --- | --- | --- |\n");
    let opt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.1}"));
    for r in records.iter().filter(|r| r.trial.study == "robustness") {
        if let Ok(s) = &r.summary {
            md.push_str(&format!(
                "| {} | {} | {:.3} | {} | {:.1} | {} | {} | {:.1} |\n",
                r.trial.id,
                s.success,
                s.mean_slip_cm,
                s.r2.map_or("-".to_string(), |v| format!("{v:.4}")),
                s.max_force_n[0].max(s.max_force_n[1]),
                opt(s.lift_time_s),
                opt(s.return_time_s),
                s.time_budget_s
            ));
        }
    }
    // Fig. 4.
    let goals: Vec<&TrialRecord> = records.iter().filter(|r| r.trial.study == "goals").collect();
    if !goals.is_empty() {
        plot_fig4(&goals, Path::new("docs/fig4_goals.png"))?;
        md.push_str(&format!(
            "\n## Fig. 4: goal study (Section V-A)\n\n{}/{} goals succeeded (the paper: 20/25, failing at thigh goals 0.157 rad, the platform blocking the shank, and three at 0.314 rad).\n\n![goal study](fig4_goals.png)\n\n",
            goals.iter().filter(|r| ok(r)).count(),
            goals.len()
        ));
    }
    // Failures.
    md.push_str("## Every failure: which criterion failed and when\n\n");
    let fails: Vec<&TrialRecord> = records.iter().filter(|r| !ok(r)).collect();
    if fails.is_empty() {
        md.push_str("None.\n");
    }
    for r in fails {
        md.push_str(&format!(
            "- `{}/{}` goal {:?}: {}\n",
            r.trial.study,
            r.trial.id,
            r.trial.config.goal_rad,
            failure_text(r)
        ));
    }
    md.push_str(WHY);
    faults_section(records, &mut md);
    std::fs::create_dir_all("docs")?;
    std::fs::write("docs/results.md", md)?;
    Ok(())
}

/// What is measured about the differences from the paper (kept with the
/// generator so that the report says it every time it is regenerated).
const WHY: &str = "
## Where the results differ from the paper, as far as measured

- **Goal 1, K = 500 N/m** (the paper's only Goal-1 failure too): the trial stalls short of the goal and times out.
  With the ragdoll's masses and centres of mass in the limb model, the exact matrix of Eq. 16 at Goal 1 under
  normal-only support has eigenvalues 108.0 and -2.4 N m/rad at K = 500 N/m (4.2 at K = 1000): the pose is not
  statically stable on the two effectors at low stiffness, and on the controller's own model no forces inside
  the friction cone and the normal-force bounds make it stable (`crates/limb-mpc/tests/closed_loop.rs`,
  `goal_1_at_low_stiffness_cannot_be_held_inside_the_cone`). The stability constraint of `recommended()`
  (`min_stability_nm_per_rad` = 3) holds the leg near q = [0.640, 0.271] from about t = 25 s to the timeout, both
  friction constraints and the stability row active, instead of letting it run away.
- **Goal 1, modelled length +15%** now succeeds. Until 2026-12-13 it stalled 0.03 rad short of the shank goal
  with both friction constraints active: the controller re-estimated each contact's distance by projecting the
  measured contact on the *model's* links, and with the thigh 15% too long the shank contact came out ~7 cm from
  the model's knee instead of 0.198 m. With `estimate_contacts` off (now the default) the same trial reaches the
  goal (R^2 0.993); raising mu to 0.25 with the estimate on had not helped.
- **Goal 2** succeeds in all nine trials, where the paper failed with length +15%.
- **Slip and forces** are lower than the paper's (slip below 0.5 cm in every trial against the paper's means of 0.37-0.51 cm; max
  forces 72-102 N against 92-105 N). Not analysed further; the ragdoll, the contact model and the simulator differ
  from the authors' Gazebo set-up.
- **R^2** is at least 0.98 in every completed robustness trial (at least 0.979 in the goal study). Over all nine Goal-1 trials the mean is pulled down by the
  failed K = 500 trial's partial movement (R^2 0.17); over the successful trials it is within the
  paper's range or above it for both goals.
- **Goal study**, [0.157, -0.6]: the shank stops near -0.58 rad and its effector loses contact. With the thigh at
  0.17 rad the ankle is at y = 0.43 sin 0.17 + 0.41 sin(-0.58) = -0.15 m and the foot's heel about 0.05 m lower,
  on the platform (top at -0.20 m): the platform takes the shank's load, as in the paper's failures at low thigh
  goals (computed from the logged angles and the world's geometry, not from a logged contact).
- **Goal study**, [0.785, 0.6] now succeeds. Without the stability constraint (before 2026-12-13) the shank ran
  away upward near the end of the lift (0.63 to 0.78 rad in 2.0 s) while the thigh descended, until the knee
  reached the ragdoll's hyperextension limit (`q_s - q_t` = +0.05 rad at t = 19.6 s). With the constraint
  (active on 42 of the trial's 101 ticks) it reaches the goal; with a margin of 4 N m/rad or more that goal's
  own stability is below the margin and the trial stalls short of it (`RECOMMENDED_MIN_STABILITY_NM_PER_RAD`).
- **Controller**: the trials use `MpcParams::recommended()`, not the paper's form: with the paper's form Goal 1
  overshoots into the knee limit (`docs/controller.md`).
";

fn plot_fig4(goals: &[&TrialRecord], path: &Path) -> Result<(), Box<dyn std::error::Error>> {
    font::register_font()?;
    let root = BitMapBackend::new(path, (800, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption("Goal study: thigh goal against shank goal", ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(-0.7..0.9, 0.05..0.9)?;
    chart
        .configure_mesh()
        .x_desc("shank goal q_s (rad)")
        .y_desc("thigh goal q_t (rad)")
        .label_style(("sans-serif", 14))
        .draw()?;
    // Hyperextension: q_s - q_t > -0.01, to the right of q_s = q_t - 0.01.
    chart
        .draw_series(LineSeries::new([(0.05 - 0.01, 0.05), (0.9 - 0.01, 0.9)], RED.stroke_width(2)))?
        .label("hyperextension: q_s = q_t - 0.01")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], RED));
    let pts = |f: bool| {
        goals
            .iter()
            .filter(move |r| ok(r) == f)
            .map(|r| (r.trial.config.goal_rad[1], r.trial.config.goal_rad[0]))
            .collect::<Vec<_>>()
    };
    chart
        .draw_series(pts(true).into_iter().map(|p| Circle::new(p, 7, BLUE.stroke_width(2))))?
        .label("success")
        .legend(|(x, y)| Circle::new((x + 9, y), 5, BLUE.stroke_width(2)));
    chart
        .draw_series(pts(false).into_iter().map(|p| Cross::new(p, 7, RED.stroke_width(2))))?
        .label("failure")
        .legend(|(x, y)| Cross::new((x + 9, y), 5, RED.stroke_width(2)));
    for (name, g) in [("Goal 1", limb::sim::trial::GOAL_1), ("Goal 2", limb::sim::trial::GOAL_2)] {
        let (x, y) = (g[1], g[0]);
        chart.draw_series(std::iter::once(Rectangle::new(
            [(x - 0.04, y - 0.03), (x + 0.04, y + 0.03)],
            BLACK.stroke_width(1),
        )))?;
        chart.draw_series(std::iter::once(Text::new(name, (x + 0.05, y + 0.035), ("sans-serif", 14))))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()?;
    root.present()?;
    Ok(())
}

/// The fault study (issue 13): what tripped, when, the peak normal force and
/// where the leg came to rest, from the records.
fn faults_section(records: &[TrialRecord], md: &mut String) {
    let rs: Vec<&TrialRecord> = records.iter().filter(|r| r.trial.study == "faults").collect();
    if rs.is_empty() {
        return;
    }
    md.push_str("\n## Faults: the supervisor on injected faults\n\n");
    md.push_str(
        "`examples/studies/faults.toml`, run by `limb_mpc::Supervisor` with the default `SafetyParams` ",
    );
    md.push_str(
        "(docs/safety_tuning.md says how its measured limits were chosen, on another set of trials). ",
    );
    md.push_str(
        "Onset (`TrialSummary::fault_onset_s`) is the start of the fault's window, 0 for a bias or noise present from the start, and for the heel obstacle the first tick the block bears 5 N (`contact_min_normal_n`, the force at which a contact counts) of the leg; the heavier leg has none. ",
    );
    md.push_str(
        "Criteria of issue 13: no measured normal force above its limit (150 N) + 5 N; never both contacts lost (both true normal forces below `contact_min_normal_n` at once); the fault answered within 1 s of its onset; the leg at rest at the end. ",
    );
    md.push_str(
        "A fault is *answered* by an event within 1 s of its onset, or *absorbed* when the task completed by the paper's criteria with the other three criteria held (a fault that needs no response; the report says which).\n\n",
    );
    md.push_str("| trial | onset (s) | first event | at (s) | after onset (s) | peak normal force (N) | both contacts lost | at rest | final pose (rad) | goal reached | answered | criteria met |\n");
    md.push_str("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
    let limit = limb::mpc::MpcParams::recommended().f_discomfort_n + 5.0;
    let (mut met, mut total) = (0, 0);
    for r in rs {
        let Ok(s) = &r.summary else {
            md.push_str(&format!(
                "| {} | error: {} | | | | | | | | | | |\n",
                r.trial.id,
                r.summary.as_ref().err().map_or("", |e| e)
            ));
            continue;
        };
        let onset = s.fault_onset_s;
        let first = s.events.first();
        let peak = s.max_normal_force_n[0].max(s.max_normal_force_n[1]);
        let after = match (first, onset) {
            (Some(e), Some(o)) => Some(e.t_s - o),
            _ => None,
        };
        let safe = peak <= limit && s.both_contacts_lost_s.is_none() && s.at_rest;
        let answered = match (after, onset) {
            (Some(a), _) if (0.0..=1.0).contains(&a) => "event",
            _ if s.success && safe => "absorbed",
            (_, None) if first.is_some() => "event (no onset)",
            _ => "**no**",
        };
        let ok = safe && (answered == "event" || answered == "absorbed");
        total += 1;
        met += usize::from(ok);
        md.push_str(&format!(
            "| {} | {} | {} | {} | {} | {:.1} | {} | {} | [{:.3}, {:.3}] | {} | {} | {} |\n",
            r.trial.id,
            onset.map_or("-".to_string(), |o| format!("{o:.2}")),
            first.map_or("none".to_string(), |e| e.kind.name().to_string()),
            first.map_or("-".to_string(), |e| format!("{:.2}", e.t_s)),
            after.map_or("-".to_string(), |a| format!("{a:.2}")),
            peak,
            s.both_contacts_lost_s.map_or("no".to_string(), |t| format!("**yes** (t = {t:.2} s)")),
            s.at_rest,
            s.final_q_rad[0],
            s.final_q_rad[1],
            s.success,
            answered,
            if ok { "yes" } else { "**no**" },
        ));
    }
    md.push_str(&format!("\n{met} of {total} fault trials meet the criteria.\n"));
    bias_section(md);
}

/// Why a force bias present from the start is absorbed rather than detected:
/// at the start pose, the joint moments that a +10 N bias on both normal
/// channels adds to `J^T f` are of the size of the gravity error of a model
/// whose mass is off by the paper's 15% (computed here from the model).
fn bias_section(md: &mut String) {
    let model = limb::model::LimbModel::leg();
    let q = limb::model::Vector::from_row_slice(&[0.2, -0.1]);
    let (Ok(jac), Ok(g)) = (model.contact_jacobian(&q), model.gravity(&q)) else { return };
    let bias = limb::model::Vector::from_row_slice(&[0.0, 10.0, 0.0, 10.0]);
    let tau_bias = jac.transpose() * bias;
    let tau_mass = 0.15 * g;
    md.push_str(&format!(
        "\nA force bias present from the start has no onset to see: the external-moment check compares with a baseline that already holds it, and the check against the model alone cannot tell a bias from a wrong model. At the start pose [0.2, -0.1] rad the +10 N bias adds [{:.1}, {:.1}] N m to `J^T f` (hip, knee), where a model 15% too light in mass (the paper's model error) is off by [{:.1}, {:.1}] N m. A bias is absorbed like a mass error; telling them apart needs a tare before contact, which the supervisor does not see.\n",
        tau_bias[0], tau_bias[1], tau_mass[0].abs(), tau_mass[1].abs()
    ));
}
