//! The report's section on worlds: the same studies in Rapier and in
//! MuJoCo, with exact and with realistic sensing, and the external-moment
//! margin chosen across both worlds' tuning sets, from the records that
//! `examples/python/cross_world.py` writes under `out/worlds/`.

use std::path::Path;

use minijinja::context;

use limb_mpc::safety::DEFAULT_EXTERNAL_MOMENT_NM;
use limb_mpc::{Response, SafetyParams};
use limb_sim::TrialStatus;
use limb_sim::study::TrialRecord;
use limb_sim::trial::MAX_SLIP_M;

use limb_sim::evaluation::{self, Outcome, fault_verdict};

use crate::templates::render;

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

/// The ranges a tuning folder's contact physics were drawn from, as
/// `examples/python/cross_world.py` writes them beside the folder's records
/// (`contact_ranges.json`): each quantity's `[low, high]` of a uniform draw,
/// and the chance of a foot on the ankle.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct ContactRanges {
    friction: [f64; 2],
    time_constant_s: [f64; 2],
    pad_rotation_damping_nms_per_rad: [f64; 2],
    joint_damping_scale: [f64; 2],
    pad_width_scale: [f64; 2],
    foot_probability: f64,
}

/// The name of that file in a folder.
const CONTACT_RANGES: &str = "contact_ranges.json";

impl ContactRanges {
    /// The ranges written in `folder`, or `None` when the file is not there.
    fn read(folder: &Path) -> Res<Option<Self>> {
        super::records::optional_json(&folder.join(CONTACT_RANGES), |path, source| {
            crate::ReportError::ContactRanges { path, source }
        })
    }

    /// The ranges in the report's words.
    fn describe(&self) -> String {
        let span = |[a, b]: [f64; 2]| format!("{a}-{b}");
        let ms = |[a, b]: [f64; 2]| [a * 1000.0, b * 1000.0];
        let foot = match self.foot_probability {
            p if p <= 0.0 => "without the foot",
            p if p >= 1.0 => "with the foot",
            _ => "with or without the foot",
        };
        format!(
            "friction {}, contact time constant {} ms, pad rotation damping {} N m s/rad, joint damping x{}, \
             pad width x{}, {foot}",
            span(self.friction),
            span(ms(self.time_constant_s)),
            span(self.pad_rotation_damping_nms_per_rad),
            span(self.joint_damping_scale),
            span(self.pad_width_scale),
        )
    }
}

/// A folder's records of this build and their world's fingerprint (none:
/// the folder has no records); a folder that mixes builds or worlds is an
/// error (`super::records::of_folder`).
fn load(dir: &Path, folder: &str) -> Res<(Vec<TrialRecord>, String)> {
    super::records::of_folder(&dir.join(folder))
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

/// The noise the realistic folders' trials add to the readings, as their
/// records hold it (the first record's; `cross_world.py` gives every trial
/// of a folder the same).
fn realistic_noise(runs: &[(Vec<TrialRecord>, Vec<TrialRecord>, &str, &str)]) -> String {
    runs.iter().filter(|(_, _, _, s)| *s == "realistic").find_map(|(rs, _, _, _)| rs.first()).map_or(
        "as `cross_world.py` sets it".to_string(),
        |r| {
            let f = &r.trial.config.faults;
            format!(
                "{} rad, {} N per axis, {} mm",
                f.angle_noise_rad,
                f.force_noise_n[0].max(f.force_noise_n[1]),
                1000.0 * f.contact_noise_m
            )
        },
    )
}

/// The worlds section of the report (nothing without the worlds'
/// records).
pub(super) fn worlds_section(dir: &Path) -> Res<String> {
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
        return Ok(String::new());
    }
    let mut rows = Vec::new();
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
        rows.push(context! {
            world => world,
            sensing => sensing,
            table => successes(rs, "robustness"),
            grid => successes(rs, "goals"),
            stops => stops(rs),
            needless => needless_stops(rs, unsup),
            by_sensing => ids(&evaluation::stops_caused_by_sensing(nominal_trials.iter().copied())),
            harm => format!("{harm}/{}", nominal_trials.len()),
            reference => reference,
            faults => faults,
        });
    }
    let faults: Vec<(&str, Vec<&TrialRecord>)> = runs
        .iter()
        .filter(|(_, _, _, s)| *s == "exact")
        .map(|(rs, _, w, _)| (*w, rs.iter().filter(|r| r.trial.study == "faults").collect()))
        .collect();
    // By id (the fault study's are lettered by family), as the records'
    // order on file is the order the trials finished in.
    let fault_ids: std::collections::BTreeSet<&str> =
        faults.iter().flat_map(|(_, f)| f.iter().map(|r| r.trial.id.as_str())).collect();
    let fault_rows: Vec<_> = fault_ids
        .into_iter()
        .map(|id| {
            let cells: Vec<String> = faults
                .iter()
                .map(|(_, f)| {
                    match f.iter().find(|r| r.trial.id == id).map(|r| (&r.trial.config, &r.summary)) {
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
                    }
                })
                .collect();
            context! { id => id, cells => cells }
        })
        .collect();
    let mut md = render(
        "planar/worlds.md",
        context! {
            noise => realistic_noise(&runs),
            force_limit => super::faults::force_harm_limit_n().to_string(),
            slip => format!("{}", 100.0 * MAX_SLIP_M),
            worlds => worlds,
            runs => rows,
            fault_worlds => faults.iter().map(|(w, _)| *w).collect::<Vec<_>>(),
            faults => fault_rows,
        },
    )?;
    md += &tuning(dir)?;
    Ok(md)
}

