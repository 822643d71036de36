//! What the safety supervision costs: a whole supervised Goal-1 lift and
//! return (every tick: the monitor's checks, the task, the controller step)
//! against the bare task and controller on the same measured states, the
//! monitor's checks alone, and the reachability check of one pose. The
//! supervision's cost is also measured directly: each iteration runs the
//! bare lift and the supervised lift back to back (which goes first
//! alternating), so that both read the same moment of the machine, and
//! reports the supervised less the bare time.
//!
//! `cargo bench --bench supervisor`

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use limb::model::{LimbModel, Stiffness, Vector};
use limb::mpc::quasistatic::QuasistaticPlant;
use limb::mpc::{
    Controller, EstimatorParams, FollowerParams, GravityEstimator, Measurement, MpcParams, MpcState,
    Prediction, Reachability, SafetyMonitor, SafetyParams, Supervisor, Task,
};
use std::hint::black_box;
use std::time::{Duration, Instant};

const START: [f64; 2] = [0.2, -0.1];
const GOAL_1: [f64; 2] = [0.628, 0.385];

fn parts() -> (Controller, Task) {
    let model = LimbModel::leg();
    let k = Stiffness::isotropic(2, 1000.0).expect("stiffness");
    let c = Controller::new(model, k, MpcParams::recommended()).expect("controller");
    let t = Task::lift_and_return(
        &Vector::from_row_slice(&START),
        &Vector::from_row_slice(&GOAL_1),
        2.0,
        FollowerParams::default(),
    )
    .expect("task");
    (c, t)
}

/// The measurements of a supervised lift on the quasistatic plant (each with
/// a 1e-9 perturbation, as a live sensor never repeats a reading exactly).
fn recorded() -> Vec<Measurement> {
    let model = LimbModel::leg();
    let k = Stiffness::isotropic(2, 1000.0).expect("stiffness");
    let mut plant = QuasistaticPlant::at_rest(model, k, &Vector::from_row_slice(&START)).expect("plant");
    let (c, t) = parts();
    let mut sup = Supervisor::new(c, t, SafetyParams::default()).expect("supervisor");
    let mut out = Vec::new();
    for i in 0..600 {
        let mut state: MpcState = plant.state().clone();
        state.q[0] += 1e-9 * (i % 5) as f64;
        let m = Measurement::new(i as f64 / 3.0, state);
        let tick = sup.tick(&m).expect("tick");
        out.push(m);
        if tick.command.is_done() {
            break;
        }
        plant.command(tick.command.x_eq()).expect("plant");
    }
    out
}

/// The bare task and controller through `seq`.
fn run_bare(seq: &[Measurement], (mut ctl, mut task): (Controller, Task)) -> (Controller, Task) {
    for m in seq {
        let cmd = task.update(&m.state.q, m.t_s).expect("task");
        if cmd.done {
            break;
        }
        black_box(ctl.step(&m.state, &cmd.dq_des).expect("step"));
    }
    // Returned, so that it is dropped outside the timing (as the supervisor
    // is): the ticks are what is measured.
    (ctl, task)
}

/// The supervisor through `seq`.
fn run_supervised(seq: &[Measurement], mut sup: Supervisor) -> Supervisor {
    for m in seq {
        black_box(sup.tick(m).expect("tick"));
    }
    sup
}

fn supervisor() -> Supervisor {
    let (ctl, task) = parts();
    Supervisor::new(ctl, task, SafetyParams::default()).expect("supervisor")
}

/// Supervised less bare time of `iters` pairs of lifts, each pair run back
/// to back from fresh parts (set up outside the timing), the first of the
/// pair alternating. Criterion needs a positive time: a sample whose bare
/// runs were the slower in all counts as 1 ns (an upward bias only).
fn paired_difference(seq: &[Measurement], iters: u64) -> Duration {
    let (mut bare, mut supervised) = (Duration::ZERO, Duration::ZERO);
    for i in 0..iters {
        let (parts, sup) = (parts(), supervisor());
        let time_bare = |parts| {
            let t = Instant::now();
            let kept = run_bare(seq, parts);
            (t.elapsed(), kept)
        };
        let time_supervised = |sup| {
            let t = Instant::now();
            let kept = run_supervised(seq, sup);
            (t.elapsed(), kept)
        };
        if i % 2 == 0 {
            let (b, kept_b) = time_bare(parts);
            let (s, kept_s) = time_supervised(sup);
            (bare, supervised) = (bare + b, supervised + s);
            drop((kept_b, kept_s));
        } else {
            let (s, kept_s) = time_supervised(sup);
            let (b, kept_b) = time_bare(parts);
            (bare, supervised) = (bare + b, supervised + s);
            drop((kept_b, kept_s));
        }
    }
    supervised.saturating_sub(bare).max(Duration::from_nanos(1))
}

fn bench(c: &mut Criterion) {
    let seq = recorded();
    let n = seq.len();
    eprintln!("supervised Goal-1 lift and return: {n} ticks");
    c.bench_function(&format!("bare task + controller, {n} ticks"), |b| {
        b.iter_batched(parts, |p| run_bare(&seq, p), BatchSize::SmallInput)
    });
    c.bench_function(&format!("supervised ticks, {n} ticks (reachability check in setup)"), |b| {
        b.iter_batched(supervisor, |sup| run_supervised(&seq, sup), BatchSize::SmallInput)
    });
    c.bench_function(&format!("supervised less bare, paired, {n} ticks"), |b| {
        b.iter_custom(|iters| paired_difference(&seq, iters))
    });
    // The monitor's checks alone (the bulk of supervision), measured
    // directly rather than as the difference of the two noisy means above;
    // each tick's prediction is its own measured angles.
    c.bench_function(&format!("monitor checks alone, {n} ticks"), |b| {
        b.iter_batched(
            || {
                let model = LimbModel::leg();
                let k = Stiffness::isotropic(2, 1000.0).expect("stiffness");
                SafetyMonitor::new(model, k, MpcParams::recommended(), SafetyParams::default())
                    .expect("monitor")
            },
            |mut monitor| {
                for m in &seq {
                    black_box(monitor.check(m, Prediction::Angles(&m.state.q)).expect("check"));
                }
                monitor
            },
            BatchSize::SmallInput,
        )
    });
    c.bench_function("supervisor setup: reachability of the lift's 49 + 49 path poses", |b| {
        b.iter(|| {
            let (ctl, task) = parts();
            black_box(Supervisor::new(ctl, task, SafetyParams::default()).expect("supervisor"))
        })
    });
    // The gravity estimator's update on the lift's measurements (it must
    // cost at most 1 us per controller step).
    let model = LimbModel::leg();
    c.bench_function(&format!("gravity estimator, {n} updates"), |b| {
        b.iter_batched(
            || GravityEstimator::new(&model, EstimatorParams::default()).expect("estimator"),
            |mut est| {
                for m in &seq {
                    black_box(est.update(&model, m).expect("update"));
                }
            },
            BatchSize::SmallInput,
        )
    });
    for k in [1000.0, 500.0] {
        let r = Reachability::new(
            LimbModel::leg(),
            Stiffness::isotropic(2, k).expect("stiffness"),
            &MpcParams::recommended(),
            &[],
        )
        .expect("reachability")
        .with_margins(0.15, 0.0, Some(0.0))
        .expect("margins");
        let q = Vector::from_row_slice(&GOAL_1);
        c.bench_function(&format!("reachability check, Goal 1, K = {k} N/m"), |b| {
            b.iter(|| black_box(r.check(black_box(&q)).expect("check")))
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
