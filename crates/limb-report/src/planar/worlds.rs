//! The report's section on worlds: the same studies in Rapier and in
//! MuJoCo, with exact and with realistic sensing, and the external-moment
//! margin chosen across both worlds' tuning sets, from the records that
//! `examples/python/cross_world.py` writes under `out/worlds/`.

use std::fmt::Write as _;
use std::path::Path;

use limb_mpc::safety::DEFAULT_EXTERNAL_MOMENT_NM;
use limb_mpc::{Response, SafetyParams};
use limb_sim::TrialStatus;
use limb_sim::study::{TrialRecord, records_of_this_build};
use limb_sim::trial::MAX_SLIP_M;

use limb_sim::evaluation::{self, Outcome, fault_verdict};

type Res<T> = Result<T, crate::ReportError>;

/// The worlds and sensings of `cross_world.py`, in report order.
const FOLDERS: [(&str, &str, &str); 4] = [
    ("rapier-perfect", "Rapier", "exact"),
    ("rapier-realistic", "Rapier", "realistic"),
    ("mujoco-perfect", "MuJoCo", "exact"),
    ("mujoco-realistic", "MuJoCo", "realistic"),
];

/// Each supervised folder's reference: the same trials with the
/// supervisor observing only (`safety.enforce = false`).
fn unsupervised(folder: &str) -> String {
    let (world, sensing) = folder.split_once('-').unwrap_or((folder, ""));
    match sensing {
        "perfect" => format!("{world}-unsupervised"),
        _ => format!("{world}-unsupervised-{sensing}"),
    }
}

/// The tuning folders: Rapier's world, and MuJoCo's with drawn contact
/// physics.
const TUNING: [(&str, &str); 2] =
    [("rapier-tuning", "Rapier"), ("mujoco-tuning", "MuJoCo, contact physics drawn")];

/// A folder's records of this build and their world's fingerprint (none:
/// the folder has no records); a folder that mixes builds or worlds is an
/// error ([`records_of_this_build`]).
fn load(dir: &Path, folder: &str) -> Res<(Vec<TrialRecord>, String)> {
    let jsonl = dir.join(folder).join("trials.jsonl");
    if !jsonl.exists() {
        return Ok((Vec::new(), String::new()));
    }
    Ok(records_of_this_build(&jsonl)?)
}

/// The worlds' fingerprints of the folders that have records, as a list
/// for the report.
fn fingerprints<'a>(folders: impl Iterator<Item = (&'a str, &'a (Vec<TrialRecord>, String))>) -> String {
    folders
        .filter(|(_, (rs, _))| !rs.is_empty())
        .map(|(f, (_, w))| format!("`{f}`: {}", if w.is_empty() { "this build's Rapier world" } else { w }))
        .collect::<Vec<_>>()
        .join("; ")
}

/// A record with a harm event ([`Outcome::Harm`]).
fn harmed(r: &TrialRecord) -> bool {
    Outcome::of_record(r) == Outcome::Harm
}

