//! The 3D QP in Clarabel: the linear rows in the non-negative cone and the
//! exact Eq. 11 and 12 as second-order cones, set up from scratch for each
//! solve.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use limb_model::spatial::DIM3;

use super::params::{SpatialFriction, SpatialQpParams, SpatialStepLimit};
use super::problem::{PoolRow, Problem, Row};
use crate::solver::QpStatus;
use crate::{Matrix, Vector};

/// Clarabel's answer: its status, the minimiser `u` (m) and its iterations.
pub(crate) struct ConicSolution {
    pub status: QpStatus,
    pub u: Vector,
    pub iterations: u32,
}

/// Solve `problem` with the exact cones `params` asks for. The solver works
/// in `v = u / step` (so `|v_e| <= 1` and its absolute tolerances act on
/// numbers of order one), as the planar controller's does.
pub(crate) fn solve(problem: &Problem, params: &SpatialQpParams) -> ConicSolution {
    let s = params.step_limit_m;
    let nu = problem.c.len();
    let mut rows: Vec<Row> = problem.rows.clone();
    rows.extend(problem.pool_rows().map(|r| problem.pool_row(r, params)));
    let mut cones = vec![SupportedConeT::NonnegativeConeT(rows.len())];
    if params.friction == SpatialFriction::Exact {
        for pad in &problem.pads {
            // (mu N_e, t1 . f_e, t2 . f_e) = b - A u in the cone.
            let (t1, t2) = pad.tangents;
            rows.push((-&pad.normal_row * pad.mu, pad.mu * pad.normal_n));
            rows.push((-(&pad.ft * t1), t1.dot(&pad.force)));
            rows.push((-(&pad.ft * t2), t2.dot(&pad.force)));
            cones.push(SupportedConeT::SecondOrderConeT(3));
        }
    }
    if params.step == SpatialStepLimit::Exact {
        for e in 0..problem.num_effectors() {
            // (step, u_e) in the cone.
            rows.push((Vector::zeros(nu), s));
            for k in 0..DIM3 {
                let mut row = Vector::zeros(nu);
                row[DIM3 * e + k] = -1.0;
                rows.push((row, 0.0));
            }
            cones.push(SupportedConeT::SecondOrderConeT(1 + DIM3));
        }
    }
    let a = Matrix::from_fn(rows.len(), nu, |r, col| rows[r].0[col] * s);
    let b: Vec<f64> = rows.iter().map(|r| r.1).collect();
    let c = &problem.c / s;
    solution(clarabel(&problem.p, &c, &a, &b, &cones), nu, s)
}

