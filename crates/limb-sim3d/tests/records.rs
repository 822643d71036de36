//! The 3D records carry the build that ran them, and a report reads only
//! this build's.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use std::path::PathBuf;

use limb_sim3d::Sim3dError;
use limb_sim3d::fingerprint::FINGERPRINT;
use limb_sim3d::records::{
    append_record, finished_records, partial_path, read_any_build, read_records, records_if_any,
    write_records,
};
use limb_sim3d::study;

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("limb-sim3d-records-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir.join("records.jsonl")
}

/// A record quickly made: Table I's lowest stiffness, refused at its first
/// tick (the limb never taken).
fn a_record() -> study::SpatialRecord {
    let trial = study::reported().into_iter().find(|t| t.name == "g1-klow-m1.00").unwrap();
    let r = study::run(&trial).unwrap();
    assert!(r.summary.refused, "the fixture's trial is no longer refused: pick another quick one");
    r
}

#[test]
fn a_record_is_stamped_with_this_build_and_reads_back() {
    let r = a_record();
    assert_eq!(r.build, FINGERPRINT);
    assert!(FINGERPRINT.starts_with(concat!(env!("CARGO_PKG_VERSION"), "+")) && FINGERPRINT.len() > 17);
    let path = temp("back");
    write_records(&path, std::slice::from_ref(&r)).unwrap();
    assert_eq!(read_records(&path).unwrap(), vec![r]);
    assert!(records_if_any(&path.with_file_name("none.jsonl")).unwrap().is_none());
}

#[test]
fn a_report_refuses_a_file_with_a_record_of_another_build_or_of_none() {
    let r = a_record();
    let mut other = r.clone();
    other.trial.name = "another".into();
    other.build = "0.0.0+0000000000000000".into();
    let path = temp("other");
    write_records(&path, &[r.clone(), other]).unwrap();
    match read_records(&path) {
        Err(Sim3dError::OtherBuild { trial, found, build, path: p }) => {
            assert_eq!(
                (trial.as_str(), found.as_str(), build.as_str()),
                ("another", "0.0.0+0000000000000000", FINGERPRINT)
            );
            assert!(p.ends_with("records.jsonl"));
        }
        got => panic!("read a file with another build's record: {got:?}"),
    }
    assert_eq!(read_any_build(&path).unwrap().len(), 2, "the comparison reader reads both");
    assert!(matches!(records_if_any(&path), Err(Sim3dError::OtherBuild { .. })));

    // A line written before records carried their build reads as of none.
    let mut old = serde_json::to_value(&r).unwrap();
    old.as_object_mut().unwrap().remove("build");
    std::fs::write(&path, format!("{old}\n")).unwrap();
    assert_eq!(read_any_build(&path).unwrap()[0].build, "");
    assert!(matches!(read_records(&path), Err(Sim3dError::OtherBuild { found, .. }) if found.is_empty()));
}

/// A run stopped part way keeps every trial it finished: each record is
/// on the disk once appended; what a kill cuts short in the middle of a
/// line, and a record of another build, are not read back; no partial
/// file is no finished trial.
#[test]
fn a_stopped_run_keeps_every_record_it_appended() {
    let path = temp("partial");
    let partial = partial_path(&path);
    assert!(partial.to_string_lossy().ends_with("records.jsonl.partial"), "{}", partial.display());
    assert!(finished_records(&partial).unwrap().is_empty());
    let r = a_record();
    let mut second = r.clone();
    second.trial.name = "second".into();
    let mut other = r.clone();
    other.trial.name = "other build".into();
    other.build = "0.0.0+0000000000000000".into();
    for rec in [&r, &other, &second] {
        append_record(&partial, rec).unwrap();
    }
    // Killed while writing the next: half a line.
    let line = serde_json::to_string(&r).unwrap();
    let mut file = std::fs::OpenOptions::new().append(true).open(&partial).unwrap();
    std::io::Write::write_all(&mut file, &line.as_bytes()[..line.len() / 2]).unwrap();
    drop(file);
    assert_eq!(finished_records(&partial).unwrap(), vec![r.clone(), second.clone()]);
    // The next record goes after the cut line, on a line of its own.
    let mut third = r.clone();
    third.trial.name = "third".into();
    append_record(&partial, &third).unwrap();
    let names: Vec<String> = finished_records(&partial).unwrap().into_iter().map(|r| r.trial.name).collect();
    assert_eq!(names, ["g1-klow-m1.00", "second", "third"]);
}
