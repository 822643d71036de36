//! Clarabel with a fixed sparsity pattern, built once and updated each step.
//!
//! The problems are small; the pattern is the upper triangle of `P` (dense)
//! and the entries of `A` that can ever be non-zero (a mask given once:
//! the step-limit rows and the slack columns are structurally sparse), and
//! it includes entries that happen to be zero at a given step. Clarabel is set up on the first solve
//! (so its equilibration sees real data) with presolve, chordal
//! decomposition and dropping of structural zeros off, which is what allows
//! `update_P/q/A/b` afterwards.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

use crate::Matrix;
use crate::error::MpcError;

/// Most variables of a [`FixedPatternQp`]: the controller's QP has `2 n`
/// (plus slacks when relaxed), a dozen for three effectors; a thousand
/// keeps the dense pattern's memory (n x m) within a few hundred MB.
pub const MAX_QP_VARS: usize = 1000;
/// Most inequality rows of a [`FixedPatternQp`] (the controller's have
/// about `10 n + 2 m`).
pub const MAX_QP_ROWS: usize = 10_000;

/// How the last QP of a step ended: Clarabel's status (its names, one
/// serde and `Display` form), or that its set-up failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum QpStatus {
    /// Not solved (the solver did not run).
    Unsolved,
    /// Solved (Clarabel's, or the active set's certified solution).
    Solved,
    /// The problem is infeasible.
    PrimalInfeasible,
    /// The problem is unbounded.
    DualInfeasible,
    /// Solved to reduced accuracy.
    AlmostSolved,
    /// Infeasible to reduced accuracy.
    AlmostPrimalInfeasible,
    /// Unbounded to reduced accuracy.
    AlmostDualInfeasible,
    /// The iteration limit was reached.
    MaxIterations,
    /// The time limit was reached.
    MaxTime,
    /// A numerical error stopped the solver.
    NumericalError,
    /// The solver made too little progress.
    InsufficientProgress,
    /// A user callback stopped the solver.
    CallbackTerminated,
    /// The problem could not be set up ([`QpSolveError`]).
    SetupFailed,
}

impl From<SolverStatus> for QpStatus {
    fn from(s: SolverStatus) -> Self {
        match s {
            SolverStatus::Unsolved => Self::Unsolved,
            SolverStatus::Solved => Self::Solved,
            SolverStatus::PrimalInfeasible => Self::PrimalInfeasible,
            SolverStatus::DualInfeasible => Self::DualInfeasible,
            SolverStatus::AlmostSolved => Self::AlmostSolved,
            SolverStatus::AlmostPrimalInfeasible => Self::AlmostPrimalInfeasible,
            SolverStatus::AlmostDualInfeasible => Self::AlmostDualInfeasible,
            SolverStatus::MaxIterations => Self::MaxIterations,
            SolverStatus::MaxTime => Self::MaxTime,
            SolverStatus::NumericalError => Self::NumericalError,
            SolverStatus::InsufficientProgress => Self::InsufficientProgress,
            SolverStatus::CallbackTerminated => Self::CallbackTerminated,
        }
    }
}

impl std::fmt::Display for QpStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // The variant's name, as serde writes it.
        std::fmt::Debug::fmt(self, f)
    }
}

