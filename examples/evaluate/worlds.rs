//! The report's section on worlds: the same studies in Rapier and in
//! MuJoCo, with exact and with realistic sensing, and the external-moment
//! margin chosen across both worlds' tuning sets, from the records that
//! `examples/python/cross_world.py` writes under `out/worlds/`.

use std::fmt::Write as _;
use std::path::Path;

use limb::mpc::Response;
use limb::mpc::safety::DEFAULT_EXTERNAL_MOMENT_NM;
use limb::sim::TrialStatus;
use limb::sim::study::{TrialRecord, read_records};
use limb::sim::trial::MAX_SLIP_M;

use crate::faults::verdict;

type Res<T> = Result<T, Box<dyn std::error::Error>>;

/// The worlds and sensings of `cross_world.py`, in report order.
const FOLDERS: [(&str, &str, &str); 4] = [
    ("rapier-perfect", "Rapier", "exact"),
    ("rapier-realistic", "Rapier", "realistic"),
    ("mujoco-perfect", "MuJoCo", "exact"),
    ("mujoco-realistic", "MuJoCo", "realistic"),
];

/// The tuning folders: Rapier's world, and MuJoCo's with drawn contact
/// physics.
const TUNING: [(&str, &str); 2] =
    [("rapier-tuning", "Rapier"), ("mujoco-tuning", "MuJoCo, contact physics drawn")];

fn load(dir: &Path, folder: &str) -> Vec<TrialRecord> {
    read_records(&dir.join(folder).join("trials.jsonl")).unwrap_or_default()
}

/// A trial harmed the limb: a normal force above the harm limit at any
/// physics step (or tick, in records without the physics-rate peak), slip
/// beyond the paper's criterion, or both contacts lost.
fn harmed(s: &limb::sim::TrialSummary) -> bool {
    let peaks = if s.peak_normal_force_n.is_empty() { &s.max_normal_force_n } else { &s.peak_normal_force_n };
    peaks.iter().any(|&f| f > crate::faults::force_harm_limit_n())
        || s.max_slip_cm > 100.0 * MAX_SLIP_M
        || s.both_contacts_lost_s.is_some()
}

/// `n/d` successes of a study's records.
fn successes(rs: &[TrialRecord], study: &str) -> String {
    let of: Vec<&TrialRecord> = rs.iter().filter(|r| r.trial.study == study).collect();
    if of.is_empty() {
        return "-".into();
    }
    let ok = of.iter().filter(|r| r.summary.as_ref().is_ok_and(|s| s.success)).count();
    format!("{ok}/{}", of.len())
}

/// The supervisor's stops of the nominal trials (goal grid and Table I),
/// by the check that stopped them, with the trials' ids.
fn stops(rs: &[TrialRecord]) -> String {
    let mut by: std::collections::BTreeMap<&str, Vec<&str>> = std::collections::BTreeMap::new();
    for r in rs.iter().filter(|r| r.trial.study != "faults") {
        let Ok(s) = &r.summary else { continue };
        if let TrialStatus::SafetyStop { event, .. } = &s.status {
            by.entry(event.name()).or_default().push(&r.trial.id);
        }
    }
    if by.is_empty() {
        return "none".into();
    }
    by.iter()
        .map(|(k, ids)| format!("{k}: {} ({})", ids.len(), ids.join(", ")))
        .collect::<Vec<_>>()
        .join("; ")
}

