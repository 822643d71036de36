//! Studies: a run killed after some trials (or at 20 random moments), re-run,
//! does only the missing trials and leaves every trial exactly once in
//! trials.jsonl; torn and corrupt lines, edited configurations, repeated ids
//! and a second concurrent run are handled.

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
const CHILD_SLOW_ENV: &str = "LIMB_STUDY_CHILD_SLOW";

/// Runs the study when started by the tests below as a child process; does
/// nothing in a normal test run.
#[test]
fn resume_child() {
    if let Ok(path) = std::env::var(CHILD_ENV) {
        let slow = std::env::var(CHILD_SLOW_ENV).is_ok();
        run_missing(&study().trials(), Path::new(&path), 2, |_| {
            // Slow the child down so that the parent can kill it mid-run.
            if slow {
                std::thread::sleep(Duration::from_millis(300));
            }
        })
        .unwrap();
    }
}

fn child(jsonl: &Path, slow: bool) -> std::process::Child {
    let mut c = std::process::Command::new(std::env::current_exe().unwrap());
    c.args(["resume_child", "--exact", "--test-threads=1"])
        .env(CHILD_ENV, jsonl)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null());
    if slow {
        c.env(CHILD_SLOW_ENV, "1");
    }
    c.spawn().unwrap()
}

