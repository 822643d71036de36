//! The 3D controller step (`limb_mpc::spatial`): the spatial leg (3-DOF hip,
//! knee) held by normal forces, stepping towards a lift with abduction.
//! The controller (`SpatialController`, warm-started from its previous
//! step as in a trial) over the states of a closed loop in order, with the
//! exact cones and with the paper's sampled forms (an 8-facet friction
//! pyramid, 26 step directions), on point contacts and on two-point
//! patches; the same step from Clarabel set up from scratch; the 3D
//! linear model alone; and a whole 3D trial in the Rapier 3D world (the
//! default lift of `lift_leg --limb leg3d`).
//!
//! `cargo bench --bench spatial_step`

use criterion::{Criterion, criterion_group, criterion_main};
use limb::model::{Matrix, SpatialModel, Vector};
use limb::mpc::spatial::{
    SpatialController, SpatialEffectors, SpatialFriction, SpatialMethod, SpatialQpParams, SpatialStepLimit,
    solve_spatial_step,
};
use std::hint::black_box;

/// How many states of the closed loop a pass steps through.
const LOOP_STEPS: usize = 12;

/// The leg with each pad two points 7.5 cm either side of the link's axis.
fn patches() -> SpatialModel {
    SpatialModel::leg().with_patches(0.075).expect("patches")
}

/// The model at a pose in its plane held by normal forces alone (`J^T f =
/// G`, each pad along its normal, a patch's points sharing its force),
/// effectors of 1000 N/m: the angles, the points' forces, the stiffness and
/// the effectors' equilibrium positions.
fn held(m: &SpatialModel, e: &SpatialEffectors) -> (Vector, Vector, Matrix, Vector) {
    let q = Vector::from_row_slice(&[0.3, 0.0, 0.0, -0.2]);
    let (jac, g) = (m.contact_jacobian(&q).expect("jacobian"), m.gravity(&q).expect("gravity"));
    let normals = m.normals(&q).expect("normals");
    let per = |p: usize| e.contacts_of(p).count() as f64;
    let a = Matrix::from_fn(4, e.num_effectors(), |r, p| {
        e.contacts_of(p)
            .map(|i| -(jac.fixed_view::<3, 4>(3 * i, 0).transpose() * normals[i])[r] / per(p))
            .sum()
    });
    let normal = a.svd(true, true).solve(&g, 1e-12).expect("support");
    let f = Vector::from_fn(3 * m.num_contacts(), |r, _| {
        let p = e.effector_of(r / 3);
        -normal[p] / per(p) * normals[r / 3][r % 3]
    });
    let k = e.shared_stiffness(&vec![1000.0; e.num_effectors()]).expect("stiffness");
    let x_eq = m.contact_positions(&q).expect("positions") + k.clone().lu().solve(&f).expect("springs");
    (q, f, k, x_eq)
}

/// The states `(q, f)` of a closed loop: the controller's command applied
/// to the effectors and the equilibrium re-solved, `LOOP_STEPS` times; with
/// each state, the command that led to it (zero for the first).
fn closed_loop(
    m: &SpatialModel,
    e: &SpatialEffectors,
    p: &SpatialQpParams,
    dq: &Vector,
) -> Vec<(Vector, Vector, Vector)> {
    let (mut q, mut f, k, mut x_eq) = held(m, e);
    let mut c =
        SpatialController::new(m.clone(), e.clone(), k.clone(), p.clone(), SpatialMethod::WarmActiveSet)
            .expect("controller");
    let mut states = Vec::new();
    let mut last = Vector::zeros(3 * e.num_effectors());
    for _ in 0..LOOP_STEPS {
        states.push((q.clone(), f.clone(), last.clone()));
        let s = c.step(&q, &f, dq).expect("step");
        last.copy_from(&s.dx_eq);
        for i in 0..m.num_contacts() {
            let mut xi = x_eq.fixed_rows_mut::<3>(3 * i);
            xi += s.dx_eq.fixed_rows::<3>(3 * e.effector_of(i));
        }
        (q, f) = m.equilibrium(&q, &k, &x_eq, 1e-11, 100).expect("equilibrium");
    }
    states
}