/// A record of a healthy lift: succeeded by the paper's criteria, without
/// harm ([`Outcome::Reached`]).
pub fn healthy(r: &TrialRecord) -> bool {
    Outcome::of_record(r) == Outcome::Reached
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
    for r in nominal(rs) {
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

/// The supervisor's stops of nominal trials that the unsupervised
/// controller completes (succeeds) without harm in `reference`
/// ([`evaluation::needless_stops`]), with their ids; `-` without reference
/// records.
fn needless_stops(rs: &[TrialRecord], reference: &[TrialRecord]) -> String {
    if reference.is_empty() {
        return "-".into();
    }
    ids(&evaluation::needless_stops(nominal(rs), reference))
}

/// The nominal trials of `rs` (not the fault study's).
fn nominal(rs: &[TrialRecord]) -> impl Iterator<Item = &TrialRecord> {
    rs.iter().filter(|r| r.trial.study != "faults")
}

/// `n (id, id, ...)` of the trials `rs`, `0` without any.
fn ids(rs: &[&TrialRecord]) -> String {
    if rs.is_empty() {
        return "0".into();
    }
    let ids: Vec<&str> = rs.iter().map(|r| r.trial.id.as_str()).collect();
    format!("{} ({})", ids.len(), ids.join(", "))
}

/// The worlds section of the report.
pub(super) fn worlds_section(dir: &Path, md: &mut String) -> Res<()> {
    let loaded = FOLDERS.iter().map(|(f, _, _)| load(dir, f)).collect::<Res<Vec<_>>>()?;
    let names: Vec<String> = FOLDERS.iter().map(|(f, _, _)| unsupervised(f)).collect();
    let references = names.iter().map(|f| load(dir, f)).collect::<Res<Vec<_>>>()?;
    let worlds = fingerprints(
        FOLDERS
            .iter()
            .map(|(f, _, _)| *f)
            .chain(names.iter().map(String::as_str))
            .zip(loaded.iter().chain(&references)),
    );
    let runs: Vec<_> = loaded
        .into_iter()
        .zip(references)
        .zip(FOLDERS)
        .map(|(((rs, _), (unsup, _)), (_, w, s))| (rs, unsup, w, s))
        .collect();
    if runs.iter().all(|(rs, _, _, _)| rs.is_empty()) {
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
         The fault study's criteria are those of its own section (\"Faults\"). *Harm* on a nominal trial: a normal force above ",
    );
    writeln!(
        md,
        "{} N at any physics step, slip above {} cm, or both contacts lost.\n",
        super::faults::force_harm_limit_n(),
        100.0 * MAX_SLIP_M
    )?;
    md.push_str(
        "*Needless stops*: supervisor stops of nominal trials that the same controller, with the supervisor \
         observing only (`safety.enforce = false`, folders `<world>-unsupervised[-realistic]`), completes \
         successfully without harm, with the same sensing. *Caused by the sensing*: supervisor stops of nominal \
         trials that the same checks, run on the world's true signals beside the supervisor (no noise, bias or \
         latency; the checks told so, without bands for noise), do not raise up to the stop's tick \
         (`limb_sim::evaluation::caused_by_sensing`).\n\n",
    );
    writeln!(md, "Records of this report's build, in the worlds {worlds}.\n")?;
    md.push_str("| world | sensing | Table I | goal grid | supervisor stops (nominal trials) | needless stops | caused by the sensing | nominal trials with harm | unsupervised: Table I, goal grid, trials with harm | fault trials meeting the criteria |\n");
    md.push_str("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
    for (rs, unsup, world, sensing) in &runs {
        if rs.is_empty() {
            continue;
        }
        let nominal_trials: Vec<&TrialRecord> = nominal(rs).collect();
        let harm = nominal_trials.iter().filter(|r| harmed(r)).count();
        let faults: Vec<&TrialRecord> = rs.iter().filter(|r| r.trial.study == "faults").collect();
        let met = faults
            .iter()
            .filter(|r| r.summary.as_ref().is_ok_and(|s| fault_verdict(&r.trial.config, s).ok))
            .count();
        let faults = if faults.is_empty() { "-".to_string() } else { format!("{met}/{}", faults.len()) };
        let reference = if unsup.is_empty() {
            "-".to_string()
        } else {
            let harm = unsup.iter().filter(|r| harmed(r)).count();
            format!(
                "{}, {}, {harm}/{}",
                successes(unsup, "robustness"),
                successes(unsup, "goals"),
                unsup.len()
            )
        };
        writeln!(
            md,
            "| {world} | {sensing} | {} | {} | {} | {} | {} | {harm}/{} | {reference} | {faults} |",
            successes(rs, "robustness"),
            successes(rs, "goals"),
            stops(rs),
            needless_stops(rs, unsup),
            ids(&evaluation::stops_caused_by_sensing(nominal_trials.iter().copied())),
            nominal_trials.len()
        )?;
    }
    md.push_str("\nPer fault trial, the first event that answered it and its delay after the fault's onset (s), by world (exact sensing):\n\n");
    let faults: Vec<(&str, Vec<&TrialRecord>)> = runs
        .iter()
        .filter(|(_, _, _, s)| *s == "exact")
        .map(|(rs, _, w, _)| (*w, rs.iter().filter(|r| r.trial.study == "faults").collect()))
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
        // By id (the fault study's are lettered by family), as the records'
        // order on file is the order the trials finished in.
        let ids: std::collections::BTreeSet<&str> =
            faults.iter().flat_map(|(_, f)| f.iter().map(|r| r.trial.id.as_str())).collect();
        for id in ids {
            write!(md, "| {id} |")?;
            for (_, f) in &faults {
                let cell = match f.iter().find(|r| r.trial.id == id).map(|r| (&r.trial.config, &r.summary)) {
                    Some((cfg, Ok(s))) => {
                        let v = fault_verdict(cfg, s);
                        let first =
                            s.events.iter().find(|e| e.response != Response::None).or(s.events.first());
                        let answered = v.answered.label();
                        match (first, v.after_s) {
                            (Some(e), Some(a)) => format!("{} after {a:.2} ({answered})", e.kind.name()),
                            (Some(e), None) => format!("{} ({answered})", e.kind.name()),
                            (None, _) => answered.to_string(),
                        }
                    }
                    Some((_, Err(e))) => format!("error: {e}"),
                    None => "-".into(),
                };
                write!(md, " {cell} |")?;
            }
            md.push('\n');
        }
    }
    tuning(dir, md)
}

/// One measured limit: its name, what a healthy lift read of it, the
/// rule's rounding step and the default it is compared with.
struct Measured {
    name: &'static str,
    read: fn(&limb_sim::TrialSummary) -> Option<f64>,
    step: f64,
    default: f64,
}

/// The measured limits across both worlds' tuning sets.
fn tuning(dir: &Path, md: &mut String) -> Res<()> {
    let loaded = TUNING.iter().map(|(f, _)| load(dir, f)).collect::<Res<Vec<_>>>()?;
    let worlds = fingerprints(TUNING.iter().map(|(f, _)| *f).zip(&loaded));
    let sets: Vec<_> = loaded.into_iter().zip(TUNING).map(|((rs, _), (_, w))| (rs, w)).collect();
    if sets.iter().all(|(rs, _)| rs.is_empty()) {
        return Ok(());
    }
    let d = SafetyParams::default();
    let limits = [
        Measured {
            name: "external-moment margin beyond the band (N m)",
            read: |s| s.external_moment_beyond_band_nm,
            step: 0.5,
            default: DEFAULT_EXTERNAL_MOMENT_NM,
        },
        Measured {
            name: "model mismatch (rad)",
            read: |s| s.largest_mismatch_rad,
            step: 0.01,
            default: d.max_mismatch_rad.unwrap_or(f64::NAN),
        },
        Measured { name: "stall (s)", read: |s| s.longest_stall_s, step: 1.0, default: d.stall_s },
        Measured {
            name: "slip (m)",
            read: |s| Some(s.max_slip_cm / 100.0),
            step: 0.005,
            default: d.max_slip_m,
        },
    ];
    md.push_str("\n### The measured limits, across worlds\n\n");
    writeln!(md, "Records of this report's build, in the worlds {worlds}.\n")?;
    md.push_str(
        "The limits no stated quantity fixes are measured on healthy lifts of the tuning set \
         (`examples/studies/tuning.toml`: goals between the grid's, three stiffnesses, the model's mass and \
         lengths +/-15%; no reported goal), with every check measuring and none tripping, in Rapier and in \
         MuJoCo with each trial's contact physics drawn (friction 0.4-0.8, contact time constant 2-10 ms, \
         pad rotation damping 5-40 N m s/rad, joint damping x0.5-2, pad width x0.8-1.2, with or without \
         the foot). A lift is healthy when it succeeded by the paper's criteria without harm. The \
         external-moment check's threshold is its derived band (`limb_mpc::safety::external_moment`) plus \
         a margin; its reading here is the largest change beyond the band, the margin a lift needed. The \
         measured defaults are chosen by one rule over these two sets and the tuning population \
         (`limb_mpc::safety::MEASURED_LIMITS_RULE`; docs/safety_tuning.md, \"Chosen\"); this table gives \
         each world's part of it.\n\n",
    );
    md.push_str("| limit |");
    for (rs, world) in &sets {
        let healthy = rs.iter().filter(|r| healthy(r)).count();
        write!(md, " {world}: largest of {healthy} healthy lifts ({} trials) |", rs.len())?;
    }
    md.push_str(" twice the largest, both worlds, rounded up | default | healthy lifts the default would stop |\n| --- |");
    for _ in &sets {
        md.push_str(" --- |");
    }
    md.push_str(" --- | --- | --- |\n");
    for l in &limits {
        write!(md, "| {} |", l.name)?;
        let mut largest = f64::NEG_INFINITY;
        let mut stopped = 0;
        for (rs, _) in &sets {
            let read: Vec<f64> = rs
                .iter()
                .filter(|r| healthy(r))
                .filter_map(|r| r.summary.as_ref().ok())
                .filter_map(l.read)
                .collect();
            let worst = read.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            stopped += read.iter().filter(|&&v| v > l.default).count();
            largest = largest.max(worst);
            if read.is_empty() {
                md.push_str(" - |");
            } else {
                write!(md, " {worst:.4} |")?;
            }
        }
        let rule = (2.0 * largest.max(0.0) / l.step).ceil() * l.step;
        writeln!(md, " {rule} | {} | {stopped} |", l.default)?;
    }
    md.push_str(
        "\nA default above the fifth column keeps more than twice every healthy lift's reading in both worlds; \
         one below it stops some of them (the last column counts those it would stop).\n",
    );
    Ok(())
}