/// Every trial of the study exactly once in the file.
fn assert_each_once(jsonl: &Path) {
    let trials = study().trials();
    let after = read_records(jsonl).unwrap();
    let mut count: HashMap<String, usize> = HashMap::new();
    for r in &after {
        *count.entry(r.trial.id.clone()).or_default() += 1;
    }
    assert_eq!(after.len(), trials.len(), "{count:?}");
    assert!(trials.iter().all(|t| count.get(&t.id) == Some(&1)), "{count:?}");
    // And the file itself holds whole lines only, one per trial.
    let text = std::fs::read_to_string(jsonl).unwrap();
    assert!(text.ends_with('\n'));
    assert_eq!(text.lines().count(), trials.len());
}

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("limb-study-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn twenty_kills_at_random_moments_lose_nothing() {
    let dir = temp_dir("kills");
    let jsonl = dir.join("trials.jsonl");
    // The kill times from a seeded generator: reproducible.
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(0x5eed);
    let mut next = || rand::RngCore::next_u64(&mut rng);
    let mut finished_before = Vec::new();
    for _ in 0..20 {
        let mut c = child(&jsonl, false);
        std::thread::sleep(Duration::from_millis(next() % 400));
        c.kill().unwrap();
        c.wait().unwrap();
        // No record seen before is ever lost.
        let now: Vec<String> = read_records(&jsonl).unwrap().into_iter().map(|r| r.key).collect();
        assert!(finished_before.iter().all(|k| now.contains(k)), "a finished trial was lost");
        finished_before = now;
    }
    run_missing(&study().trials(), &jsonl, 2, |_| {}).unwrap();
    assert_each_once(&jsonl);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn torn_and_corrupt_lines_are_set_aside_and_their_trials_rerun() {
    let trials = study().trials();
    let dir = temp_dir("corrupt");
    let jsonl = dir.join("trials.jsonl");
    run_missing(&trials[..3], &jsonl, 2, |_| {}).unwrap();
    let text = std::fs::read_to_string(&jsonl).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    // A complete last record without its newline, garbage, `{}`, and a
    // record cut in half.
    let corrupt = format!("{}\n{{}}\nnot json\n{}\n{}", lines[0], &lines[1][..lines[1].len() / 2], lines[2]);
    std::fs::write(&jsonl, corrupt).unwrap();
    let set_aside = std::sync::Mutex::new(Vec::new());
    let ran = run_missing(&trials, &jsonl, 2, |e| {
        if let limb_sim::study::RunEvent::SetAside { line, .. } = e {
            set_aside.lock().unwrap().push(line);
        }
    })
    .unwrap();
    // The caller is told of each line set aside (the library prints nothing).
    assert_eq!(set_aside.into_inner().unwrap(), vec![2, 3, 4]);
    // Lines 1 and 3 were whole records; line 2's was cut, so its trial runs
    // again with trials 3..6.
    let cut: limb_sim::study::TrialRecord = serde_json::from_str(lines[1]).unwrap();
    let ids: Vec<&str> = ran.iter().map(|r| r.trial.id.as_str()).collect();
    assert_eq!(ran.len(), 4, "{ids:?}");
    assert!(ids.contains(&cut.trial.id.as_str()), "{ids:?}");
    assert_each_once(&jsonl);
    let rejected = std::fs::read_to_string(dir.join("trials.jsonl.rejected")).unwrap();
    assert!(rejected.contains("# line 2") && rejected.contains("# line 3") && rejected.contains("# line 4"));
    // A repeated record (two runs of old) counts once and is removed.
    let mut text = std::fs::read_to_string(&jsonl).unwrap();
    let first = text.lines().next().unwrap().to_string();
    text.push_str(&first);
    text.push('\n');
    std::fs::write(&jsonl, text).unwrap();
    assert!(run_missing(&trials, &jsonl, 2, |_| {}).unwrap().is_empty());
    assert_each_once(&jsonl);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_edited_configuration_runs_again_and_ids_must_be_unique() {
    let dir = temp_dir("edited");
    let jsonl = dir.join("trials.jsonl");
    let trials = study().trials();
    run_missing(&trials[..2], &jsonl, 2, |_| {}).unwrap();
    // The same ids with another base: the records no longer count.
    let mut edited = trials[..2].to_vec();
    for t in &mut edited {
        t.config.hold_s = 0.25;
    }
    assert_ne!(edited[0].key().unwrap(), trials[0].key().unwrap());
    assert_eq!(run_missing(&edited, &jsonl, 2, |_| {}).unwrap().len(), 2);
    assert!(run_missing(&edited, &jsonl, 2, |_| {}).unwrap().is_empty());
    // Factors equal to two decimals would share an id: refused.
    let e = StudyFile::from_toml("name = \"x\"\ngoals = [[0.3, -0.2]]\nmass_factors = [1.001, 1.004]\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("id"), "{e}");
    // Repeated trials given to run_missing directly: refused too.
    let twice = vec![trials[0].clone(), trials[0].clone()];
    assert!(run_missing(&twice, &jsonl, 2, |_| {}).is_err());
    // Threads beyond the bound are an error, not a hang.
    assert!(run_missing(&trials, &jsonl, 100_000, |_| {}).is_err());
    assert!(run_missing(&trials, &jsonl, 0, |_| {}).is_err());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_second_run_on_the_same_file_is_refused() {
    let dir = temp_dir("lock");
    let jsonl = dir.join("trials.jsonl");
    let mut c = child(&jsonl, true);
    // Wait until the child holds the lock (its first record is written
    // after the first trial).
    let deadline = Instant::now() + Duration::from_secs(120);
    while lines(&jsonl) < 1 {
        assert!(Instant::now() < deadline);
        std::thread::sleep(Duration::from_millis(20));
    }
    let e = run_missing(&study().trials(), &jsonl, 1, |_| {}).unwrap_err().to_string();
    assert!(e.contains("another run"), "{e}");
    c.kill().unwrap();
    c.wait().unwrap();
    // The lock died with the child.
    run_missing(&study().trials(), &jsonl, 2, |_| {}).unwrap();
    assert_each_once(&jsonl);
    std::fs::remove_dir_all(&dir).unwrap();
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
    let mut child = child(&jsonl, true);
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

#[test]
fn a_preset_is_the_base_the_study_file_is_read_on() {
    use limb_mpc::{Advance, Preset};
    let text = "name = \"p\"\ngoals = [[0.3, -0.2]]\npreset = \"paper\"\n[base]\nhold_s = 0.5\n[base.follower]\nq_step_rad = 0.02\n";
    let s = StudyFile::from_toml(text).unwrap();
    let t = &s.trials()[0];
    assert_eq!(t.preset, Preset::Paper);
    assert_eq!(t.config.follower.advance, Advance::OnePerTick);
    assert_eq!(t.config.follower.q_step_rad, 0.02);
    assert_eq!(t.config.hold_s, 0.5);
    assert!(!t.config.mpc.relax_on_failure);
    // --preset overrides the file's; the records of the two are told apart.
    let r = StudyFile::from_toml_with_preset(text, Some(Preset::Recommended)).unwrap();
    assert_eq!(r.trials()[0].config.mpc, limb_mpc::MpcParams::recommended());
    assert_ne!(r.trials()[0].key().unwrap(), t.key().unwrap());
}

#[test]
fn records_have_one_shape_and_old_lines_still_read() {
    // Two trials, one of which cannot run (a goal the world rejects): on
    // file each is `summary` or `error`, the other null, no `Ok` or `Err`.
    let dir = temp_dir("shape");
    let jsonl = dir.join("trials.jsonl");
    let mut trials = study().trials()[..1].to_vec();
    let mut bad = trials[0].clone();
    bad.id = "bad".into();
    bad.config.contact_distances_m = vec![5.0, 5.0];
    trials.push(bad);
    run_missing(&trials, &jsonl, 1, |_| {}).unwrap();
    let text = std::fs::read_to_string(&jsonl).unwrap();
    for line in text.lines() {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        let (summary, error) = (&v["summary"], &v["error"]);
        assert!(summary.is_null() != error.is_null(), "{line}");
        assert!(summary.get("Ok").is_none() && summary.get("Err").is_none(), "{line}");
        assert!(v["id"].is_string() && v["config"].is_object());
    }
    let records = read_records(&jsonl).unwrap();
    let ok = records.iter().find(|r| r.trial.id != "bad").unwrap();
    assert!(ok.summary.is_ok() && records.iter().any(|r| r.summary.is_err()));
    // The same records in the old encoding read back the same.
    let old: String = text
        .lines()
        .map(|line| {
            let mut v: serde_json::Value = serde_json::from_str(line).unwrap();
            let o = v.as_object_mut().unwrap();
            let (s, e) = (o.remove("summary").unwrap(), o.remove("error").unwrap());
            let legacy =
                if e.is_null() { serde_json::json!({ "Ok": s }) } else { serde_json::json!({ "Err": e }) };
            o.insert("summary".into(), legacy);
            format!("{v}\n")
        })
        .collect();
    let legacy = dir.join("legacy.jsonl");
    std::fs::write(&legacy, old).unwrap();
    assert_eq!(read_records(&legacy).unwrap(), records);
}

#[test]
fn the_goal_study_lies_in_the_papers_goal_range() {
    // examples/studies/goals.toml (the reconstruction of Fig. 4) against
    // limb_sim::paper's range, which Python's gym draws random goals from.
    use limb_sim::paper::{GOAL_STUDY_MAX_KNEE_RAD, GOAL_STUDY_SHANK_RAD, GOAL_STUDY_THIGH_RAD};
    let text = include_str!("../../../examples/studies/goals.toml");
    let study = StudyFile::from_toml(text).expect("goals.toml");
    assert_eq!(study.goals.len(), limb_sim::paper::FIG4_GOALS);
    // The grid is written to 3 decimals (pi/20 as 0.157).
    let within = |v: f64, [lo, hi]: [f64; 2]| lo - 5e-4 <= v && v <= hi + 5e-4;
    for g in &study.goals {
        assert!(within(g[0], GOAL_STUDY_THIGH_RAD) && within(g[1], GOAL_STUDY_SHANK_RAD), "{g:?}");
        assert!(g[1] - g[0] <= GOAL_STUDY_MAX_KNEE_RAD, "{g:?} hyperextends the knee");
    }
}

/// Rewrite every line of `jsonl` through `edit`.
fn edit_lines(jsonl: &Path, edit: impl Fn(&mut serde_json::Map<String, serde_json::Value>)) {
    let text = std::fs::read_to_string(jsonl).unwrap();
    let out: String = text
        .lines()
        .map(|line| {
            let mut v: serde_json::Value = serde_json::from_str(line).unwrap();
            edit(v.as_object_mut().unwrap());
            format!("{v}\n")
        })
        .collect();
    std::fs::write(jsonl, out).unwrap();
}

#[test]
fn records_carry_their_build_and_a_resume_reruns_another_builds() {
    use limb_sim::study::{FINGERPRINT, RECORD_SCHEMA, records_of_this_build};
    let dir = temp_dir("fingerprint");
    let jsonl = dir.join("trials.jsonl");
    let mut trials = study().trials()[..2].to_vec();
    let mut bad = trials[0].clone();
    bad.id = "bad".into();
    bad.config.contact_distances_m = vec![5.0, 5.0];
    trials.push(bad);
    assert_eq!(run_missing(&trials, &jsonl, 2, |_| {}).unwrap().len(), 3);
    let records = read_records(&jsonl).unwrap();
    assert!(records.iter().all(|r| r.schema == RECORD_SCHEMA && r.fingerprint == FINGERPRINT));
    // The contact beyond the limb is a refusal of the configuration: it
    // stands on resume, as do the metrics.
    let refused = records.iter().find(|r| r.trial.id == "bad").unwrap();
    assert!(refused.refused && refused.summary.is_err());
    assert!(run_missing(&trials, &jsonl, 2, |_| {}).unwrap().is_empty());
    assert_eq!(records_of_this_build(&jsonl).unwrap().0.len(), 3);

    // Another build's records: the report refuses them, a resume runs
    // their trials again, and then the report leaves the old ones out.
    edit_lines(&jsonl, |o| {
        o.insert("fingerprint".into(), "0.0.0+another".into());
    });
    assert!(records_of_this_build(&jsonl).unwrap_err().to_string().contains("another"));
    assert_eq!(run_missing(&trials, &jsonl, 2, |_| {}).unwrap().len(), 3);
    let (ours, world) = records_of_this_build(&jsonl).unwrap();
    assert_eq!((ours.len(), world.as_str()), (3, ""));

    // An error that is not a refusal (a world that failed) runs again.
    edit_lines(&jsonl, |o| {
        if o["id"] == "bad" {
            o.remove("refused");
        }
    });
    assert_eq!(run_missing(&trials, &jsonl, 2, |_| {}).unwrap().len(), 1);
    assert!(run_missing(&trials, &jsonl, 2, |_| {}).unwrap().is_empty());
    let (ours, _) = records_of_this_build(&jsonl).unwrap();
    assert!(ours.iter().find(|r| r.trial.id == "bad").unwrap().refused);

    // A line of a newer schema is not read as a record.
    edit_lines(&jsonl, |o| {
        o.insert("schema".into(), (RECORD_SCHEMA + 1).into());
    });
    let found = limb_sim::study::read_record_file(&jsonl).unwrap();
    assert!(found.records.is_empty() && found.rejected.iter().all(|(_, e)| e.contains("newer version")));
    // Lines without a schema are of schema 1, without a fingerprint.
    edit_lines(&jsonl, |o| {
        o.remove("schema");
        o.remove("fingerprint");
    });
    let old = read_records(&jsonl).unwrap();
    assert!(!old.is_empty() && old.iter().all(|r| r.schema == 1 && r.fingerprint.is_empty()));
}

#[test]
fn the_store_a_runner_writes_through_is_open_to_one_writer_and_knows_its_records() {
    use limb_sim::study::{Store, TrialRecord};
    let dir = temp_dir("store");
    let jsonl = dir.join("trials.jsonl");
    let trials = study().trials();
    run_missing(&trials[..2], &jsonl, 1, |_| {}).unwrap();
    let store = Store::open(&jsonl, "", |_, _| {}).unwrap();
    // While it is open, neither a run nor a second store may write the file.
    assert!(matches!(run_missing(&trials, &jsonl, 1, |_| {}), Err(limb_sim::SimError::Locked { .. })));
    assert!(matches!(Store::open(&jsonl, "", |_, _| {}), Err(limb_sim::SimError::Locked { .. })));
    let key0 = trials[0].key().unwrap();
    assert!(store.has(&key0) && !store.has(&trials[2].key().unwrap()));
    assert_eq!(store.get(&key0).unwrap().trial.id, trials[0].id);
    // A record appended by hand counts for a later run: it does not run.
    let mut made = store.get(&key0).unwrap().clone();
    made.trial = trials[2].clone();
    made.key = trials[2].key().unwrap();
    let rec = TrialRecord::of_this_build(made.trial, made.key, made.summary, false, 0.0, "");
    store.append(&rec).unwrap();
    drop(store);
    let ran = run_missing(&trials, &jsonl, 2, |_| {}).unwrap();
    assert_eq!(ran.len(), trials.len() - 3);
    assert_each_once(&jsonl);
}
