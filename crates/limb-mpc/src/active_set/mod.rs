//! A dense active-set solve of the small QP, warm-started from the previous
//! control step's active set and accepted only when it is certified optimal.
//!
//! The QP of Fig. 2, `min 1/2 v^T P v + c^T v  s.t.  G v <= h`, has a
//! positive definite `P` (the force terms of Eq. 8 make it so), so a point
//! that satisfies the KKT conditions is its unique minimiser. Consecutive
//! control steps change the QP little, and its active set (which step,
//! friction and force limits bind) usually stays the same: given a guess
//! `W` of the active set, the equality-constrained problem
//! `min 1/2 v^T P v + c^T v  s.t.  G_W v = h_W` is solved in closed form
//! (range-space method):
//!
//! `(G_W P^-1 G_W^T) lambda = -(h_W + G_W P^-1 c)`, `v = -P^-1 (c + G_W^T lambda)`.
//!
//! If `v` is feasible and `lambda >= 0`, `v` is the minimiser (stationarity
//! holds by construction, complementarity because only rows of `W` carry
//! multipliers). Otherwise the primal active-set method takes over from a
//! feasible point, for a bounded number of iterations; if it does not end
//! at a KKT point the caller solves the QP with Clarabel instead. An answer
//! from here is therefore always a verified KKT point, never a guess.

use nalgebra::{Cholesky, Dyn};

use crate::{Matrix, Vector};

/// A certified solution.
#[derive(Debug, Clone, PartialEq)]
pub struct ActiveSetSolution {
    /// The minimiser.
    pub x: Vector,
    /// Multipliers of every row of `G v <= h` (zero off the active set).
    pub z: Vector,
    /// The active set at the solution (row indices, ascending).
    pub active: Vec<usize>,
    /// Active-set iterations after the warm-start guess (0: the guess was right).
    pub corrections: u32,
}

/// Feasibility tolerance: a row is satisfied if `(G v - h)_k <= FEAS_TOL (1 + |h_k|)`.
/// Clarabel's default feasibility tolerance is 1e-8; this is stricter.
pub const FEAS_TOL: f64 = 1e-9;

/// Multiplier tolerance: `lambda_k >= -MULT_TOL (1 + max |lambda|)` counts as non-negative.
pub const MULT_TOL: f64 = 1e-10;

/// Solve `min 1/2 x^T P x + c^T x  s.t.  G x <= h`.
///
/// First the warm-start guess `warm` (row indices) alone: its
/// equality-constrained minimiser, accepted if it satisfies the KKT
/// conditions. Otherwise the primal active-set method (Nocedal & Wright,
/// Algorithm 16.3) from a feasible point (the guess's minimiser if it is
/// feasible, else the origin, the "no change" command, else a point found
/// by a phase-1 solve), for at most `max_iter` iterations (and as many for
/// phase 1). `None` when `P` is not positive definite, the QP is
/// infeasible, a working set has dependent rows, or the iterations run out.
pub fn solve(qp: Qp<'_>, warm: &[usize], max_iter: u32) -> Option<ActiveSetSolution> {
    solve_or_why(qp, warm, max_iter).ok()
}

/// A QP `min 1/2 x^T P x + c^T x  s.t.  G x <= h`, borrowed: what
/// [`solve`] takes.
#[derive(Debug, Clone, Copy)]
pub struct Qp<'a> {
    /// `P` (n x n, positive definite).
    pub p: &'a Matrix,
    /// `c` (n).
    pub c: &'a Vector,
    /// `G` (m x n).
    pub g: &'a Matrix,
    /// `h` (m).
    pub h: &'a Vector,
}

/// Why [`solve`] found no solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Failure {
    /// Wrong shapes, non-finite data or `P` not positive definite.
    Malformed,
    /// Phase 1 found no point with `G x <= h`: the rows are infeasible (to
    /// its tolerance).
    Infeasible,
    /// A working set with dependent rows, or the iterations ran out.
    Stuck,
}

/// [`solve`], saying why it failed.
pub(crate) fn solve_or_why(qp: Qp<'_>, warm: &[usize], max_iter: u32) -> Result<ActiveSetSolution, Failure> {
    let Qp { p, c, g, h } = qp;
    let (n, m) = (c.len(), h.len());
    if p.shape() != (n, n) || g.shape() != (m, n) {
        return Err(Failure::Malformed);
    }
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    if !(finite(p.as_slice()) && finite(c.as_slice()) && finite(g.as_slice()) && finite(h.as_slice())) {
        return Err(Failure::Malformed);
    }
    // Each row scaled to unit norm: the same inequalities, but rows of very
    // different units (a step limit in scaled metres beside a friction row
    // in newtons) no longer make the working set's Schur complement look
    // singular. The multipliers scale back (`z_k = z'_k / |g_k|`), and the
    // point must hold the original rows to their own tolerance.
    let norms: Vec<f64> = (0..m)
        .map(|k| {
            let d = g.row(k).norm();
            if d > 0.0 && d.is_finite() { d } else { 1.0 }
        })
        .collect();
    let gn = Matrix::from_fn(m, n, |i, j| g[(i, j)] / norms[i]);
    let hn = Vector::from_fn(m, |i, _| h[i] / norms[i]);
    let mut sol = solve_rows(Qp { p, c, g: &gn, h: &hn }, warm, max_iter)?;
    if !is_feasible(g, h, &sol.x) {
        return Err(Failure::Stuck);
    }
    for (k, z) in sol.z.iter_mut().enumerate() {
        *z /= norms[k];
    }
    Ok(sol)
}

