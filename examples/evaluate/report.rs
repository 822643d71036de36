//! `docs/results.md` from the records. Every number in it is computed here
//! from the records, read from the configuration structs, or read from
//! `limb::sim::paper` (what the paper reports); nothing measured is typed in.

use std::fmt::Write as _;
use std::path::Path;

use limb::mpc::{MpcParams, Preset, SafetyEventKind};
use limb::sim::paper;
use limb::sim::study::TrialRecord;
use limb::sim::{TrialConfig, TrialStatus, WorldConfig};

use crate::faults::faults_section;
use crate::limbs::limbs_section;
use crate::plot::plot_fig4;
use crate::population::{References, population};
use crate::records::{distinct, failure_text, machine, mean_sd, of, of_goal, ok, presets};

type Res<T> = Result<T, Box<dyn std::error::Error>>;

/// Write `docs/results.md` and the Fig. 4 plots.
pub fn report(
    records: &[TrialRecord],
    out: &Path,
    worlds: &Path,
    study3d: &Path,
    references: &References<'_>,
) -> Res<()> {
    let ps = presets(records);
    let mut md = String::new();
    md.push_str("# Results: the paper's evaluation in this simulator\n\n");
    md.push_str("Regenerated from `out/evaluate/trials.jsonl` by\n\n");
    for p in &ps {
        writeln!(
            md,
            "    cargo run --release --example evaluate -- --study all --preset {} --report",
            p.name()
        )?;
    }
    md.push_str(
        "\n(each command adds its preset's records; the report shows every preset that has records). \
         Every number below is computed from the records, read from the configuration, or, where \
         marked *paper*, read from `limb_sim::paper` (what the paper reports).\n\n",
    );
    writeln!(
        md,
        "Every record below was made by build `{}` (`limb_sim::study::FINGERPRINT`: the crate's version and a \
         hash of the sources that define a trial); the report refuses records of two builds.\n",
        limb::sim::study::FINGERPRINT
    )?;
    for p in &ps {
        if let Ok(text) = std::fs::read_to_string(out.join(format!("run-{}.json", p.name()))) {
            let v: serde_json::Value = serde_json::from_str(&text)?;
            writeln!(
                md,
                "Wall time of the whole `{}` evaluation ({} trials, {} threads): **{:.1} s** on {}.\n",
                p.name(),
                v["trials"],
                v["threads"],
                v["wall_s"].as_f64().unwrap_or(f64::NAN),
                machine()
            )?;
        }
    }
    presets_section(&mut md)?;
    table_i(records, &ps, &mut md)?;
    table_i_30(records, &ps, &mut md)?;
    goal_study(records, &ps, &mut md)?;
    platform(records, &ps, &mut md)?;
    failures(records, &mut md)?;
    deviations(records, &ps, &mut md)?;
    population(records, out, references, &mut md)?;
    faults_section(records, &mut md);
    limbs_section(records, &ps, &mut md)?;
    crate::worlds::worlds_section(worlds, &mut md)?;
    crate::spatial::spatial_section(study3d, &mut md)?;
    std::fs::create_dir_all("docs")?;
    std::fs::write("docs/results.md", md)?;
    readme_headline(records, &ps)?;
    Ok(())
}

