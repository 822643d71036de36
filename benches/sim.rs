//! The simulator: one physics step (1 kHz, impedance law + Rapier + contact
//! reading) and a whole Goal-1 trial, of the leg and of the arm (any
//! limb's world must be no slower per link and effector than the leg's).
//!
//! `cargo bench --bench sim`

use criterion::{Criterion, criterion_group, criterion_main};
use limb::mpc::Preset;
use limb::sim::trial::GOAL_1;
use limb::sim::{LimbPreset, SimWorld, TrialConfig, WorldConfig, run_trial};
use std::hint::black_box;

/// Print how many times real time one run of `trial` is (after a run to
/// warm up).
fn real_time(name: &str, trial: &TrialConfig) {
    let r = run_trial(trial).expect("trial");
    let t = std::time::Instant::now();
    let _ = run_trial(trial).expect("trial");
    let wall = t.elapsed().as_secs_f64();
    let sim = r.summary.simulated_s;
    eprintln!("{name}: {sim:.1} s simulated in {wall:.2} s wall = {:.0}x real time", sim / wall);
}

fn bench(c: &mut Criterion) {
    let cfg = WorldConfig::default();
    let mut world = SimWorld::new(&cfg, &[0.2, -0.1], &[0.2, 0.198]).expect("world");
    let x = world.sense().contact_m;
    let lift = nalgebra::Vector2::new(0.0, 0.08);
    world.set_equilibrium(&[x[0] + lift, x[1] + lift * 0.5]).expect("x_eq");
    world.step_n(2000).expect("settle");
    c.bench_function("physics step (leg on effectors)", |b| b.iter(|| world.step().expect("step")));
    let arm = LimbPreset::Arm.trial(Preset::Recommended).expect("arm");
    let mut arm_world = SimWorld::new(&arm.world, &arm.start_rad, &arm.contact_distances_m).expect("world");
    let x = arm_world.sense().contact_m;
    let lift = nalgebra::Vector2::new(0.0, 0.02);
    arm_world.set_equilibrium(&[x[0] + lift, x[1] + lift]).expect("x_eq");
    arm_world.step_n(2000).expect("settle");
    c.bench_function("physics step (arm on effectors)", |b| b.iter(|| arm_world.step().expect("step")));

    let trial = TrialConfig::to_goal(GOAL_1);
    real_time("Goal-1 trial", &trial);
    let mut g = c.benchmark_group("trial");
    g.sample_size(10);
    g.bench_function("whole Goal-1 trial (nominal)", |b| {
        b.iter(|| run_trial(black_box(&trial)).expect("trial"))
    });
    real_time("arm trial (its default goal)", &arm);
    g.bench_function("whole arm trial (its default goal)", |b| {
        b.iter(|| run_trial(black_box(&arm)).expect("trial"))
    });
    // The 18-trial robustness study of Section V-B on 2 threads.
    let study_path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/studies/robustness.toml");
    let text = std::fs::read_to_string(study_path).expect("study file");
    let trials = limb::sim::study::StudyFile::from_toml(&text).expect("study").trials();
    g.bench_function("robustness study (18 trials, 2 threads)", |b| {
        b.iter(|| {
            let dir = std::env::temp_dir().join(format!("limb-bench-{}", std::process::id()));
            let _ = std::fs::remove_dir_all(&dir);
            let r =
                limb::sim::study::run_missing(&trials, &dir.join("trials.jsonl"), 2, |_| {}).expect("study");
            assert_eq!(r.len(), 18);
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
