//! The active-set solve against closed forms: a clamp, a refusal, a phase-one start.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test
use approx::{abs_diff_eq, assert_abs_diff_eq};

use super::*;

/// min 1/2 |x - a|^2 subject to a box: the minimiser is a clamped.
#[test]
fn box_constrained_projection_is_a_clamp() {
    let p = Matrix::identity(3, 3);
    let a = Vector::from_vec(vec![2.0, -0.3, -5.0]);
    let c = -&a;
    // x_i <= 1 and -x_i <= 1.
    let mut g = Matrix::zeros(6, 3);
    for i in 0..3 {
        g[(2 * i, i)] = 1.0;
        g[(2 * i + 1, i)] = -1.0;
    }
    let h = Vector::from_element(6, 1.0);
    for warm in [vec![], vec![0, 5], vec![1, 2, 3]] {
        let s =
            solve(Qp { p: &p, c: &c, g: &g, h: &h }, &warm, 10).unwrap_or_else(|| panic!("warm {warm:?}"));
        assert_abs_diff_eq!(s.x, Vector::from_vec(vec![1.0, -0.3, -1.0]), epsilon = 1e-12);
        assert_eq!(s.active, vec![0, 5]);
        // Multipliers: the gradient of the cost at the clamp, 1 and 4.
        assert_abs_diff_eq!(s.z[0], 1.0, epsilon = 1e-12);
        assert_abs_diff_eq!(s.z[5], 4.0, epsilon = 1e-12);
    }
    // A right guess needs no correction.
    assert_eq!(solve(Qp { p: &p, c: &c, g: &g, h: &h }, &[0, 5], 10).unwrap().corrections, 0);
}

#[test]
fn rejects_what_it_cannot_certify() {
    let p = Matrix::identity(2, 2);
    let c = Vector::from_vec(vec![-3.0, -3.0]);
    // Two copies of x_0 <= 1 active together are dependent rows.
    let g = Matrix::from_row_slice(3, 2, &[1.0, 0.0, 1.0, 0.0, 0.0, 1.0]);
    let h = Vector::from_vec(vec![1.0, 1.0, 1.0]);
    assert!(equality_solve(&g, &h, &(-&c), &g.transpose(), &[0, 1]).is_none());
    // No iterations allowed and a wrong guess: no answer.
    assert!(solve(Qp { p: &p, c: &c, g: &g, h: &h }, &[], 0).is_none());
    // Dependent rows in the guess are not fatal: the method starts from
    // the origin and reaches the clamp (1, 1).
    let s = solve(Qp { p: &p, c: &c, g: &g, h: &h }, &[0, 1], 10).unwrap();
    assert_abs_diff_eq!(s.x, Vector::from_vec(vec![1.0, 1.0]), epsilon = 1e-12);
    // An indefinite P.
    let bad = Matrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
    assert!(solve(Qp { p: &bad, c: &c, g: &g, h: &h }, &[], 10).is_none());
    // Non-finite data (a NaN bound would otherwise make every start
    // infeasible).
    let nan_h = Vector::from_vec(vec![f64::NAN, 1.0, 1.0]);
    assert!(solve(Qp { p: &p, c: &c, g: &g, h: &nan_h }, &[], 10).is_none());
    assert!(
        solve(Qp { p: &p, c: &Vector::from_vec(vec![f64::INFINITY, 0.0]), g: &g, h: &h }, &[], 10).is_none()
    );
    // An infeasible problem (x_0 <= -1 and -x_0 <= -1): phase 1 ends
    // with a violation left, no answer.
    let g2 = Matrix::from_row_slice(2, 2, &[1.0, 0.0, -1.0, 0.0]);
    let h2 = Vector::from_vec(vec![-1.0, -1.0]);
    assert!(solve(Qp { p: &p, c: &c, g: &g2, h: &h2 }, &[], 10).is_none());
}

/// The origin violates `x_0 >= 1` (and `x_0 + x_1 >= 0.5`), the problem is
/// feasible: phase 1 finds a feasible start and the primal method the
/// minimiser of `1/2 |x - a|^2`, here the projection of `a = (0, -2)` on
/// `{x_0 >= 1, x_0 + x_1 >= 0.5, x_0 <= 3}`: `(1.25, -0.75)`.
#[test]
fn phase_one_finds_a_start_when_the_origin_is_infeasible() {
    let p = Matrix::identity(2, 2);
    let a = Vector::from_vec(vec![0.0, -2.0]);
    let c = -&a;
    let g = Matrix::from_row_slice(3, 2, &[-1.0, 0.0, -1.0, -1.0, 1.0, 0.0]);
    let h = Vector::from_vec(vec![-1.0, -0.5, 3.0]);
    let s = solve(Qp { p: &p, c: &c, g: &g, h: &h }, &[], 10).unwrap();
    assert!(abs_diff_eq!(s.x, Vector::from_vec(vec![1.25, -0.75]), epsilon = 1e-9), "x {}", s.x);
    assert_eq!(s.active, vec![1]);
    assert!(abs_diff_eq!(s.z[1], 1.25, epsilon = 1e-9), "z {}", s.z);
    assert!(s.corrections > 1);
    // The phase-1 point itself satisfies every row.
    let (x, _) = phase_one(&g, &h, 10).unwrap();
    assert!((&g * &x - &h).max() <= FEAS_TOL, "violation {}", (&g * &x - &h).max());
}
