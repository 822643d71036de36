//! One controller step (linearise + update + solve) at the nominal start
//! state and along a whole Goal-1 lift on the quasistatic plant, with each
//! QP method (Clarabel alone; the warm-started active set with Clarabel
//! behind it), and the model linearisation alone.
//!
//! `cargo bench --bench controller_step`

use criterion::{Criterion, criterion_group, criterion_main};
use limb::model::{LimbModel, Linearization, Stiffness, Vector};
use limb::mpc::quasistatic::{QuasistaticPlant, lift_task};
use limb::mpc::solver::FixedPatternQp;
use limb::mpc::{Controller, MpcParams, MpcState, QpMethod, QpSolverUsed, active_set};
use std::hint::black_box;

fn start() -> (LimbModel, Stiffness, MpcState) {
    let model = LimbModel::leg();
    let k = Stiffness::isotropic(2, 1000.0).expect("valid stiffness");
    let state = MpcState::at_rest(&model, &k, &Vector::from_vec(vec![0.2, -0.1])).expect("start state");
    (model, k, state)
}

/// The (state, dq_des) of every tick of the Goal-1 lift and return on the
/// quasistatic plant, with the recommended parameters.
fn lift_sequence() -> Vec<(MpcState, Vector)> {
    let model = LimbModel::leg();
    let k = Stiffness::isotropic(2, 1000.0).expect("valid stiffness");
    let q0 = Vector::from_vec(vec![0.2, -0.1]);
    let mut plant = QuasistaticPlant::at_rest(model.clone(), k.clone(), &q0).expect("plant");
    let mut ctl = Controller::new(model, k, MpcParams::recommended()).expect("controller");
    let mut task = lift_task(&q0, &Vector::from_vec(vec![0.628, 0.385]), 2.0).expect("task");
    let mut seq = Vec::new();
    for tick in 0..400 {
        let cmd = task.update(&plant.state().q, tick as f64 / 3.0).expect("task");
        if cmd.done {
            break;
        }
        seq.push((plant.state().clone(), cmd.dq_des.clone()));
        let r = ctl.step(plant.state(), &cmd.dq_des).expect("step");
        plant.command(&r.x_eq).expect("plant");
    }
    seq
}

/// Median and p99 of single steps, us.
fn single_steps(ctl: &mut Controller, inputs: &[(MpcState, Vector)], n: usize) -> (f64, f64) {
    let mut times: Vec<f64> = (0..n)
        .map(|i| {
            let (s, dq) = &inputs[i % inputs.len()];
            let t = std::time::Instant::now();
            black_box(ctl.step(black_box(s), black_box(dq)).expect("step"));
            t.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    times.sort_by(f64::total_cmp);
    (times[times.len() / 2], times[times.len() * 99 / 100])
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
    let seq = lift_sequence();
    for method in [QpMethod::Clarabel, QpMethod::WarmActiveSet] {
        let params = MpcParams { qp_method: method, ..MpcParams::recommended() };
        let mut ctl = Controller::new(model.clone(), k.clone(), params).expect("controller");
        ctl.step(&state, &dq).expect("step");
        // Criterion reports batch means; for the tail, time single steps.
        let (med, p99) = single_steps(&mut ctl, std::slice::from_ref(&(state.clone(), dq.clone())), 20_000);
        eprintln!("{method:?}: start state, 20000 single steps: median {med:.1} us, p99 {p99:.1} us");
        c.bench_function(&format!("controller step, start state ({method:?})"), |b| {
            b.iter(|| ctl.step(black_box(&state), black_box(&dq)).expect("step"))
        });
        // Along the lift, in order, so that each step warm-starts from the last.
        let mut ctl = Controller::new(model.clone(), k.clone(), ctl.params().clone()).expect("controller");
        let by_as = seq
            .iter()
            .filter(|(s, d)| ctl.step(s, d).expect("step").solver == QpSolverUsed::ActiveSet)
            .count();
        let (med, p99) = single_steps(&mut ctl, &seq, 20 * seq.len());
        eprintln!(
            "{method:?}: Goal-1 lift, {} ticks in order ({by_as} solved by the active set): median {med:.1} us, p99 {p99:.1} us",
            seq.len()
        );
        let mut i = 0;
        c.bench_function(&format!("controller step, Goal-1 lift in order ({method:?})"), |b| {
            b.iter(|| {
                let (s, d) = &seq[i % seq.len()];
                i += 1;
                ctl.step(black_box(s), black_box(d)).expect("step")
            })
        });
    }
    c.bench_function("controller step, fresh controller (setup + solve)", |b| {
        b.iter(|| {
            let mut fresh =
                Controller::new(model.clone(), k.clone(), MpcParams::default()).expect("controller");
            fresh.step(black_box(&state), black_box(&dq)).expect("step")
        })
    });
    // The QP alone (the start state's): a fresh Clarabel solver per solve
    // against one set up once and updated, and the active-set solve.
    let qp = ctl.build_qp(&state, &dq).expect("qp");
    let (n, m) = (qp.c.len(), qp.h.len());
    c.bench_function("QP: fresh Clarabel solver (set up + solve)", |b| {
        b.iter(|| {
            let mut s = FixedPatternQp::new(n, m, Vec::new(), 100).expect("sizes");
            s.solve(black_box(&qp.p), qp.c.as_slice(), &qp.g, qp.h.as_slice()).expect("solve")
        })
    });
    let mut updated = FixedPatternQp::new(n, m, Vec::new(), 100).expect("sizes");
    updated.solve(&qp.p, qp.c.as_slice(), &qp.g, qp.h.as_slice()).expect("solve");
    c.bench_function("QP: Clarabel solver updated in place", |b| {
        b.iter(|| updated.solve(black_box(&qp.p), qp.c.as_slice(), &qp.g, qp.h.as_slice()).expect("solve"))
    });
    let warm = active_set::solve(qp.view(), &[], 30).expect("active set").active;
    c.bench_function("QP: active set, warm-started", |b| {
        b.iter(|| active_set::solve(black_box(qp.view()), &warm, 30).expect("active set"))
    });
    c.bench_function("QP: active set, cold (no warm start)", |b| {
        b.iter(|| active_set::solve(black_box(qp.view()), &[], 30).expect("active set"))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
