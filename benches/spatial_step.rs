//! The 3D controller step (`limb_mpc::spatial`): the spatial leg (3-DOF hip,
//! knee) held by normal forces, one step towards a lift with abduction, with
//! the exact cones (Clarabel's second-order cones) and with the paper's
//! sampled forms (an 8-facet friction pyramid, 26 step directions), and its
//! linear model alone.
//!
//! `cargo bench --bench spatial_step`

use criterion::{Criterion, criterion_group, criterion_main};
use limb::model::{Matrix, SpatialModel, Vector};
use limb::mpc::spatial::{SpatialFriction, SpatialQpParams, SpatialStepLimit, solve_spatial_step};
use std::hint::black_box;

/// The spatial leg at a pose in its plane held by normal forces alone
/// (`J^T f = G` with each pad pushing along its normal), effectors of
/// 1000 N/m: the model, the angles, the stiffness and the forces.
fn held() -> (SpatialModel, Vector, Matrix, Vector) {
    let m = SpatialModel::leg();
    let q = Vector::from_row_slice(&[0.3, 0.0, 0.0, -0.2]);
    let (jac, g) = (m.contact_jacobian(&q).expect("jacobian"), m.gravity(&q).expect("gravity"));
    let normals = m.normals(&q).expect("normals");
    let a = Matrix::from_fn(4, 2, |r, i| -(jac.fixed_view::<3, 4>(3 * i, 0).transpose() * normals[i])[r]);
    let normal = a.svd(true, true).solve(&g, 1e-12).expect("support");
    let f = Vector::from_fn(6, |r, _| -normal[r / 3] * normals[r / 3][r % 3]);
    (m, q, Matrix::identity(6, 6) * 1000.0, f)
}

fn bench(c: &mut Criterion) {
    let (m, q, k, f) = held();
    let dq_des = Vector::from_row_slice(&[0.01, 0.02, 0.0, 0.0]);
    let exact = SpatialQpParams::default();
    let sampled = SpatialQpParams {
        friction: SpatialFriction::Pyramid { facets: 8 },
        step: SpatialStepLimit::Sampled { directions: 26 },
        ..SpatialQpParams::default()
    };
    c.bench_function("3D linearize (spatial leg, 4 joints, 2 contacts)", |b| {
        b.iter(|| black_box(m.linearize(&q, &k, &f).expect("linearize")))
    });
    for (name, p) in [("exact cones", &exact), ("8-facet pyramid, 26 step directions", &sampled)] {
        c.bench_function(&format!("3D step: {name}"), |b| {
            b.iter(|| black_box(solve_spatial_step(&m, &q, &k, &f, &dq_des, p).expect("step")))
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