/// [`solve_or_why`] on rows as given.
fn solve_rows(qp: Qp<'_>, warm: &[usize], max_iter: u32) -> Result<ActiveSetSolution, Failure> {
    let Qp { p, c, g, h } = qp;
    let m = h.len();
    let n = c.len();
    let chol = Cholesky::new(p.clone()).ok_or(Failure::Malformed)?;
    let pinv_c = chol.solve(c);
    // Columns P^-1 g_k for every row (n x m): reused by every working set.
    let pinv_gt = chol.solve(&g.transpose());
    let mut guess: Vec<usize> = warm.iter().copied().filter(|&k| k < m).collect();
    guess.sort_unstable();
    guess.dedup();
    let feasible = |x: &Vector| is_feasible(g, h, x);
    let mut start = None;
    if let Some((x, lambda)) = equality_solve(g, h, &pinv_c, &pinv_gt, &guess)
        && x.iter().all(|v| v.is_finite())
        && feasible(&x)
    {
        if multipliers_ok(&lambda) {
            return Ok(finish(x, &lambda, guess, 0, m));
        }
        start = Some((x, guess));
    }
    let (x, work, phase1_iters) = match start {
        Some((x, w)) => (x, w, 0),
        None => {
            let origin = Vector::zeros(n);
            if feasible(&origin) {
                (origin, Vec::new(), 0)
            } else {
                let (x, iters) = phase_one(g, h, max_iter).ok_or(Failure::Stuck)?;
                if !feasible(&x) {
                    return Err(Failure::Infeasible);
                }
                (x, Vec::new(), iters)
            }
        }
    };
    let mut sol = iterate(g, h, &pinv_c, &pinv_gt, x, work, max_iter, &feasible).ok_or(Failure::Stuck)?;
    sol.corrections += phase1_iters;
    Ok(sol)
}

/// Every row of `G x <= h` holds to [`FEAS_TOL`].
pub(crate) fn is_feasible(g: &Matrix, h: &Vector, x: &Vector) -> bool {
    let slack = g * x - h;
    (0..h.len()).all(|k| slack[k] <= FEAS_TOL * (1.0 + h[k].abs()))
}

/// The primal active-set iterations (Nocedal & Wright, Algorithm 16.3) from
/// the feasible point `x` with working set `work`.
#[allow(clippy::too_many_arguments)]
fn iterate(
    g: &Matrix,
    h: &Vector,
    pinv_c: &Vector,
    pinv_gt: &Matrix,
    mut x: Vector,
    mut work: Vec<usize>,
    max_iter: u32,
    feasible: &dyn Fn(&Vector) -> bool,
) -> Option<ActiveSetSolution> {
    let m = h.len();
    for iter in 1..=max_iter {
        let (xw, lambda) = equality_solve(g, h, pinv_c, pinv_gt, &work)?;
        let step = &xw - &x;
        if step.amax() <= 1e-12 * (1.0 + x.amax()) {
            if multipliers_ok(&lambda) {
                return feasible(&x).then(|| finish(x, &lambda, work, iter, m));
            }
            // Drop the row with the most negative multiplier.
            let (k, _) = lambda.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1))?;
            work.remove(k);
            continue;
        }
        // Longest feasible step towards xw; the row that blocks it joins.
        let mut alpha = 1.0;
        let mut blocking = None;
        for k in (0..m).filter(|k| !work.contains(k)) {
            let gp = g.row(k).tr_dot(&step);
            if gp > 0.0 {
                let t = ((h[k] - g.row(k).tr_dot(&x)) / gp).max(0.0);
                if t < alpha {
                    alpha = t;
                    blocking = Some(k);
                }
            }
        }
        x += step * alpha;
        if let Some(k) = blocking {
            work.push(k);
            work.sort_unstable();
        }
    }
    None
}

/// Weight of the regularisation `1/2 eps |y|^2` that makes the phase-1
/// problem strictly convex. Against the unit cost of the violation bound `s`
/// it only matters for moves or violations of order `1 / eps = 1e4` (the
/// controller's variables are scaled by the step limit, so |x| <= 1 + s;
/// violations are N, rad or N m/rad); smaller values cost accuracy, since
/// the range-space solve divides by `eps` (1e-4 leaves rounding ~1e-12). A
/// violation too large to remove this way leaves `s > 0`, and the caller
/// falls back to Clarabel.
const PHASE_ONE_REGULARISATION: f64 = 1e-4;