/// The README's headline table, between its `results:begin` and
/// `results:end` markers, from the records.
fn readme_headline(records: &[TrialRecord], ps: &[Preset]) -> Res<()> {
    let (begin, end) = ("<!-- results:begin -->", "<!-- results:end -->");
    let Ok(readme) = std::fs::read_to_string("README.md") else { return Ok(()) };
    let (Some(a), Some(b)) = (readme.find(begin), readme.find(end)) else { return Ok(()) };
    let mut t = String::from(
        "\n| | goal study | Table I (rows) | Goal 1 nominal: slip (cm) | R^2 | max force (N) |\n| --- | --- | --- | --- | --- | --- |\n",
    );
    let g1 = paper::TABLE_I[0];
    writeln!(
        t,
        "| *paper* | see Fig. 4 | {}/{} | {} (mean of 9) | {} | {} (mean max) |",
        paper::TABLE_I.iter().map(|r| r.successes).sum::<usize>(),
        paper::TABLE_I.len() * paper::TABLE_I_TRIALS,
        g1.slip_cm.0,
        g1.r2.0,
        g1.mean_max_force_n.0
    )?;
    for p in ps {
        let nominal = of(records, "robustness", *p).into_iter().find(|r| {
            r.trial.goal_label.as_deref() == Some(g1.label)
                && r.trial.config.model_mass_factor == 1.0
                && r.trial.config.model_length_factor == 1.0
                && r.trial.stiffness == Some(limb::sim::Stiffness::Medium)
        });
        let cell = |f: &dyn Fn(&limb::sim::TrialSummary) -> String| {
            nominal.and_then(|r| r.summary.as_ref().ok()).map_or("-".to_string(), f)
        };
        writeln!(
            t,
            "| `{}` | {} | {} | {} | {} | {} |",
            p.name(),
            count(records, "goals", *p),
            count(records, "robustness", *p),
            cell(&|s| format!("{:.3}", s.mean_slip_cm)),
            cell(&|s| s.r2.map_or("-".into(), |v| format!("{v:.4}"))),
            cell(&|s| format!("{:.1}", s.max_force_n[0].max(s.max_force_n[1])))
        )?;
    }
    let out = format!("{}{begin}{t}{}", &readme[..a], &readme[b..]);
    std::fs::write("README.md", out)?;
    Ok(())
}

/// What each preset sets, read from the structs.
fn presets_section(md: &mut String) -> Res<()> {
    md.push_str("## The presets\n\n");
    md.push_str(
        "`paper` is the paper's controller, unsupervised, with the paper's servoed effectors; `recommended` is \
         this project's, supervised (`limb_mpc::Preset`; the deviations from the paper: \"Every deviation from the \
         paper\" below).\n\n",
    );
    md.push_str("| setting | paper | recommended |\n| --- | --- | --- |\n");
    let [p, r] = Preset::ALL.map(|p| (p.mpc(), p.follower()));
    let row = |md: &mut String, name: &str, a: String, b: String| writeln!(md, "| {name} | {a} | {b} |");
    row(
        md,
        "linearisation (Eq. 17-19)",
        format!("{:?}", p.0.linearization),
        format!("{:?}", r.0.linearization),
    )?;
    row(
        md,
        "contact frames of the predicted pose",
        p.0.rotate_contact_frames.to_string(),
        r.0.rotate_contact_frames.to_string(),
    )?;
    row(md, "settling prediction", p.0.predict_settling.to_string(), r.0.predict_settling.to_string())?;
    row(
        md,
        "stability margin (N m/rad)",
        opt(p.0.min_stability_nm_per_rad),
        opt(r.0.min_stability_nm_per_rad),
    )?;
    row(md, "friction reserve", p.0.friction_reserve.to_string(), r.0.friction_reserve.to_string())?;
    row(md, "on QP failure", on_failure(&p.0), on_failure(&r.0))?;
    row(md, "follower advance", format!("{:?}", p.1.advance), format!("{:?}", r.1.advance))?;
    row(md, "follower integral gain", p.1.integral_gain.to_string(), r.1.integral_gain.to_string())?;
    md.push('\n');
    Ok(())
}

fn opt(v: Option<f64>) -> String {
    v.map_or("none".into(), |v| v.to_string())
}

fn on_failure(m: &MpcParams) -> String {
    if m.relax_on_failure { "relaxed QP".into() } else { "zero step".into() }
}

fn pm(v: &[f64], digits: usize) -> String {
    if v.is_empty() {
        return "-".into();
    }
    let (m, sd) = mean_sd(v);
    format!("{m:.digits$} +/- {sd:.digits$}")
}

