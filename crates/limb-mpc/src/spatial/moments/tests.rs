//! The external-moment check's own terms against independent evidence:
//! the lever segments against `J^T f`, the residual's derivative against
//! central differences.

use super::*;

/// The leg at a pose with forces of no particular balance.
fn leg() -> (SpatialModel, Vector, Vector) {
    let m = SpatialModel::leg().with_patches(0.075).unwrap_or_else(|_| SpatialModel::leg());
    let q = Vector::from_row_slice(&[0.4, 0.2, -0.1, -0.3]);
    let f = Vector::from_fn(DIM3 * m.num_contacts(), |r, _| 10.0 * ((r as f64) * 0.7).sin() + 5.0);
    (m, q, f)
}

#[test]
fn the_lever_segments_sum_to_the_contact_moments() {
    // Each coordinate's segment terms add up to its `J^T f`, so the
    // length band bounds the error of what the statistic contains.
    let (m, q, f) = leg();
    let s = sample(&m, &SafetyParams::default(), &q, &f, &[]).unwrap_or_default();
    let jtf = m.contact_jacobian(&q).map(|j| j.tr_mul(&f)).unwrap_or_else(|_| Vector::zeros(0));
    let terms = m.num_contacts() * m.num_links();
    for j in 0..m.num_dofs() {
        let sum: f64 = s.levers[j * terms..(j + 1) * terms].iter().sum();
        assert!(
            (sum - jtf[j]).abs() < 1e-9 * (1.0 + jtf[j].abs()),
            "coordinate {j}: {sum} against {}",
            jtf[j]
        );
    }
}

#[test]
fn the_residuals_derivative_is_its_finite_difference() {
    let (m, q, f) = leg();
    let p = SafetyParams::default();
    let s = sample(&m, &p, &q, &f, &[]).unwrap_or_default();
    let dofs = m.num_dofs();
    let offset = dofs * DIM3 * m.num_contacts();
    let h = 1e-6;
    for k in 0..dofs {
        let (mut up, mut down) = (q.clone(), q.clone());
        up[k] += h;
        down[k] -= h;
        let tau = |q: &Vector| sample(&m, &p, q, &f, &[]).map(|s| s.tau).unwrap_or_default();
        let (a, b) = (tau(&up), tau(&down));
        for j in 0..dofs {
            let fd = (a[j] - b[j]) / (2.0 * h);
            let d = s.bias[offset + j * dofs + k];
            assert!((fd - d).abs() < 1e-5 * (1.0 + d.abs()), "d tau_{j} / d q_{k}: {d} against {fd}");
        }
    }
}
