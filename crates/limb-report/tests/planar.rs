//! The planar results page and the README's headline, written from a few
//! records of the reported studies (`tests/fixtures/records.jsonl`: two
//! goals of the grid, one succeeded and one not, Table I's nominal Goal 1
//! trial, the fault study's force bias, a body of the population, a goal of
//! the arm; all of the `recommended` preset, copied from a run of the
//! studies).

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use std::path::{Path, PathBuf};

use limb_report::ReportError;
use limb_report::planar::{Sources, refresh_headline, results_page};
use limb_sim::study::{TrialRecord, read_records};

fn fixture() -> Vec<TrialRecord> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/records.jsonl");
    let records = read_records(&path).unwrap();
    // A record the present TrialRecord no longer reads is left out by
    // read_records: then the fixture is to be copied again from a run.
    assert_eq!(records.len(), 6, "the fixture's records no longer all parse");
    records
}

/// A fresh, empty folder for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("limb-report-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Every source in `dir`, none of them there but what a test writes.
fn sources<'a>(dir: &'a Path, study3d: &'a Path) -> Sources<'a> {
    Sources { runs: dir, worlds: dir, study3d, unsupervised_population: dir, exact_population: dir }
}

#[test]
fn the_page_counts_its_records_and_draws_its_plots() {
    let dir = scratch("page");
    let docs = dir.join("docs");
    let page = results_page(&fixture(), &sources(&dir, &dir.join("study3d.jsonl")), &docs).unwrap();
    assert!(!page.contains("{{") && !page.contains("{%"), "a template left unfilled");
    // The goal study: one of its two goals succeeded, the other is listed
    // among the failures.
    assert!(page.contains("| `recommended` | 1/2 |"), "{page}");
    assert!(page.contains("- `recommended` `goals/g00-kmedium-m1.00-l1.00`"), "{page}");
    // Table I: the nominal Goal 1 trial, over the rows and the distinct
    // configurations.
    assert!(page.contains("| goal1 | `recommended` | 1/1 | 1/1 |"), "{page}");
    // The fault study, and the bias paragraph computed for its start pose.
    assert!(page.contains("| recommended | d-force-bias-10n |"), "{page}");
    assert!(page.contains("`recommended`: 1 of 1 fault trials meet the criteria."), "{page}");
    assert!(page.contains("At the start pose [0.2, -0.1] rad the +10 N bias adds"), "{page}");
    // The population's one body, and the other limbs.
    assert!(page.contains("| population | 1 | 1 |"), "{page}");
    assert!(page.contains("## Other limbs"), "{page}");
    // No worlds' or 3D records: no such sections.
    assert!(!page.contains("## Worlds") && !page.contains("## Three dimensions"), "{page}");
    for plot in ["fig4_goals.png", "population.png"] {
        assert!(docs.join(plot).is_file(), "{plot} not drawn");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn without_records_the_page_has_no_study_sections() {
    let dir = scratch("empty");
    let page = results_page(&[], &sources(&dir, &dir.join("study3d.jsonl")), &dir.join("docs")).unwrap();
    assert!(page.starts_with("# Results: the paper's evaluation in this simulator\n"), "{page}");
    assert!(page.contains("## The presets") && page.contains("## Every failure"), "{page}");
    assert!(page.contains("which criterion failed and when\n\nNone.\n"), "{page}");
    for section in ["## Table I", "## Fig. 4", "## A population", "## Faults", "## Other limbs"] {
        assert!(!page.contains(section), "{section} without records");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_run_file_that_is_not_json_is_an_error_naming_it() {
    let dir = scratch("run");
    std::fs::write(dir.join("run-recommended.json"), "not json").unwrap();
    let err =
        results_page(&fixture(), &sources(&dir, &dir.join("study3d.jsonl")), &dir.join("docs")).unwrap_err();
    assert!(
        matches!(&err, ReportError::RunFile { path, .. } if path.ends_with("run-recommended.json")),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_headline_replaces_what_is_between_its_markers_only() {
    let dir = scratch("readme");
    let readme = dir.join("README.md");
    std::fs::write(&readme, "before\n<!-- results:begin -->\nold\n<!-- results:end -->\nafter\n").unwrap();
    assert!(refresh_headline(&readme, &fixture()).unwrap());
    let text = std::fs::read_to_string(&readme).unwrap();
    assert!(text.starts_with("before\n<!-- results:begin -->\n| | goal study |"), "{text}");
    assert!(text.ends_with("<!-- results:end -->\nafter\n"), "{text}");
    assert!(!text.contains("old"), "{text}");
    // Goal study 1/2, Table I 1/1, and the nominal Goal 1 trial's numbers.
    assert!(text.contains("| `recommended` | 1/2 | 1/1 |"), "{text}");
    // Without markers the file is left as it is; without a file, an error.
    std::fs::write(&readme, "no markers\n").unwrap();
    assert!(!refresh_headline(&readme, &fixture()).unwrap());
    assert_eq!(std::fs::read_to_string(&readme).unwrap(), "no markers\n");
    let missing = dir.join("missing.md");
    assert!(matches!(refresh_headline(&missing, &fixture()), Err(ReportError::Io { .. })));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_reported_records_are_this_builds_of_current_trials_in_the_studies_order() {
    let mut all = fixture();
    // The studies define the fixture's trials, the other way round.
    let known: Vec<_> = all.iter().rev().map(|r| r.trial.clone()).collect();
    // A record whose trial no study defines now, and one of another build
    // only (the trial of which is current).
    let mut stale = all[0].clone();
    stale.key = "no-such-trial".into();
    let mut old = all.pop().unwrap();
    old.fingerprint = "0.0.0+another".into();
    all.push(stale);
    all.push(old.clone());
    let reported = limb_report::planar::records::reported(all, &known).unwrap();
    assert_eq!(reported.stale, 1);
    assert_eq!(reported.other_build_only.len(), 1);
    assert_eq!(reported.other_build_only[0].key, old.key);
    let ids: Vec<&str> = reported.records.iter().map(|r| r.trial.id.as_str()).collect();
    let expected: Vec<&str> = known.iter().skip(1).map(|t| t.id.as_str()).collect();
    assert_eq!(ids, expected);
}

#[test]
fn a_needless_stop_whose_twin_lost_a_contact_is_counted_apart() {
    use limb_mpc::{Response, SafetyEvent, SafetyEventKind};
    let dir = scratch("twin");
    let mut records = fixture();
    let body = records.iter().position(|r| r.trial.study == "population").unwrap();
    // The body's lift stopped by the supervisor ...
    let mut twin = records[body].clone();
    let stopped = records[body].summary.as_mut().unwrap();
    stopped.success = false;
    stopped.status = limb_sim::TrialStatus::SafetyStop {
        event: SafetyEventKind::SolverFailure { ticks: 3, status: "Relaxed".into() },
        t_s: 20.0,
    };
    // ... which, with the supervisor observing only, succeeded while one
    // pad's true normal force fell below f_break.
    twin.trial.config.safety.enforce = false;
    twin.fingerprint = limb_sim::study::FINGERPRINT.into();
    let lost = SafetyEvent {
        t_s: 18.0,
        kind: SafetyEventKind::ContactLost { contact: 0, normal_force_n: 1.0 },
        response: Response::None,
    };
    twin.summary.as_mut().unwrap().events_on_true_signals = vec![lost];
    std::fs::write(dir.join("trials.jsonl"), serde_json::to_string(&twin).unwrap() + "\n").unwrap();
    let page = results_page(&records, &sources(&dir, &dir.join("study3d.jsonl")), &dir.join("docs")).unwrap();
    let row = page.lines().find(|l| l.starts_with("| population | 0 |")).expect("the stops' row");
    let cells: Vec<&str> = row.split(" | ").collect();
    // Safety stops, needless, of those the twin lost a contact, of the
    // succeeded (none now) the twin lost a contact.
    assert_eq!(&cells[5..9], ["1", "1 (1 of reachable goals)", "1 of 1", "0 of 0"], "{row}");
    // Without the contact lost, the needless stop is not counted apart.
    twin.summary.as_mut().unwrap().events_on_true_signals.clear();
    std::fs::write(dir.join("trials.jsonl"), serde_json::to_string(&twin).unwrap() + "\n").unwrap();
    let page = results_page(&records, &sources(&dir, &dir.join("study3d.jsonl")), &dir.join("docs")).unwrap();
    let row = page.lines().find(|l| l.starts_with("| population | 0 |")).expect("the stops' row");
    assert!(row.contains("| 1 (1 of reachable goals) | 0 of 1 | 0 of 0 |"), "{row}");
    let _ = std::fs::remove_dir_all(&dir);
}