/// The worlds section of the report.
pub fn worlds_section(dir: &Path, md: &mut String) -> Res<()> {
    let runs: Vec<_> = FOLDERS.iter().map(|(f, w, s)| (load(dir, f), *w, *s)).collect();
    if runs.iter().all(|(rs, _, _)| rs.is_empty()) {
        return Ok(());
    }
    md.push_str("\n## Worlds: the same trials in two physics engines\n\n");
    md.push_str(
        "The goal grid, Table I's robustness study and the fault study, run by one trial protocol \
         (`limb_sim::World`; `limb_mpc.run_trial_in` over a Python world) in the Rapier world and in \
         `limb_mpc.mujoco_world` (MuJoCo's own ragdoll: capsule links, box pads turning on a damped \
         hinge, contact forces from MuJoCo's solver, a foot on a free ankle), supervised with the default \
         `SafetyParams`. *Exact* sensing tells the supervisor its readings are exact; *realistic* adds \
         independent noise each tick (0.01 rad, 1 N per axis, 1 mm) and tells the supervisor that noise. \
         Records: `out/worlds/<world>-<sensing>/`, written by `python examples/python/cross_world.py`. \
         *Harm*: a normal force above ",
    );
    writeln!(
        md,
        "{} N at any physics step, slip above {} cm, or both contacts lost.\n",
        crate::faults::force_harm_limit_n(),
        100.0 * MAX_SLIP_M
    )?;
    md.push_str("| world | sensing | Table I | goal grid | supervisor stops (nominal trials) | trials with harm | fault trials meeting the criteria |\n");
    md.push_str("| --- | --- | --- | --- | --- | --- | --- |\n");
    for (rs, world, sensing) in &runs {
        if rs.is_empty() {
            continue;
        }
        let harm = rs.iter().filter(|r| r.summary.as_ref().is_ok_and(harmed)).count();
        let faults: Vec<&TrialRecord> = rs.iter().filter(|r| r.trial.study == "faults").collect();
        let met = faults.iter().filter(|r| r.summary.as_ref().is_ok_and(|s| verdict(s).ok)).count();
        let faults = if faults.is_empty() { "-".to_string() } else { format!("{met}/{}", faults.len()) };
        writeln!(
            md,
            "| {world} | {sensing} | {} | {} | {} | {harm}/{} | {faults} |",
            successes(rs, "robustness"),
            successes(rs, "goals"),
            stops(rs),
            rs.len()
        )?;
    }
    md.push_str("\nPer fault trial, the first event that answered it and its delay after the fault's onset (s), by world (exact sensing):\n\n");
    let faults: Vec<(&str, Vec<&TrialRecord>)> = runs
        .iter()
        .filter(|(_, _, s)| *s == "exact")
        .map(|(rs, w, _)| (*w, rs.iter().filter(|r| r.trial.study == "faults").collect()))
        .collect();
    if faults.iter().any(|(_, f)| !f.is_empty()) {
        md.push_str("| fault |");
        for (w, _) in &faults {
            write!(md, " {w} |")?;
        }
        md.push_str("\n| --- |");
        for _ in &faults {
            md.push_str(" --- |");
        }
        md.push('\n');
        let ids: Vec<&str> = faults.iter().flat_map(|(_, f)| f.iter().map(|r| r.trial.id.as_str())).collect();
        let mut seen = std::collections::HashSet::new();
        for id in ids.into_iter().filter(|id| seen.insert(*id)) {
            write!(md, "| {id} |")?;
            for (_, f) in &faults {
                let cell = match f.iter().find(|r| r.trial.id == id).map(|r| &r.summary) {
                    Some(Ok(s)) => {
                        let v = verdict(s);
                        let first =
                            s.events.iter().find(|e| e.response != Response::None).or(s.events.first());
                        match (first, v.after) {
                            (Some(e), Some(a)) => format!("{} after {a:.2} ({})", e.kind.name(), v.answered),
                            (Some(e), None) => format!("{} ({})", e.kind.name(), v.answered),
                            (None, _) => v.answered.to_string(),
                        }
                    }
                    Some(Err(e)) => format!("error: {e}"),
                    None => "-".into(),
                };
                write!(md, " {cell} |")?;
            }
            md.push('\n');
        }
    }
    tuning(dir, md)
}

/// The external-moment margin across both worlds' tuning sets.
fn tuning(dir: &Path, md: &mut String) -> Res<()> {
    let sets: Vec<_> = TUNING.iter().map(|(f, w)| (load(dir, f), *w)).collect();
    if sets.iter().all(|(rs, _)| rs.is_empty()) {
        return Ok(());
    }
    md.push_str("\n### The external-moment margin, chosen across worlds\n\n");
    md.push_str(
        "The check's threshold is its band (derived from the sensors' noise, the model's declared \
         uncertainty, the pads' width and the joints' damping: `limb_mpc::safety::external_moment`) plus \
         a margin. The margin that each healthy lift needed is the largest change beyond its band over \
         its ticks (`TrialSummary::external_moment_beyond_band_nm`), measured with the check measuring \
         and not tripping on the tuning set (`examples/studies/tuning.toml`: goals between the grid's, \
         three stiffnesses, the model's mass and lengths +/-15%; no reported goal), in Rapier and in \
         MuJoCo with each trial's contact physics drawn (friction 0.4-0.8, contact time constant \
         2-10 ms, pad rotation damping 5-40 N m s/rad, joint damping x0.5-2, pad width x0.8-1.2, with \
         or without the foot). A lift counts when it succeeded without harm.\n\n",
    );
    md.push_str("| tuning set | trials | healthy lifts | largest change beyond the band (N m) | healthy lifts a 2 N m margin would stop |\n");
    md.push_str("| --- | --- | --- | --- | --- |\n");
    let mut largest = f64::NEG_INFINITY;
    for (rs, world) in &sets {
        if rs.is_empty() {
            continue;
        }
        let healthy: Vec<f64> = rs
            .iter()
            .filter_map(|r| r.summary.as_ref().ok())
            .filter(|s| s.success && !harmed(s))
            .map(|s| s.external_moment_beyond_band_nm.unwrap_or(f64::NEG_INFINITY))
            .collect();
        let worst = healthy.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        largest = largest.max(worst);
        let stopped = healthy.iter().filter(|&&v| v > DEFAULT_EXTERNAL_MOMENT_NM).count();
        writeln!(md, "| {world} | {} | {} | {worst:.2} | {stopped} |", rs.len(), healthy.len())?;
    }
    // The rule the measured limits follow: twice the largest reading of the
    // healthy lifts, rounded up to 0.5 N m.
    let rule = (2.0 * largest.max(0.0) / 0.5).ceil() * 0.5;
    writeln!(
        md,
        "\nThe rule of the measured limits (twice the largest reading of the healthy lifts, rounded up to 0.5 N m), over both worlds: **{rule} N m**; the default margin `DEFAULT_EXTERNAL_MOMENT_NM` is {DEFAULT_EXTERNAL_MOMENT_NM} N m (a 5 N force, the smallest the controller resolves, at 0.4 m), {}.",
        if rule <= DEFAULT_EXTERNAL_MOMENT_NM {
            "which the rule does not exceed: the derived band alone keeps every healthy lift of both worlds below the threshold"
        } else {
            "below the rule: healthy lifts of these worlds need more than the derived band and the margin allow"
        }
    )?;
    Ok(())
}
