//! The tuning pages, written from what the tuning runs counted: every
//! value lands in its place, and each branch of their prose (the rotation's
//! verdict, the MuJoCo records present or not) says what it should.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use limb_report::tuning::controller::{
    Chosen, ControllerTuning, Light, LimbTried, Tried, controller_page, light_sections,
};
use limb_report::tuning::rotation::{RotationComparison, Row, WorldLimits, rotation_page};
use limb_report::tuning::safety::{MujocoSet, Reading, SafetyTuning, SlipRun, TuningSet, safety_page};

fn tried(setting: &str, succeeded: usize) -> Tried {
    Tried { setting: setting.into(), succeeded, trials: 144, peak: "101.5".into(), contact_lost: 2 }
}

fn light() -> Light {
    let limb = |name: &str| LimbTried {
        limb: name.into(),
        tried: vec![tried("none", 40), tried("0.5", 41)],
        rule: "0.5".into(),
        best: 41,
        now: "0.5".into(),
    };
    Light {
        light_margins: vec![limb("arm"), limb("leg3")],
        light_pads: vec![limb("arm")],
        arm_now: "2.5".into(),
        leg3_now: None,
    }
}

#[test]
fn the_controller_page_shows_every_setting_and_choice() {
    let t = ControllerTuning {
        margins: vec![tried("none", 131), tried("3", 137)],
        reserves: vec![tried("0.1", 137)],
        light: light(),
        chosen: vec![Chosen {
            name: "RECOMMENDED_FRICTION_RESERVE".into(),
            rule: "0.1".into(),
            default: "0.1".into(),
        }],
    };
    let page = controller_page(&t, "0.1.0+test").unwrap();
    assert!(
        page.starts_with("# Tuning the recommended controller\n\nComputed by build `0.1.0+test`"),
        "{page}"
    );
    assert!(page.contains("| none | 131/144 | 101.5 |\n| 3 | 137/144 | 101.5 |\n"), "{page}");
    assert!(page.contains("| arm | 0.5 | 41/144 |"), "{page}");
    assert!(
        page.contains(
            "most successes: arm 0.5 (most successes 41; now 0.5), leg3 0.5 (most successes 41; now 0.5)."
        ),
        "{page}"
    );
    assert!(page.contains("| arm | 0.5 | 41/144 | 2 |"), "{page}");
    assert!(page.contains("arm 0.5 N (most successes 41). Now: arm 2.5 N"), "{page}");
    assert!(page.contains("leg3 the paper's 5 N (crates/limb-sim/limbs/leg3.toml)"), "{page}");
    assert!(page.ends_with("| `RECOMMENDED_FRICTION_RESERVE` | 0.1 | 0.1 |\n"), "{page}");
    // The light limbs' sections alone are the same text.
    let sections = light_sections(&t.light).unwrap();
    assert!(page.contains(&sections), "{sections}");
    assert!(!sections.contains("## Chosen"));
}

fn comparison(totals: [[usize; 2]; 2], better: Option<(&str, bool)>) -> RotationComparison {
    RotationComparison {
        limits: vec![WorldLimits {
            rotation: "passive".into(),
            mismatch: "0.28".into(),
            moment: "2.0".into(),
            stall: "26".into(),
        }],
        rows: vec![Row {
            limits: "default".into(),
            preset: "paper".into(),
            rotation: "passive".into(),
            goals: "22/25".into(),
            table: "16/18".into(),
            mean_slip: "0.020".into(),
            largest_slip: "0.100".into(),
            mean_force: "80.0".into(),
        }],
        totals,
        current: "Passive".into(),
        better: better.map(|(b, is)| (b.to_string(), is)),
    }
}

#[test]
fn the_rotation_page_says_which_rotation_wins() {
    let tie = rotation_page(&comparison([[40, 38], [41, 41]], None)).unwrap();
    assert!(tie.contains("| passive | 0.28 | 2.0 | 26 |"), "{tie}");
    assert!(tie.contains("| default | `paper` | passive | 22/25 | 16/18 | 0.020 | 0.100 | 80.0 |"), "{tie}");
    assert!(tie.contains(
        "with the default limits passive 40, servo 38; with each world's own limits passive 41, servo 41."
    ));
    assert!(tie.contains("the two tie, so the default stays Passive"), "{tie}");
    let kept = rotation_page(&comparison([[40, 38], [42, 41]], Some(("Passive", true)))).unwrap();
    assert!(kept.contains("Passive is better, and it is the default."), "{kept}");
    let change =
        rotation_page(&comparison([[40, 38], [40, 41]], Some(("Servo { rate_per_s: 5.0 }", false)))).unwrap();
    assert!(
        change
            .contains("Servo { rate_per_s: 5.0 } is better, and the default is Passive: CHANGE THE DEFAULT"),
        "{change}"
    );
}

fn safety(mujoco: bool) -> SafetyTuning {
    SafetyTuning {
        set: TuningSet { trials: 144, counted: 130, sensor_events: 0 },
        population: TuningSet { trials: 800, counted: 600, sensor_events: 3 },
        readings: vec![Reading {
            what: "largest slip (m)".into(),
            set: "0.0040".into(),
            population: "0.0061".into(),
            limit: "0.013".into(),
        }],
        mujoco: mujoco.then(|| MujocoSet {
            world: "mujoco-test".into(),
            trials: 120,
            mismatch: "0.1000".into(),
            stall: "9.0000".into(),
        }),
        slip: vec![SlipRun {
            limit: "0.013".into(),
            set: "Rapier tuning set".into(),
            trials: 144,
            stops: 1,
            overshoot: "0.0005".into(),
        }],
        mujoco_enforced: mujoco,
        slip_step_mm: "1".into(),
        chosen: vec![Chosen { name: "DEFAULT_SLIP_M".into(), rule: "0.013".into(), default: "0.013".into() }],
        moment_default: "2".into(),
        reached: 500,
        reachable: 520,
    }
}

#[test]
fn the_safety_page_says_which_worlds_its_rule_spans() {
    let page = safety_page(&safety(true), "0.1.0+test").unwrap();
    assert!(
        page.contains("Tuning set: 144 trials, 130 succeeded. Tuning population: 800 trials, 600 counted."),
        "{page}"
    );
    assert!(page.contains("| largest slip (m) | 0.0040 | 0.0061 | 0.013 |"), "{page}");
    assert!(
        page.contains("| trials with a sensor event (these checks at their defaults) | 0 | 3 | |"),
        "{page}"
    );
    assert!(page.contains("world `mujoco-test`"), "{page}");
    assert!(page.contains("in steps of 1 mm") && page.contains("criterion (0.015 m)"), "{page}");
    assert!(page.contains("| 0.013 | Rapier tuning set | 144 | 1 | 0.0005 |"), "{page}");
    assert!(page.ends_with("reached of reachable goals with the defaults: 500/520.\n"), "{page}");
    assert!(!page.contains("No MuJoCo"), "{page}");
    // Without MuJoCo's records the page says so, before the slip table, not in it.
    let page = safety_page(&safety(false), "0.1.0+test").unwrap();
    assert!(page.contains("No MuJoCo tuning records of this build"), "{page}");
    let note = page.find("(No MuJoCo records of the tuning set enforcing").unwrap();
    let table = page.find("| slip limit (m) |").unwrap();
    assert!(note < table, "{page}");
}
