//! The 3D external-moment check's linear programme: how far the pads'
//! unmeasured centres of pressure along their links can explain a change
//! of the residual (the module doc of [`super`] states it).

use crate::{Matrix, Vector};

/// The smallest `t` (and the shifts `d`, `|d_k| <= half(k)`) with
/// `|change_j - sum_k d_k shift(j, k)| <= t rest_j` at every `j`: Clarabel
/// on the linear programme; none if it is not solved.
pub(super) fn explained(
    change: &[f64],
    rest: &[f64],
    shifts: usize,
    shift: impl Fn(usize, usize) -> f64,
    half: impl Fn(usize) -> f64,
) -> Option<(f64, Vec<f64>)> {
    use clarabel::solver::{SolverStatus, SupportedConeT};
    let nv = shifts + 1;
    let mut rows: Vec<(Vector, f64)> = Vec::new();
    for (j, (&c, &r)) in change.iter().zip(rest).enumerate() {
        if !r.is_finite() {
            continue;
        }
        let v = Vector::from_fn(nv, |k, _| if k < shifts { shift(j, k) } else { 0.0 });
        // c - V d <= t r and V d - c <= t r.
        let mut lo = -v.clone();
        lo[shifts] = -r;
        rows.push((lo, -c));
        let mut hi = v;
        hi[shifts] = -r;
        rows.push((hi, c));
    }
    for k in 0..shifts {
        let mut e = Vector::zeros(nv);
        e[k] = 1.0;
        rows.push((e.clone(), half(k)));
        rows.push((-e, half(k)));
    }
    let a = Matrix::from_fn(rows.len(), nv, |r, c| rows[r].0[c]);
    let b: Vec<f64> = rows.iter().map(|r| r.1).collect();
    let mut c = Vector::zeros(nv);
    c[shifts] = 1.0;
    let cones = [SupportedConeT::NonnegativeConeT(rows.len())];
    let (status, x, _) = super::super::conic::clarabel(&Matrix::zeros(nv, nv), &c, &a, &b, &cones)?;
    matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved)
        .then(|| (x[shifts], x[..shifts].to_vec()))
}