/// Why a [`FixedPatternQp`] could not solve (the problem itself was never
/// looked at: a solve that ran has a [`SolveOutcome`] with Clarabel's
/// status, infeasible or not).
#[derive(Debug, thiserror::Error)]
pub enum QpSolveError {
    /// The data do not fit the fixed size or sparsity pattern.
    #[error("the QP's data do not fit its fixed pattern: {0}")]
    Pattern(&'static str),
    /// Clarabel's settings could not be built.
    #[error("Clarabel's settings: {0}")]
    Settings(#[from] clarabel::solver::DefaultSettingsBuilderError),
    /// Clarabel's solver cannot be reused with new data (its settings
    /// forbid data updates), which the fixed pattern relies on.
    #[error("Clarabel's solver cannot be updated: {0}")]
    NotReusable(&'static str),
    /// Clarabel rejected the problem's set-up.
    #[error("Clarabel rejected the problem: {0}")]
    Setup(#[from] clarabel::solver::SolverError),
    /// Clarabel rejected a data update.
    #[error("Clarabel rejected a data update: {0}")]
    Update(#[from] clarabel::solver::DataUpdateError),
}

/// Result of one Clarabel solve.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveOutcome {
    /// Clarabel's status.
    pub status: SolverStatus,
    /// Primal solution.
    pub x: Vec<f64>,
    /// Multipliers of `A x <= b` (non-negative).
    pub z: Vec<f64>,
    /// Interior-point iterations.
    pub iterations: u32,
}

/// A dense QP `min 1/2 x^T P x + q^T x  s.t.  A x <= b` of fixed size whose
/// Clarabel solver is reused across solves.
pub struct FixedPatternQp {
    n: usize,
    m: usize,
    /// Column-major mask of the structural non-zeros of `A`, `m x n`.
    a_mask: Vec<bool>,
    max_iter: u32,
    solver: Option<DefaultSolver<f64>>,
    p_nz: Vec<f64>,
    a_nz: Vec<f64>,
    q_buf: Vec<f64>,
    b_buf: Vec<f64>,
}

impl std::fmt::Debug for FixedPatternQp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FixedPatternQp")
            .field("n", &self.n)
            .field("m", &self.m)
            .field("set_up", &self.solver.is_some())
            .finish()
    }
}

fn dense_upper_csc(n: usize) -> (Vec<usize>, Vec<usize>) {
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::with_capacity(n * (n + 1) / 2);
    colptr.push(0);
    for j in 0..n {
        rowval.extend(0..=j);
        colptr.push(rowval.len());
    }
    (colptr, rowval)
}

fn masked_csc(m: usize, n: usize, mask: &[bool]) -> (Vec<usize>, Vec<usize>) {
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::new();
    colptr.push(0);
    for j in 0..n {
        rowval.extend((0..m).filter(|&i| mask[j * m + i]));
        colptr.push(rowval.len());
    }
    (colptr, rowval)
}

impl FixedPatternQp {
    /// A problem with `n` variables and `m` inequality rows whose `A` may
    /// be non-zero only where `a_mask` (column-major, `m x n`) is true; a
    /// mask of the wrong length means dense.
    /// Errors on sizes outside `1..=MAX_QP_VARS` variables and
    /// `1..=MAX_QP_ROWS` rows (checked before anything is allocated).
    pub fn new(n: usize, m: usize, a_mask: Vec<bool>, max_iter: u32) -> Result<Self, MpcError> {
        for (field, v, max) in [("n", n, MAX_QP_VARS), ("m", m, MAX_QP_ROWS)] {
            if !(1..=max).contains(&v) {
                return Err(MpcError::InvalidParameter {
                    field: field.into(),
                    reason: format!("a QP needs 1 to {max}, got {v}"),
                });
            }
        }
        let a_mask = if a_mask.len() == m * n { a_mask } else { vec![true; m * n] };
        Ok(Self {
            n,
            m,
            a_mask,
            max_iter,
            solver: None,
            p_nz: Vec::new(),
            a_nz: Vec::new(),
            q_buf: Vec::new(),
            b_buf: Vec::new(),
        })
    }

    /// Number of variables.
    pub fn num_vars(&self) -> usize {
        self.n
    }

    /// Number of inequality rows.
    pub fn num_rows(&self) -> usize {
        self.m
    }

    fn settings(&self) -> Result<DefaultSettings<f64>, QpSolveError> {
        DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .input_sparse_dropzeros(false)
            .max_iter(self.max_iter)
            .build()
            .map_err(QpSolveError::from)
    }

    /// Solve with new data of the fixed size (`p` is read from its upper
    /// triangle). An error only when the data do not fit the pattern or
    /// Clarabel rejects the set-up or an update, which the callers treat as
    /// a solver failure.
    pub fn solve(
        &mut self,
        p: &Matrix,
        q: &[f64],
        a: &Matrix,
        b: &[f64],
    ) -> Result<SolveOutcome, QpSolveError> {
        if p.shape() != (self.n, self.n)
            || a.shape() != (self.m, self.n)
            || q.len() != self.n
            || b.len() != self.m
        {
            return Err(QpSolveError::Pattern("a matrix or vector of another size"));
        }
        self.p_nz.clear();
        for j in 0..self.n {
            for i in 0..=j {
                self.p_nz.push(p[(i, j)]);
            }
        }
        self.a_nz.clear();
        // nalgebra is column-major, as is CSC. An entry outside the mask
        // must be zero; otherwise the data does not fit the pattern.
        for (&v, &keep) in a.as_slice().iter().zip(&self.a_mask) {
            if keep {
                self.a_nz.push(v);
            } else if v != 0.0 {
                return Err(QpSolveError::Pattern("a non-zero entry of A outside the mask"));
            }
        }
        match self.solver.as_mut() {
            Some(solver) => {
                self.q_buf.clear();
                self.q_buf.extend_from_slice(q);
                self.b_buf.clear();
                self.b_buf.extend_from_slice(b);
                solver.update_P(&self.p_nz)?;
                solver.update_q(&self.q_buf)?;
                solver.update_A(&self.a_nz)?;
                solver.update_b(&self.b_buf)?;
            }
            None => {
                let (pc, pr) = dense_upper_csc(self.n);
                let (ac, ar) = masked_csc(self.m, self.n, &self.a_mask);
                let pm = CscMatrix::new(self.n, self.n, pc, pr, self.p_nz.clone());
                let am = CscMatrix::new(self.m, self.n, ac, ar, self.a_nz.clone());
                let cones = [SupportedConeT::NonnegativeConeT(self.m)];
                let solver = DefaultSolver::new(&pm, q, &am, b, &cones, self.settings()?)?;
                if !solver.is_data_update_allowed() {
                    return Err(QpSolveError::NotReusable("Clarabel would not allow data updates"));
                }
                self.solver = Some(solver);
            }
        }
        let Some(solver) = self.solver.as_mut() else {
            return Err(QpSolveError::NotReusable("no solver after set-up"));
        };
        solver.solve();
        let sol = &solver.solution;
        Ok(SolveOutcome {
            status: sol.status,
            x: sol.x.clone(),
            z: sol.z.clone(),
            iterations: sol.iterations,
        })
    }
}
