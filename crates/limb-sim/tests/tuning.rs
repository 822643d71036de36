//! The tuning code's runs: the summaries of a setting come from the study
//! store and a second call runs nothing again; the enforcing outcome counts
//! what the summaries say; the measuring runs trip no check, read
//! every tick's extremes and resume.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use std::sync::atomic::{AtomicUsize, Ordering};

use limb_mpc::SafetyParams;
use limb_sim::TrialConfig;
use limb_sim::study::{RunEvent, StudyFile, StudyTrial};
use limb_sim::tuning::{self, Counted};

/// Two short trials (small moves, short hold and settle).
fn trials() -> Vec<StudyTrial> {
    StudyFile::from_toml(
        "name = \"tuning-test\"\ngoals = [[0.3, -0.2], [0.25, -0.15]]\n[base]\nhold_s = 0.5\nsettle_s = 0.5\n",
    )
    .unwrap()
    .trials()
}

/// A fresh folder for one test's records.
fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("limb-tuning-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// A run's progress callback that counts the trials it ran in `ran`.
fn counting(ran: &AtomicUsize) -> impl Fn(RunEvent<'_>) + Sync + Copy + '_ {
    move |e| {
        if matches!(e, RunEvent::Done(_)) {
            ran.fetch_add(1, Ordering::Relaxed);
        }
    }
}

#[test]
fn summaries_come_from_the_store_and_resume() {
    let dir = scratch("store");
    let jsonl = dir.join("trials.jsonl");
    let ran = AtomicUsize::new(0);
    let count = counting(&ran);
    let stiffer = |cfg: &mut TrialConfig| cfg.mpc.min_stability_nm_per_rad = Some(1.0);
    let first = tuning::summaries(&trials(), &stiffer, &jsonl, 2, count).unwrap();
    assert_eq!(ran.load(Ordering::Relaxed), 2);
    assert!(first.iter().all(|s| s.as_ref().is_some_and(|s| s.success)), "{first:?}");
    // The setting is part of each record: the trials ran with it.
    let again = tuning::summaries(&trials(), &stiffer, &jsonl, 2, count).unwrap();
    assert_eq!(ran.load(Ordering::Relaxed), 2, "a second call ran trials again");
    assert_eq!(first, again);
    // Another setting is another trial: it runs.
    tuning::summaries(&trials(), &|_| {}, &jsonl, 2, count).unwrap();
    assert_eq!(ran.load(Ordering::Relaxed), 4);

    let outcome =
        tuning::enforced(&trials(), &SafetyParams::default(), &dir.join("e.jsonl"), 2, |_| {}).unwrap();
    assert_eq!((outcome.trials, outcome.slip_stops), (2, 0));
    assert_eq!(outcome.reached, outcome.reachable);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn measuring_reads_every_tick_of_the_counted_trials_and_resumes() {
    let dir = scratch("measure");
    let jsonl = dir.join("trials.jsonl");
    let ran = AtomicUsize::new(0);
    let count = counting(&ran);
    let r = tuning::measure(&trials(), &|_| {}, Counted::Succeeded, &jsonl, 2, count).unwrap();
    assert_eq!((r.trials, r.succeeded), (2, 2));
    // Readings of real lifts: forces held between f_break and f_discomfort,
    // some motion without progress, the friction ratio a ratio.
    assert!(r.min_normal_n > 0.0 && r.max_normal_n < 150.0, "{r:?}");
    assert!(r.min_normal_n <= r.max_normal_n);
    assert!(r.stall_s >= 0.0 && r.stall_s.is_finite(), "{r:?}");
    assert!((0.0..1.0).contains(&r.friction_ratio), "{r:?}");
    // The limits by the measured limits' rule are at least twice each reading.
    let limits = r.limits();
    assert!(limits.stall_s >= 2.0 * r.stall_s);
    assert!(limits.max_mismatch_rad.unwrap() >= 2.0 * r.mismatch_rad);
    // The summaries' extremes are those of every tick of the same trials
    // run in memory.
    let rows: Vec<limb_sim::TickRow> = trials()
        .iter()
        .flat_map(|t| {
            let mut cfg = t.config.clone();
            cfg.safety = SafetyParams { sensor_noise: cfg.safety.sensor_noise, ..tuning::measuring() };
            limb_sim::run_trial(&cfg).unwrap().timeseries
        })
        .collect();
    let most = |f: &dyn Fn(&limb_sim::TickRow) -> Option<f64>| {
        rows.iter().filter_map(f).fold(f64::NEG_INFINITY, f64::max)
    };
    let least = |f: &dyn Fn(&limb_sim::TickRow) -> Option<f64>| {
        rows.iter().filter_map(f).fold(f64::INFINITY, f64::min)
    };
    assert_eq!(r.mismatch_rad, most(&|t| t.readings.mismatch_rad));
    assert_eq!(r.stall_s, most(&|t| t.readings.stalled_s));
    assert_eq!(r.min_normal_n, least(&|t| t.readings.normal_force_n.iter().copied().reduce(f64::min)));
    assert_eq!(r.max_normal_n, most(&|t| t.readings.normal_force_n.iter().copied().reduce(f64::max)));
    assert_eq!(
        r.rate_n_per_s,
        most(&|t| t.readings.force_rate_n_per_s.iter().map(|v| v.abs()).reduce(f64::max))
    );
    assert_eq!(r.stability_nm_per_rad, least(&|t| t.readings.stability_nm_per_rad));
    assert_eq!(r.slip_m, most(&|t| t.readings.slip_m.iter().map(|v| v.abs()).reduce(f64::max)));
    assert_eq!(r.friction_ratio, most(&|t| t.readings.friction_ratio.iter().copied().reduce(f64::max)));
    // A second call reads the store and runs nothing.
    let again = tuning::measure(&trials(), &|_| {}, Counted::Succeeded, &jsonl, 2, count).unwrap();
    assert_eq!(ran.load(Ordering::Relaxed), 2, "a second call ran trials again");
    assert_eq!(again, r);
    let _ = std::fs::remove_dir_all(&dir);
}