/// One measured limit: its name, what a healthy lift read of it, the
/// rule's rounding step and the default it is compared with.
struct Measured {
    name: &'static str,
    read: fn(&limb_sim::TrialSummary) -> Option<f64>,
    step: f64,
    default: f64,
}

/// The measured limits across both worlds' tuning sets (nothing without
/// their records).
fn tuning(dir: &Path) -> Res<String> {
    let loaded = TUNING.iter().map(|(f, _)| load(dir, f)).collect::<Res<Vec<_>>>()?;
    let worlds = fingerprints(TUNING.iter().map(|(f, _)| *f).zip(&loaded));
    let sets: Vec<_> = loaded.into_iter().zip(TUNING).map(|((rs, _), (_, w))| (rs, w)).collect();
    if sets.iter().all(|(rs, _)| rs.is_empty()) {
        return Ok(String::new());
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
    let set_heads: Vec<_> = sets
        .iter()
        .map(|(rs, world)| {
            context! { world => world, healthy => rs.iter().filter(|r| healthy(r)).count(), trials => rs.len() }
        })
        .collect();
    let rows: Vec<_> = limits
        .iter()
        .map(|l| {
            let mut largest = f64::NEG_INFINITY;
            let mut stopped = 0;
            let mut cells = Vec::new();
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
                cells.push(if read.is_empty() { "-".to_string() } else { format!("{worst:.4}") });
            }
            let rule = (2.0 * largest.max(0.0) / l.step).ceil() * l.step;
            context! {
                name => l.name,
                cells => cells,
                rule => rule.to_string(),
                default => l.default.to_string(),
                stopped => stopped,
            }
        })
        .collect();
    let drawn = ContactRanges::read(&dir.join("mujoco-tuning"))?.map_or_else(
        || format!("ranges not recorded: no `{CONTACT_RANGES}` beside the records"),
        |r| r.describe(),
    );
    render(
        "planar/worlds_tuning.md",
        context! { worlds => worlds, sets => set_heads, limits => rows, drawn => drawn },
    )
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

    use super::*;

    #[test]
    fn the_drawn_ranges_are_read_from_beside_the_records_and_described() {
        let dir = std::env::temp_dir().join(format!("limb-report-ranges-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        // No file: nothing to describe, and no error.
        assert_eq!(ContactRanges::read(&dir).unwrap(), None);
        let file = dir.join(CONTACT_RANGES);
        std::fs::write(
            &file,
            r#"{"friction": [0.4, 0.8], "time_constant_s": [0.002, 0.01],
               "pad_rotation_damping_nms_per_rad": [5.0, 40.0], "joint_damping_scale": [0.5, 2.0],
               "pad_width_scale": [0.8, 1.2], "foot_probability": 0.5}"#,
        )
        .unwrap();
        let ranges = ContactRanges::read(&dir).unwrap().unwrap();
        assert_eq!(
            ranges.describe(),
            "friction 0.4-0.8, contact time constant 2-10 ms, pad rotation damping 5-40 N m s/rad, joint \
             damping x0.5-2, pad width x0.8-1.2, with or without the foot"
        );
        let always = ContactRanges { foot_probability: 1.0, ..ranges };
        assert!(always.describe().ends_with(", with the foot"));
        // A file of another shape is an error naming it.
        std::fs::write(&file, r#"{"friction": [0.4, 0.8], "softness": 1}"#).unwrap();
        let err = ContactRanges::read(&dir).unwrap_err().to_string();
        assert!(err.contains(CONTACT_RANGES), "{err}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
