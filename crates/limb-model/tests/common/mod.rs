//! Shared helpers for the limb-model tests: central finite differences.

#![allow(dead_code)]

use limb_model::{Matrix, Vector};

/// Central-difference Jacobian of `f` at `x` with step `h`. Truncation error
/// is `O(h^2 |f'''|)`, rounding error `O(eps |f| / h)`.
pub fn fd_jacobian(f: impl Fn(&Vector) -> Vector, x: &Vector, h: f64) -> Matrix {
    let f0 = f(x);
    let mut out = Matrix::zeros(f0.len(), x.len());
    for k in 0..x.len() {
        let mut xp = x.clone();
        let mut xm = x.clone();
        xp[k] += h;
        xm[k] -= h;
        out.set_column(k, &((f(&xp) - f(&xm)) / (2.0 * h)));
    }
    out
}

/// Central-difference gradient of a scalar function.
pub fn fd_gradient(f: impl Fn(&Vector) -> f64, x: &Vector, h: f64) -> Vector {
    let j = fd_jacobian(|v| Vector::from_element(1, f(v)), x, h);
    j.row(0).transpose()
}

/// Largest absolute entry difference, relative to `1 + max |b|`.
pub fn rel_err<A: AsRef<[f64]>, B: AsRef<[f64]>>(a: &A, b: &B) -> f64 {
    let (a, b) = (a.as_ref(), b.as_ref());
    assert_eq!(a.len(), b.len(), "rel_err: lengths differ");
    let diff = a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    let scale = b.iter().map(|y| y.abs()).fold(0.0, f64::max);
    diff / (1.0 + scale)
}