/// Phase 1: a point with `G x <= h` when the origin violates some rows (a
/// measured state already just outside a friction cone, for example).
/// Minimise the common violation bound `s >= 0` subject to
/// `G x - s <= h`, solved by the same primal method from the feasible point
/// `(0, s_0)`, `s_0 = max_k -h_k`, in the shifted variable `sigma = s - s_0`
/// (so that the start is the origin, with an empty working set). Returns `x` and the iterations used;
/// the caller checks that `x` is feasible (`s` reached 0), which fails when
/// the QP is infeasible.
pub(crate) fn phase_one(g: &Matrix, h: &Vector, max_iter: u32) -> Option<(Vector, u32)> {
    let (m, n) = g.shape();
    let s0 = h.iter().fold(0.0f64, |a, &b| a.max(-b));
    let mut g1 = Matrix::zeros(m + 1, n + 1);
    g1.view_mut((0, 0), (m, n)).copy_from(g);
    g1.view_mut((0, n), (m, 1)).fill(-1.0);
    g1[(m, n)] = -1.0;
    let mut h1 = Vector::zeros(m + 1);
    h1.rows_mut(0, m).copy_from(&h.add_scalar(s0));
    h1[m] = s0;
    // P = eps I, so P^-1 c and P^-1 G^T are c / eps and G^T / eps; the
    // origin (x = 0, sigma = 0) is feasible by construction.
    let mut c1 = Vector::zeros(n + 1);
    c1[n] = 1.0;
    let pinv_c = c1 / PHASE_ONE_REGULARISATION;
    let pinv_gt = g1.transpose() / PHASE_ONE_REGULARISATION;
    let feasible = |y: &Vector| is_feasible(&g1, &h1, y);
    let sol = iterate(&g1, &h1, &pinv_c, &pinv_gt, Vector::zeros(n + 1), Vec::new(), max_iter, &feasible)?;
    Some((sol.x.rows(0, n).into_owned(), sol.corrections))
}

/// A warm start from another solver's multipliers `z` of `G x <= h`: the
/// rows whose multiplier is positive beyond `1e-6 (1 + max z)` (binding rows;
/// an interior-point solver leaves tiny positive values on the others).
pub fn binding_rows(z: &[f64]) -> Vec<usize> {
    let zmax = z.iter().fold(0.0f64, |a, &b| a.max(b));
    (0..z.len()).filter(|&k| z[k] > 1e-6 * (1.0 + zmax)).collect()
}

fn multipliers_ok(lambda: &Vector) -> bool {
    let scale = 1.0 + lambda.amax();
    lambda.iter().all(|&l| l >= -MULT_TOL * scale)
}

fn finish(x: Vector, lambda: &Vector, active: Vec<usize>, iterations: u32, m: usize) -> ActiveSetSolution {
    let mut z = Vector::zeros(m);
    for (i, &k) in active.iter().enumerate() {
        z[k] = lambda[i].max(0.0);
    }
    ActiveSetSolution { x, z, active, corrections: iterations }
}

/// The minimiser subject to `G_W x = h_W` and its multipliers.
fn equality_solve(
    g: &Matrix,
    h: &Vector,
    pinv_c: &Vector,
    pinv_gt: &Matrix,
    active: &[usize],
) -> Option<(Vector, Vector)> {
    let n = pinv_c.len();
    let w = active.len();
    if w == 0 {
        return Some((-pinv_c, Vector::zeros(0)));
    }
    if w > n {
        return None;
    }
    // S = G_W P^-1 G_W^T (w x w), r = -(h_W + G_W P^-1 c). A row's
    // `tr_dot` sums the same products in the same order as `dot` with the
    // transposed column (nalgebra's row-vector loop), without allocating it.
    let mut s = Matrix::zeros(w, w);
    let mut r = Vector::zeros(w);
    for (i, &ki) in active.iter().enumerate() {
        for (j, &kj) in active.iter().enumerate() {
            s[(i, j)] = g.row(ki).tr_dot(&pinv_gt.column(kj));
        }
        r[i] = -(h[ki] + g.row(ki).tr_dot(pinv_c));
    }
    // Dependent active rows make S singular: reject rather than guess.
    let chol = Cholesky::<f64, Dyn>::new(s)?;
    let diag_min = chol.l_dirty().diagonal().iter().fold(f64::INFINITY, |a, &b| a.min(b.abs()));
    let diag_max = chol.l_dirty().diagonal().amax();
    if diag_min.is_nan() || diag_min <= 1e-7 * diag_max {
        return None;
    }
    let lambda = chol.solve(&r);
    let mut x = -pinv_c.clone();
    for (i, &k) in active.iter().enumerate() {
        x -= pinv_gt.column(k) * lambda[i];
    }
    Some((x, lambda))
}

#[cfg(test)]
mod tests;
