//! The example CLIs as a user meets them (issue 14): each its own `--help`,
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
    assert!(matches!(status.code(), Some(0) | Some(1)), "{status:?}: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(dir.join("summary.json").exists() && dir.join("timeseries.csv").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
