//! The simulator: one physics step (1 kHz, impedance law + Rapier + contact
//! reading) and a whole Goal-1 trial.
//!
//! `cargo bench --bench sim`

use criterion::{Criterion, criterion_group, criterion_main};
use limb::sim::trial::GOAL_1;
use limb::sim::{SimWorld, TrialConfig, WorldConfig, run_trial};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let cfg = WorldConfig::default();
    let mut world = SimWorld::new(&cfg, &[0.2, -0.1], &[0.2, 0.198]).expect("world");
    let x = world.sense().contact_m;
    let lift = nalgebra::Vector2::new(0.0, 0.08);
    world.set_equilibrium(&[x[0] + lift, x[1] + lift * 0.5]).expect("x_eq");
    world.step_n(2000).expect("settle");
    c.bench_function("physics step (leg on effectors)", |b| b.iter(|| world.step().expect("step")));

    let trial = TrialConfig::to_goal(GOAL_1);
    let r = run_trial(&trial).expect("trial");
    let t = std::time::Instant::now();
    let _ = run_trial(&trial).expect("trial");
    let wall = t.elapsed().as_secs_f64();
    eprintln!(
        "Goal-1 trial: {:.1} s simulated in {:.2} s wall = {:.0}x real time",
        r.summary.simulated_s,
        wall,
        r.summary.simulated_s / wall
    );
    let mut g = c.benchmark_group("trial");
    g.sample_size(10);
    g.bench_function("whole Goal-1 trial (nominal)", |b| {
        b.iter(|| run_trial(black_box(&trial)).expect("trial"))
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