/// Table I for each preset beside the paper's.
fn table_i(records: &[TrialRecord], ps: &[Preset], md: &mut String) -> Res<()> {
    let any = ps.iter().any(|p| !of(records, "robustness", *p).is_empty());
    if !any {
        return Ok(());
    }
    md.push_str("## Table I: robustness (Section V-B)\n\n");
    // Counting, from the records of the first preset that has them.
    if let Some(p) = ps.iter().find(|p| !of(records, "robustness", **p).is_empty()) {
        let rs: Vec<&TrialRecord> = of(records, "robustness", *p)
            .into_iter()
            .filter(|r| r.trial.goal_label.as_deref() == Some(paper::TABLE_I[0].label))
            .collect();
        writeln!(
            md,
            "Per goal, {} rows as in the paper (stiffness low/medium/high, modelled mass and length -15/0/+15%, \
             one factor at a time): the nominal configuration is in each of the three groups, and the simulator is \
             deterministic, so the rows are {} distinct configurations. Success is counted over the rows (as the \
             paper's) and over the distinct configurations; slip, R^2, forces and times are mean +/- sd over the \
             distinct configurations (over the rows the repeated nominal trial would deflate the sd). Max force per \
             trial is the larger of the two effectors'. The paper does not say whether its R^2 is over all trials or \
             the successful ones, so both are given. Lift and return times are over the successful trials.\n",
            rs.len(),
            distinct(&rs).len()
        )?;
    }
    md.push_str("| goal | source | success (rows) | success (distinct) | mean slip (cm) | R^2, all | R^2, successful | mean max force (N) | max max force (N) | lift (s) | return (s) |\n");
    md.push_str("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
    for row in paper::TABLE_I {
        writeln!(
            md,
            "| {} | *paper* | {}/{} | | {} +/- {} | {} +/- {} (not stated which) | | {} +/- {} | {} | | |",
            row.label,
            row.successes,
            paper::TABLE_I_TRIALS,
            row.slip_cm.0,
            row.slip_cm.1,
            row.r2.0,
            row.r2.1,
            row.mean_max_force_n.0,
            row.mean_max_force_n.1,
            row.max_max_force_n
        )?;
        for p in ps {
            let rs = of_goal(records, "robustness", *p, row.label);
            if rs.is_empty() {
                continue;
            }
            let d = distinct(&rs);
            let sums: Vec<_> = d.iter().filter_map(|r| r.summary.as_ref().ok()).collect();
            let succ: Vec<_> = d.iter().filter(|r| ok(r)).filter_map(|r| r.summary.as_ref().ok()).collect();
            let slip: Vec<f64> = sums.iter().map(|s| s.mean_slip_cm).collect();
            let r2: Vec<f64> = sums.iter().filter_map(|s| s.r2).collect();
            let r2_ok: Vec<f64> = succ.iter().filter_map(|s| s.r2).collect();
            let force: Vec<f64> = sums.iter().map(|s| s.max_force_n[0].max(s.max_force_n[1])).collect();
            let lift: Vec<f64> = succ.iter().filter_map(|s| s.lift_time_s).collect();
            let ret: Vec<f64> = succ.iter().filter_map(|s| s.return_time_s).collect();
            writeln!(
                md,
                "| {} | `{}` | {} | {} | {} | {} | {} | {:.2} | {} | {} |",
                row.label,
                p.name(),
                successes(&rs, &d),
                pm(&slip, 3),
                pm(&r2, 4),
                pm(&r2_ok, 4),
                pm(&force, 2),
                force.iter().copied().fold(0.0, f64::max),
                pm(&lift, 1),
                pm(&ret, 1)
            )?;
        }
    }
    writeln!(
        md,
        "\nThe paper's failures: {} (Goal 1) and {} (Goal 2).\n",
        paper::TABLE_I_FAILURES[0],
        paper::TABLE_I_FAILURES[1]
    )?;
    md.push_str("Per trial:\n\n| preset | trial | success | slip (cm) | R^2 | max force (N) | lift (s) | return (s) | budget (s) |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
    let opt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.1}"));
    for p in ps {
        for r in of(records, "robustness", *p) {
            if let Ok(s) = &r.summary {
                writeln!(
                    md,
                    "| {} | {} | {} | {:.3} | {} | {:.1} | {} | {} | {:.1} |",
                    p.name(),
                    r.trial.id,
                    s.success,
                    s.mean_slip_cm,
                    s.r2.map_or("-".to_string(), |v| format!("{v:.4}")),
                    s.max_force_n[0].max(s.max_force_n[1]),
                    opt(s.lift_time_s),
                    opt(s.return_time_s),
                    s.time_budget_s
                )?;
            }
        }
    }
    Ok(())
}

/// The two success cells of a Table I row: over the rows `rs` and over
/// their distinct configurations `d`.
fn successes(rs: &[&TrialRecord], d: &[&TrialRecord]) -> String {
    let n = |v: &[&TrialRecord]| v.iter().filter(|r| ok(r)).count();
    format!("{}/{} | {}/{}", n(rs), rs.len(), n(d), d.len())
}

/// Table I's design at twice the paper's model error
/// (`examples/studies/robustness30.toml`).
fn table_i_30(records: &[TrialRecord], ps: &[Preset], md: &mut String) -> Res<()> {
    let study = "robustness30";
    if !ps.iter().any(|p| !of(records, study, *p).is_empty()) {
        return Ok(());
    }
    md.push_str(
        "\n## Table I's design at +/-30% model error\n\n`examples/studies/robustness30.toml`: the rows of Table I \
         with the modelled mass and length off by -30/0/+30% instead of 15% (nothing is chosen on these trials). \
         Counted as Table I above.\n\n",
    );
    md.push_str("| goal | preset | success (rows) | success (distinct) | mean slip (cm) | mean max force (N) | max max force (N) | failed |\n| --- | --- | --- | --- | --- | --- | --- | --- |\n");
    for row in paper::TABLE_I {
        for p in ps {
            let rs = of_goal(records, study, *p, row.label);
            if rs.is_empty() {
                continue;
            }
            let d = distinct(&rs);
            let sums: Vec<_> = d.iter().filter_map(|r| r.summary.as_ref().ok()).collect();
            let slip: Vec<f64> = sums.iter().map(|s| s.mean_slip_cm).collect();
            let force: Vec<f64> = sums.iter().map(|s| s.max_force_n[0].max(s.max_force_n[1])).collect();
            let failed: Vec<String> =
                d.iter().filter(|r| !ok(r)).map(|r| format!("{}: {}", r.trial.id, failure_text(r))).collect();
            writeln!(
                md,
                "| {} | `{}` | {} | {} | {} | {:.2} | {} |",
                row.label,
                p.name(),
                successes(&rs, &d),
                pm(&slip, 3),
                pm(&force, 2),
                force.iter().copied().fold(0.0, f64::max),
                if failed.is_empty() { "-".to_string() } else { failed.join("; ") }
            )?;
        }
    }
    Ok(())
}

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
fn goal_study(records: &[TrialRecord], ps: &[Preset], md: &mut String) -> Res<()> {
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
        plot_fig4(&rs, &Path::new("docs").join(fig4_file(*p)), &title)?;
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
fn platform(records: &[TrialRecord], ps: &[Preset], md: &mut String) -> Res<()> {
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

/// Every failure of the goal and robustness studies.
fn failures(records: &[TrialRecord], md: &mut String) -> Res<()> {
    md.push_str("## Every failure: which criterion failed and when\n\n");
    let fails: Vec<&TrialRecord> = records
        .iter()
        .filter(|r| !ok(r) && (r.trial.study == "goals" || r.trial.study == "robustness"))
        .collect();
    if fails.is_empty() {
        md.push_str("None.\n");
    }
    for r in fails {
        writeln!(
            md,
            "- `{}` `{}/{}` goal {:?}: {}",
            r.trial.preset.name(),
            r.trial.study,
            r.trial.id,
            r.trial.config.goal_rad,
            failure_text(r)
        )?;
    }
    Ok(())
}

/// Successes of a study for a preset, as "n/N" (or "-").
fn count(records: &[TrialRecord], study: &str, p: Preset) -> String {
    let rs = of(records, study, p);
    if rs.is_empty() { "-".into() } else { format!("{}/{}", rs.iter().filter(|r| ok(r)).count(), rs.len()) }
}

/// Trials of the goal and robustness studies of a preset that ended by a
/// status matching `f`.
fn ended(records: &[TrialRecord], p: Preset, f: impl Fn(&TrialStatus) -> bool) -> usize {
    records
        .iter()
        .filter(|r| r.trial.preset == p && (r.trial.study == "goals" || r.trial.study == "robustness"))
        .filter(|r| r.summary.as_ref().is_ok_and(|s| f(&s.status)))
        .count()
}

/// Every deviation from the paper in one table, with its measured effect
/// where the records measure it.
fn deviations(records: &[TrialRecord], ps: &[Preset], md: &mut String) -> Res<()> {
    md.push_str("\n## Every deviation from the paper\n\n");
    md.push_str(
        "Between the paper and the `paper` preset: its controller and follower are the paper's (Eq. 17 with a \
         constant Jacobian, a zero step when the QP fails, one waypoint per tick), `f_break` 5 N on every limb, \
         and it runs unsupervised (`SafetyParams::observing`: the supervisor's events are recorded, none acts, \
         no reachability check), so that its trials end by the trial loop's own criteria alone, as the \
         paper's. What still differs:\n\n",
    );
    md.push_str("| item | paper | `paper` here | why | measured effect |\n| --- | --- | --- | --- | --- |\n");
    let by_preset = |study: &str| -> String {
        ps.iter()
            .map(|p| format!("`{}` {}", p.name(), count(records, study, *p)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let rec = Preset::Recommended.mpc();
    let rf = Preset::Recommended.follower();
    let world = WorldConfig::default();
    let stops = |p: Preset| {
        ended(records, p, |s| matches!(s, TrialStatus::SafetyStop { .. } | TrialStatus::Refused { .. }))
    };
    let timeouts = |p: Preset| {
        ended(records, p, |s| {
            matches!(s, TrialStatus::TimedOut)
                || matches!(s, TrialStatus::SafetyStop { event: SafetyEventKind::MoveTimeout { .. }, .. })
        })
    };
    let per = |f: &dyn Fn(Preset) -> usize| -> String {
        ps.iter().map(|p| format!("`{}` {}", p.name(), f(*p))).collect::<Vec<_>>().join(", ")
    };
    let pt = TrialConfig::for_preset(Preset::Paper);
    let hip = limb::model::description::LEG_HIP_RANGE_RAD;
    let knee = limb::model::description::LEG_KNEE_RANGE_RAD;
    let rows: Vec<[String; 5]> = vec![
        [
            "QP solver".into(),
            "OpenOpt with cvxopt (the authors' code)".into(),
            "a warm-started active-set method, Clarabel behind it".into(),
            "pure Rust, fast enough for any control loop".into(),
            "none expected: the same QP's optimum (tested against a second solver, crates/limb-mpc/tests)".into(),
        ],
        [
            "effector rotation".into(),
            "actively rotated to keep contact (the authors' code: a joint servo)".into(),
            format!("{:?} (a velocity servo; the paper gives no gain)", pt.world.effector.rotation),
            "the paper's effectors, as near as a planar world has them".into(),
            "docs/effector_rotation.md (`cargo run --release --example compare_rotation`)".into(),
        ],
        [
            "joint limits".into(),
            "the knee's -0.01 rad (Section V-A); no hip limits given".into(),
            format!("hip {hip:?} rad, knee {knee:?} rad (the authors' code)"),
            "the text gives only the knee's upper limit".into(),
            "not measured".into(),
        ],
        [
            "limb radii".into(),
            "named in the gravity and Jacobian terms, no values given".into(),
            format!(
                "thigh {} m, shank {} m (the authors' code)",
                limb::model::params::LEG_THIGH_RADIUS_M,
                limb::model::params::LEG_SHANK_RADIUS_M
            ),
            "the text gives none".into(),
            "not measured".into(),
        ],
        [
            "force sensing".into(),
            "the contact forces of the simulator".into(),
            format!(
                "the contact solver's impulses over dt, averaged over {} physics steps (`WorldConfig::force_smoothing_steps`; the authors' code smoothed over 20 samples)",
                world.force_smoothing_steps
            ),
            "Rapier's per-step impulses are noisy".into(),
            "not measured".into(),
        ],
        [
            "timeout".into(),
            "none given".into(),
            format!(
                "{} s per trial; the authors' code's {} s per movement is recorded by the observing supervisor, not acted on",
                pt.timeout_s,
                paper::AUTHORS_MOVE_TIMEOUT_S
            ),
            "the trial limit only bounds the run".into(),
            format!("trials ended by a timeout: {}", per(&timeouts)),
        ],
        [
            "hold at the goal".into(),
            "\"hold the goal configuration\" (Fig. 3), for how long not given".into(),
            format!("{} s (the authors' code)", pt.hold_s),
            "the text gives none".into(),
            "not measured".into(),
        ],
        [
            "start state".into(),
            "the actual leg's start pose".into(),
            "placed with the model's normal-only support at the start pose, then the controller settles it there".into(),
            "the world's leg is not the model".into(),
            "not measured".into(),
        ],
        [
            "goal grid".into(),
            "25 goals shown in Fig. 4 only".into(),
            "a reconstruction (examples/studies/goals.toml)".into(),
            "the text does not list the goals".into(),
            "see Fig. 4 and Platform height".into(),
        ],
        [
            "platform height".into(),
            "not given".into(),
            format!("top at {} m", world.leg_platform_top_m),
            "chosen with the grid".into(),
            "see Platform height".into(),
        ],
        [
            "simulator and ragdoll".into(),
            format!("{}, the authors' ragdoll", paper::SIMULATOR),
            "Rapier 2D, a planar ragdoll with the paper's link lengths and masses".into(),
            "a pure-Rust world that builds with cargo".into(),
            "another engine: see Worlds".into(),
        ],
        [
            "counting".into(),
            format!("{} trials per goal, the nominal one in each group", paper::TABLE_I_TRIALS),
            "success over the rows and over distinct configurations; statistics over distinct configurations".into(),
            "a deterministic simulator runs a repeated configuration once".into(),
            "Table I, both columns".into(),
        ],
    ];
    for r in rows {
        writeln!(md, "| {} | {} | {} | {} | {} |", r[0], r[1], r[2], r[3], r[4])?;
    }
    writeln!(
        md,
        "\n`recommended` differs from `paper` in the settings of the presets table (`{:?}` linearisation, rotated \
         contact frames, settling prediction, stability margin {} N m/rad, friction reserve {}, relaxed QP on failure; \
         follower {:?} with integral gain {}), the limbs' own `f_break`, this project's supervisor acting on every \
         check (contact, slip, force, joint limits, mismatch, external moment, stability, stall, sensors, \
         reachability) and passive effectors against a damper of {} N m s/rad. Goal study {}; Table I {}; goal and \
         robustness trials ended by a safety stop or refusal: {}. Its stability margin and friction reserve, and the \
         supervisor's measured limits, are chosen on tuning sets (docs/controller_tuning.md, \
         docs/safety_tuning.md), not on these trials.",
        rec.linearization,
        opt(rec.min_stability_nm_per_rad),
        rec.friction_reserve,
        rf.advance,
        rf.integral_gain,
        world.effector.rotational_damping_nms_per_rad,
        by_preset("goals"),
        by_preset("robustness"),
        per(&stops)
    )?;
    Ok(())
}
