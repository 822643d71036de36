//! Studies: a run killed after some trials, re-run, does only the missing
//! trials and leaves every trial exactly once in trials.jsonl.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use limb_sim::study::{StudyFile, read_records, run_missing};

/// Six short trials (small moves, short hold and settle).
fn study() -> StudyFile {
    StudyFile::from_toml(
        r#"
name = "resume-test"
goals = [[0.3, -0.2], [0.25, -0.15], [0.3, -0.1]]
stiffness = ["medium", "high"]
[base]
hold_s = 0.5
settle_s = 0.5
"#,
    )
    .unwrap()
}

const CHILD_ENV: &str = "LIMB_STUDY_CHILD_JSONL";

/// Runs the study when started by `killed_run_resumes_without_repeating`
/// as a child process; does nothing in a normal test run.
#[test]
fn resume_child() {
    if let Ok(path) = std::env::var(CHILD_ENV) {
        run_missing(&study().trials(), Path::new(&path), 1, |_| {
            // Slow the child down so that the parent can kill it mid-run.
            std::thread::sleep(Duration::from_millis(300));
        })
        .unwrap();
    }
}

fn lines(path: &Path) -> usize {
    std::fs::read_to_string(path).map_or(0, |t| t.lines().count())
}

#[test]
fn killed_run_resumes_without_repeating() {
    let dir: PathBuf = std::env::temp_dir().join(format!("limb-study-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let jsonl = dir.join("trials.jsonl");
    let trials = study().trials();
    assert_eq!(trials.len(), 6);
    let mut child = std::process::Command::new(std::env::current_exe().unwrap())
        .args(["resume_child", "--exact", "--test-threads=1"])
        .env(CHILD_ENV, &jsonl)
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    while lines(&jsonl) < 2 {
        assert!(Instant::now() < deadline, "the child finished no trial");
        assert!(child.try_wait().unwrap().is_none(), "the child ended before it was killed");
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let before = read_records(&jsonl).unwrap();
    assert!(before.len() >= 2 && before.len() < 6, "{} trials finished before the kill", before.len());

    // Re-run: only the missing trials run.
    let ran = run_missing(&trials, &jsonl, 2, |_| {}).unwrap();
    assert_eq!(ran.len(), 6 - before.len());
    for r in &ran {
        assert!(!before.iter().any(|b| b.trial.id == r.trial.id), "{} ran twice", r.trial.id);
    }
    // Every trial exactly once.
    let after = read_records(&jsonl).unwrap();
    let mut count: HashMap<String, usize> = HashMap::new();
    for r in &after {
        *count.entry(r.trial.id.clone()).or_default() += 1;
    }
    assert_eq!(after.len(), 6);
    assert!(trials.iter().all(|t| count.get(&t.id) == Some(&1)), "{count:?}");
    // A third run does nothing.
    assert!(run_missing(&trials, &jsonl, 2, |_| {}).unwrap().is_empty());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn study_files_reject_unknown_keys_and_bad_trials() {
    assert!(StudyFile::from_toml("name = \"x\"\ngoals = [[0.3, -0.2]]\ncolour = 1\n").is_err());
    assert!(StudyFile::from_toml("name = \"x\"\ngoals = []\n").is_err());
    // A hyperextending goal is rejected before anything runs.
    assert!(StudyFile::from_toml("name = \"x\"\ngoals = [[0.3, 0.4]]\n").is_err());
    for f in ["goals.toml", "robustness.toml"] {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/studies").join(f);
        let s = StudyFile::from_toml(&std::fs::read_to_string(p).unwrap()).unwrap();
        let n = s.trials().len();
        assert_eq!(n, if f == "goals.toml" { 25 } else { 18 });
    }
}