fn bench(c: &mut Criterion) {
    let dq_des = Vector::from_row_slice(&[0.01, 0.02, 0.0, 0.0]);
    let exact = SpatialQpParams::default();
    let sampled = SpatialQpParams {
        friction: SpatialFriction::Pyramid { facets: 8 },
        step: SpatialStepLimit::Sampled { directions: 26 },
        ..SpatialQpParams::default()
    };
    let (m, e) = (SpatialModel::leg(), SpatialEffectors::one_per_contact(2));
    let (q, f, k, _) = held(&m, &e);
    c.bench_function("3D linearize (spatial leg, 4 joints, 2 contacts)", |b| {
        b.iter(|| black_box(m.linearize(&q, &k, &f).expect("linearize")))
    });
    let (mp, ep) = (patches(), SpatialEffectors::patches(2, 2).expect("patches"));
    let cases = [
        ("exact cones", &m, &e, &exact),
        ("8-facet pyramid, 26 step directions", &m, &e, &sampled),
        ("exact cones, two-point patches", &mp, &ep, &exact),
    ];
    for (name, model, effectors, p) in cases {
        let states = closed_loop(model, effectors, p, &dq_des);
        let k = held(model, effectors).2;
        let mut ctl = SpatialController::new(
            model.clone(),
            effectors.clone(),
            k,
            p.clone(),
            SpatialMethod::WarmActiveSet,
        )
        .expect("controller");
        let mut next = 0;
        c.bench_function(&format!("3D controller step, closed loop in order (active set): {name}"), |b| {
            b.iter(|| {
                let (q, f, _) = &states[next % states.len()];
                next += 1;
                black_box(ctl.step(q, f, &dq_des).expect("step"))
            })
        });
    }
    // The step the 3D trial takes (`step_settling`): with half of the last
    // command still to come (a damped effector's lag at the control rate,
    // `D / K = 0.6 s` against the 0.33 s period), it linearises twice.
    let states = closed_loop(&m, &e, &exact, &dq_des);
    let mut ctl =
        SpatialController::new(m.clone(), e.clone(), k.clone(), exact.clone(), SpatialMethod::WarmActiveSet)
            .expect("controller");
    let mut next = 0;
    c.bench_function(
        "3D controller step with settling prediction, closed loop in order (active set): exact cones",
        |b| {
            b.iter(|| {
                let (q, f, last) = &states[next % states.len()];
                next += 1;
                black_box(ctl.step_settling(q, f, &(last * 0.5), &dq_des).expect("step"))
            })
        },
    );
    for (name, p) in [("exact cones", &exact), ("8-facet pyramid, 26 step directions", &sampled)] {
        c.bench_function(&format!("3D step, fresh Clarabel: {name}"), |b| {
            b.iter(|| black_box(solve_spatial_step(&m, &q, &k, &f, &dq_des, p).expect("step")))
        });
    }
}

/// The default 3D trial, whole: its simulated time printed once (the
/// benchmarks page divides it by the bench's mean).
fn trial(c: &mut Criterion) {
    let cfg = limb::sim3d::SpatialTrialConfig::default();
    let wall = std::time::Instant::now();
    let s = limb::sim3d::run_spatial_trial(&cfg).expect("trial");
    let wall = wall.elapsed().as_secs_f64();
    eprintln!(
        "3D trial (default lift): {:.1} s simulated in {wall:.2} s wall = {:.0}x real time",
        s.duration_s + cfg.settle_s,
        (s.duration_s + cfg.settle_s) / wall
    );
    let mut group = c.benchmark_group("3D trial");
    group.sample_size(10);
    group.bench_function("the default lift, whole", |b| {
        b.iter(|| black_box(limb::sim3d::run_spatial_trial(&cfg).expect("trial")))
    });
    group.finish();
}

criterion_group!(benches, bench, trial);
criterion_main!(benches);
