//! One controller step (linearise + update + solve) at the nominal start
//! state, and the model linearisation alone.
//!
//! `cargo bench --bench controller_step`

use criterion::{Criterion, criterion_group, criterion_main};
use limb::model::{LimbModel, Linearization, Stiffness, Vector};
use limb::mpc::{Controller, MpcParams, MpcState};
use std::hint::black_box;

fn start() -> (LimbModel, Stiffness, MpcState) {
    let model = LimbModel::leg();
    let k = Stiffness::isotropic(2, 1000.0).expect("valid stiffness");
    let q = Vector::from_vec(vec![0.2, -0.1]);
    let s = model.support(&q, &k).expect("support");
    let x = model.contact_positions(&q).expect("x");
    (model, k, MpcState { q, x, f: s.forces_n, x_eq: s.x_eq })
}

fn bench(c: &mut Criterion) {
    let (model, k, state) = start();
    c.bench_function("linearize (paper form)", |b| {
        b.iter(|| model.linearize(black_box(&state.q), &k, &state.f, Linearization::ConstantJacobian))
    });
    let mut ctl = Controller::new(model.clone(), k.clone(), MpcParams::default()).expect("controller");
    let dq = Vector::from_vec(vec![0.05, 0.05]);
    let r = ctl.step(&state, &dq).expect("step");
    eprintln!("iterations per step at this state: {}", r.iterations);
    c.bench_function("build QP (linearise + assemble)", |b| {
        b.iter(|| ctl.build_qp(black_box(&state), black_box(&dq)).expect("qp"))
    });
    // The first step sets Clarabel up; every later one updates its data.
    ctl.step(&state, &dq).expect("step");
    // Criterion reports batch means; for the tail, time single steps.
    let mut times: Vec<f64> = (0..20_000)
        .map(|_| {
            let t = std::time::Instant::now();
            black_box(ctl.step(black_box(&state), black_box(&dq)).expect("step"));
            t.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    times.sort_by(f64::total_cmp);
    eprintln!(
        "controller step, 20000 single steps: median {:.1} us, p99 {:.1} us",
        times[times.len() / 2],
        times[times.len() * 99 / 100]
    );
    c.bench_function("controller step (linearise + update + solve)", |b| {
        b.iter(|| ctl.step(black_box(&state), black_box(&dq)).expect("step"))
    });
    c.bench_function("controller step, fresh controller (setup + solve)", |b| {
        b.iter(|| {
            let mut fresh =
                Controller::new(model.clone(), k.clone(), MpcParams::default()).expect("controller");
            fresh.step(black_box(&state), black_box(&dq)).expect("step")
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
