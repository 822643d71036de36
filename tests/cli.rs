//! The example CLIs as a user meets them: each its own `--help`,
//! `--out` checked before any work, negative `--goal` values, no panic on a
//! closed pipe, `--threads` bounded. `cargo test` builds the examples; this
//! runs the built binaries.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use std::io::Read;
use std::path::PathBuf;
use std::process::{Command, Stdio};

/// A built example: `target/<profile>/examples/<name>`, beside this test's
/// `deps` folder.
fn example(name: &str) -> Command {
    let exe = std::env::current_exe().unwrap();
    let profile_dir = exe.parent().and_then(|d| d.parent()).unwrap();
    let path: PathBuf = profile_dir.join("examples").join(name);
    assert!(path.exists(), "{} not built", path.display());
    let mut c = Command::new(path);
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

fn run(c: &mut Command) -> (i32, String, String) {
    let out = c.output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn each_example_has_its_own_help() {
    let (code, out, _) = run(example("lift_leg").arg("--help"));
    assert_eq!(code, 0);
    assert!(out.contains("lift_leg") && out.contains("--preset") && out.contains("--goal"), "{out}");
    let (code, out, _) = run(example("evaluate").arg("--help"));
    assert_eq!(code, 0);
    assert!(out.contains("evaluate") && out.contains("--preset") && out.contains("--threads"), "{out}");
}

#[test]
fn a_bad_out_is_refused_before_any_work_naming_the_path() {
    let (code, out, err) = run(example("lift_leg").args(["--out", "/proc/limb-no/such"]));
    assert_eq!(code, 2, "{out}{err}");
    assert!(err.contains("/proc/limb-no/such"), "{err}");
    assert!(!out.contains("Lifting"), "a trial ran: {out}");
    let (code, _, err) = run(example("evaluate").args(["--study", "goals", "--out", "/proc/limb-no/such"]));
    assert_eq!(code, 2);
    assert!(err.contains("/proc/limb-no/such"), "{err}");
}

#[test]
fn negative_goal_values_are_values_not_flags() {
    // The goal is parsed (then refused or accepted by the trial's checks),
    // never taken for an unknown flag; the bad --out stops it before a run.
    let (code, _, err) =
        run(example("lift_leg").args(["--goal", "-0.1,-0.3", "--out", "/proc/limb-no/such"]));
    assert_eq!(code, 2, "{err}");
    assert!(!err.contains("unexpected argument"), "{err}");
}

#[test]
fn threads_beyond_the_bound_are_an_error_not_a_hang() {
    let (code, _, err) =
        run(example("evaluate").args(["--study", "goals", "--threads", "100000", "--out", "/tmp"]));
    assert_eq!(code, 2);
    assert!(err.contains("--threads"), "{err}");
}

#[test]
fn a_closed_pipe_is_not_a_panic_and_the_files_are_written() {
    let dir = std::env::temp_dir().join(format!("limb-cli-pipe-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut child = example("lift_leg")
        .args(["--goal", "0.3,-0.05", "--out"])
        .arg(&dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Read the first line, then close the pipe (as `| head -1` does).
    let mut stdout = child.stdout.take().unwrap();
    let mut first = [0u8; 16];
    let _ = stdout.read(&mut first).unwrap();
    drop(stdout);
    let mut err = String::new();
    child.stderr.take().unwrap().read_to_string(&mut err).unwrap();
    let status = child.wait().unwrap();
    // The lift succeeds, and a closed stdout is not an error of the run.
    assert_eq!(status.code(), Some(0), "{status:?}: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(dir.join("summary.json").exists() && dir.join("timeseries.csv").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn lift_leg_lifts_the_arm_and_a_limb_file_and_refuses_a_bad_limb() {
    // `lift_leg --limb arm` lifts the arm, writes
    // the usual outputs and exits 0; a limb file runs the same way.
    for limb in ["arm", "crates/limb-sim/limbs/leg3.toml"] {
        let dir = std::env::temp_dir().join(format!("limb-cli-{}-{}", limb.len(), std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let (code, out, err) = run(example("lift_leg").args(["--limb", limb, "--out"]).arg(&dir));
        // Both lifts succeed (each limb's default goal).
        assert_eq!(code, 0, "{out}\n{err}");
        if limb == "arm" {
            assert!(out.contains("Lifting the arm"), "{out}");
        }
        for f in ["summary.json", "timeseries.csv", "angles.png", "forces.png", "slip.png", "poses.png"] {
            assert!(dir.join(f).exists(), "{limb}: {f} missing");
        }
        let csv = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
        let m = if limb == "arm" { 2 } else { 3 };
        assert!(csv.lines().next().unwrap().contains(&format!("q{}_rad", m - 1)), "{limb}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
    let (code, _, err) = run(example("lift_leg").args(["--limb", "tail", "--out", "/tmp"]));
    assert_eq!(code, 2);
    assert!(err.contains("limb"), "{err}");
    let (code, _, err) =
        run(example("lift_leg").args(["--limb", "arm", "--goal", "0.4,0.8,0.1", "--out", "/tmp"]));
    assert_eq!(code, 2);
    assert!(err.contains("--goal needs one angle per link (2)"), "{err}");
}