/// The relaxed QP: variables `[u; sigma]`, every linear row but the step
/// directions `g . u - sigma_k <= h` and every exact friction cone `|f_t|
/// <= mu N + sigma_e`, `sigma >= 0`, at a cost of `relaxation_penalty`
/// per unit (an exact L1 penalty: the QP's own minimiser when it is
/// feasible); the step limit stays hard. Feasible whenever no step is
/// (`u = 0` with every violation in `sigma`). Returns `u` alone.
pub(crate) fn solve_relaxed(problem: &Problem, params: &SpatialQpParams) -> ConicSolution {
    let s = params.step_limit_m;
    let nu = problem.c.len();
    let mut linear: Vec<(Row, bool)> = problem.rows.iter().map(|r| (r.clone(), true)).collect();
    for r in problem.pool_rows() {
        let soft = !matches!(r, PoolRow::Direction(..));
        linear.push((problem.pool_row(r, params), soft));
    }
    let exact_friction = params.friction == SpatialFriction::Exact;
    let soft_linear = linear.iter().filter(|(_, soft)| *soft).count();
    let ns = soft_linear + if exact_friction { problem.num_effectors() } else { 0 };
    let nv = nu + ns;
    // Rows of A [v; sigma] + slack = b, v = u / s.
    let mut a_rows: Vec<(Vector, f64)> = Vec::new();
    let mut k = 0;
    for ((g, h), soft) in &linear {
        let mut row = Vector::zeros(nv);
        row.rows_mut(0, nu).copy_from(&(g * s));
        if *soft {
            row[nu + k] = -1.0;
            k += 1;
        }
        a_rows.push((row, *h));
    }
    for j in 0..ns {
        let mut row = Vector::zeros(nv);
        row[nu + j] = -1.0;
        a_rows.push((row, 0.0));
    }
    let mut cones = vec![SupportedConeT::NonnegativeConeT(a_rows.len())];
    if exact_friction {
        for pad in &problem.pads {
            let (t1, t2) = pad.tangents;
            let mut first = Vector::zeros(nv);
            first.rows_mut(0, nu).copy_from(&(-&pad.normal_row * (pad.mu * s)));
            first[nu + k] = -1.0;
            k += 1;
            a_rows.push((first, pad.mu * pad.normal_n));
            for t in [t1, t2] {
                let mut row = Vector::zeros(nv);
                row.rows_mut(0, nu).copy_from(&(-(&pad.ft * t) * s));
                a_rows.push((row, t.dot(&pad.force)));
            }
            cones.push(SupportedConeT::SecondOrderConeT(3));
        }
    }
    if params.step == SpatialStepLimit::Exact {
        for e in 0..problem.num_effectors() {
            a_rows.push((Vector::zeros(nv), 1.0));
            for d in 0..DIM3 {
                let mut row = Vector::zeros(nv);
                row[DIM3 * e + d] = -1.0;
                a_rows.push((row, 0.0));
            }
            cones.push(SupportedConeT::SecondOrderConeT(1 + DIM3));
        }
    }
    let a = Matrix::from_fn(a_rows.len(), nv, |r, col| a_rows[r].0[col]);
    let b: Vec<f64> = a_rows.iter().map(|r| r.1).collect();
    let mut p = Matrix::zeros(nv, nv);
    p.view_mut((0, 0), (nu, nu)).copy_from(&problem.p);
    let mut c = Vector::zeros(nv);
    c.rows_mut(0, nu).copy_from(&(&problem.c / s));
    c.rows_mut(nu, ns).fill(params.relaxation_penalty * problem.cost_scale / (s * s));
    solution(clarabel(&p, &c, &a, &b, &cones), nu, s)
}

/// Clarabel on `min 1/2 x^T P x + c^T x, A x + s = b, s in cones`, set up
/// for this solve alone: its status, `x` and iterations, or `None` when it
/// could not be set up.
pub(crate) fn clarabel(
    p: &Matrix,
    c: &Vector,
    a: &Matrix,
    b: &[f64],
    cones: &[SupportedConeT<f64>],
) -> Option<(SolverStatus, Vec<f64>, u32)> {
    let settings = DefaultSettingsBuilder::default().verbose(false).build().ok()?;
    let mut solver =
        DefaultSolver::new(&csc(p, true), c.as_slice(), &csc(a, false), b, cones, settings).ok()?;
    solver.solve();
    Some((solver.solution.status, std::mem::take(&mut solver.solution.x), solver.solution.iterations))
}

/// The step `u` (the first `nu` entries of Clarabel's `x`, scaled back by
/// `s` from `v = u / s`) of a solve, or no step with `SetupFailed`.
fn solution(out: Option<(SolverStatus, Vec<f64>, u32)>, nu: usize, s: f64) -> ConicSolution {
    match out {
        Some((status, x, iterations)) => ConicSolution {
            status: QpStatus::from(status),
            u: Vector::from_column_slice(&x[..nu]) * s,
            iterations,
        },
        None => ConicSolution { status: QpStatus::SetupFailed, u: Vector::zeros(nu), iterations: 0 },
    }
}

/// The entries of `a` (those of its upper triangle when `upper`) in
/// compressed sparse columns, zeros left out.
fn csc(a: &Matrix, upper: bool) -> CscMatrix<f64> {
    let (rows, cols) = a.shape();
    let (mut colptr, mut rowval, mut nzval) = (vec![0], Vec::new(), Vec::new());
    for j in 0..cols {
        for i in 0..rows {
            let v = a[(i, j)];
            if v != 0.0 && (!upper || i <= j) {
                rowval.push(i);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(rows, cols, colptr, rowval, nzval)
}
