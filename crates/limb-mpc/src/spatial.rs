//! The QP of Fig. 2 in three dimensions (Section III with d = 3), on a
//! [`SpatialModel`]'s linear model: the same cost (Eq. 7-9) and the same
//! constraints (Eq. 10-13), each of the two conic ones in the paper's
//! sampled form or exact. The decision variable is `u = dx_eq` (stacked
//! `3n`, m); with `Q = dq/dx_eq` and `F = df/dx_eq` (Eq. 17, 19) the
//! predicted joint angles are `q + Q u` and the forces on the limb `f + F u`.
//!
//! - The step limit (Eq. 11): `s_j . u_i <= step` over directions `s_j`
//!   sampled on the unit sphere ([`SpatialStepLimit::Sampled`], the paper's),
//!   or `|u_i| <= step` as a second-order cone ([`SpatialStepLimit::Exact`]).
//! - The friction cone (Eq. 12): `c_j . f_i <= mu N_i` over directions `c_j`
//!   sampled around the contact's tangent circle ([`SpatialFriction::Pyramid`],
//!   the paper's `c_ij`, which lets the tangential force reach `mu N /
//!   cos(pi / k)` between its `k` facets), or `|f_t,i| <= mu N_i` as a
//!   second-order cone ([`SpatialFriction::Exact`]; Clarabel solves cones
//!   natively).
//!
//! `N_i = -n_i . f_i` is contact `i`'s compressive normal force, `n_i` the
//! limb surface's outward normal. Whatever the solver returns, the step
//! commanded stays within the step limit: a failed solve commands no step,
//! a solved one is clipped to the limit's norm.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SupportedConeT};
use limb_model::spatial::DIM3;
use limb_model::{ModelError, SpatialModel};
use nalgebra::Vector3;

use crate::error::MpcError;
use crate::qp::HESSIAN_SCALE;
use crate::solver::QpStatus;
use crate::{Matrix, Vector};

/// Eq. 11 in three dimensions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SpatialStepLimit {
    /// `s_j . u_i <= step` over this many directions spread over the unit
    /// sphere ([`sphere_directions`]; the polytope contains the ball).
    Sampled {
        /// How many directions (at least 6).
        directions: usize,
    },
    /// `|u_i| <= step`, a second-order cone.
    Exact,
}

/// Eq. 12 in three dimensions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SpatialFriction {
    /// `c_j . f_i <= mu N_i` over this many tangent directions, evenly
    /// around the tangent circle (the paper's sampled cone).
    Pyramid {
        /// How many facets (at least 3).
        facets: usize,
    },
    /// `|f_t,i| <= mu N_i`, a second-order cone.
    Exact,
}

/// The 3D QP's parameters, with the paper's weights and limits.
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialQpParams {
    /// `alpha`, weight of the joint-tracking term (Eq. 7), 1/rad^2.
    pub alpha: f64,
    /// `beta`, weight of every contact's force term (Eq. 8), 1/N^2.
    pub beta: f64,
    /// `gamma`, weight of the normal-force balance term (Eq. 9), 1/N^2.
    pub gamma: f64,
    /// The step limit of each effector, m (Eq. 11).
    pub step_limit_m: f64,
    /// How Eq. 11 is written.
    pub step: SpatialStepLimit,
    /// The controller's friction coefficient (Eq. 12).
    pub mu: f64,
    /// How Eq. 12 is written.
    pub friction: SpatialFriction,
    /// Smallest compressive normal force, N (Eq. 13).
    pub f_break_n: f64,
    /// Largest compressive normal force, N (Eq. 13).
    pub f_discomfort_n: f64,
    /// Each joint coordinate's `[min, max]` angle, rad (Eq. 10); empty: none.
    pub joint_limits_rad: Vec<[f64; 2]>,
}

impl Default for SpatialQpParams {
    fn default() -> Self {
        Self {
            alpha: 5e8,
            beta: 500.0,
            gamma: 1.0,
            step_limit_m: 0.01,
            step: SpatialStepLimit::Exact,
            mu: 0.15,
            friction: SpatialFriction::Exact,
            f_break_n: 5.0,
            f_discomfort_n: 150.0,
            joint_limits_rad: Vec::new(),
        }
    }
}

/// One solved step of the 3D QP ([`solve_spatial_step`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialStep {
    /// The change of the effectors' equilibrium positions commanded, m
    /// (stacked `3n`; zero when the solve failed).
    pub dx_eq: Vector,
    /// The predicted change of the joint angles `Q dx_eq`, rad.
    pub dq_pred: Vector,
    /// The predicted forces on the limb `f + F dx_eq`, N (stacked `3n`).
    pub forces_pred_n: Vector,
    /// The solver's status.
    pub status: QpStatus,
    /// Interior-point iterations.
    pub iterations: u32,
}

/// `count` unit directions spread over the sphere, in antipodal pairs (a
/// Fibonacci lattice on the upper half and its negation): the `s_j` of
/// Eq. 11's sampled form.
pub fn sphere_directions(count: usize) -> Vec<Vector3<f64>> {
    let half = count.div_ceil(2).max(1);
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let upper: Vec<Vector3<f64>> = (0..half)
        .map(|i| {
            let z = (i as f64 + 0.5) / half as f64;
            let r = (1.0 - z * z).sqrt();
            let a = golden * i as f64;
            Vector3::new(r * a.cos(), r * a.sin(), z)
        })
        .collect();
    upper.iter().copied().chain(upper.iter().map(|d| -d)).take(count.max(2)).collect()
}

/// An orthonormal basis `(t1, t2)` of the plane normal to the unit `n`.
pub fn tangent_basis(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let e = if n.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let t1 = n.cross(&e).normalize();
    (t1, n.cross(&t1))
}

fn invalid(field: &str, reason: impl Into<String>) -> MpcError {
    MpcError::InvalidParameter { field: field.into(), reason: reason.into() }
}

impl SpatialQpParams {
    /// Check every field for a model with `dofs` joint coordinates.
    pub fn validate(&self, dofs: usize) -> Result<(), MpcError> {
        limb_model::check::all_positive(&[
            ("alpha", self.alpha),
            ("step_limit_m", self.step_limit_m),
            ("mu", self.mu),
            ("f_discomfort_n", self.f_discomfort_n),
        ])?;
        limb_model::check::all_non_negative(&[
            ("beta", self.beta),
            ("gamma", self.gamma),
            ("f_break_n", self.f_break_n),
        ])?;
        if self.f_break_n >= self.f_discomfort_n {
            return Err(invalid("f_break_n", "must be below f_discomfort_n"));
        }
        if let SpatialStepLimit::Sampled { directions } = self.step
            && directions < 6
        {
            return Err(invalid("step.directions", format!("needs at least 6, got {directions}")));
        }
        if let SpatialFriction::Pyramid { facets } = self.friction
            && facets < 3
        {
            return Err(invalid("friction.facets", format!("needs at least 3, got {facets}")));
        }
        if !self.joint_limits_rad.is_empty() {
            if self.joint_limits_rad.len() != dofs {
                return Err(invalid(
                    "joint_limits_rad",
                    format!(
                        "needs one [min, max] per joint coordinate ({dofs}), got {}",
                        self.joint_limits_rad.len()
                    ),
                ));
            }
            for (j, l) in self.joint_limits_rad.iter().enumerate() {
                if !(l[0].is_finite() && l[1].is_finite() && l[0] < l[1]) {
                    return Err(invalid(
                        &format!("joint_limits_rad[{j}]"),
                        format!("needs min < max, got {l:?}"),
                    ));
                }
            }
        }
        Ok(())
    }
}

/// Rows of `A u + s = b` of one cone, built up.
struct Rows {
    a: Vec<Vector>,
    b: Vec<f64>,
}

impl Rows {
    fn new() -> Self {
        Self { a: Vec::new(), b: Vec::new() }
    }
    fn push(&mut self, a: Vector, b: f64) {
        self.a.push(a);
        self.b.push(b);
    }
}

/// One step of the 3D QP at joint angles `q` with forces on the limb
/// `forces_n` (stacked `3n`, N), effector stiffness `stiffness` (`3n x 3n`,
/// N/m), towards the joint change `dq_des` (rad).
pub fn solve_spatial_step(
    model: &SpatialModel,
    q: &Vector,
    stiffness: &Matrix,
    forces_n: &Vector,
    dq_des: &Vector,
    params: &SpatialQpParams,
) -> Result<SpatialStep, MpcError> {
    let (m, n) = (model.num_dofs(), model.num_contacts());
    let nd = DIM3 * n;
    params.validate(m)?;
    if dq_des.len() != m {
        return Err(ModelError::DimensionMismatch { what: "dq_des", expected: m, got: dq_des.len() }.into());
    }
    for (what, v) in [("dq_des", dq_des), ("forces_n", forces_n)] {
        if !v.iter().all(|x| x.is_finite()) {
            return Err(MpcError::InvalidState { what, reason: "must be finite".into() });
        }
    }
    let lin = model.linearize(q, stiffness, forces_n)?;
    let normals = model.normals(q)?;
    let (qm, fm) = (&lin.dq_dxeq, &lin.df_dxeq);
    // Each contact's rows of F transposed (3n x 3: F_i^T) and its force now.
    let ft: Vec<Matrix> = (0..n).map(|i| fm.rows(DIM3 * i, DIM3).transpose()).collect();
    let f_now: Vec<Vector3<f64>> = (0..n).map(|i| forces_n.fixed_rows::<3>(DIM3 * i).into_owned()).collect();
    // N_i(u) = N0_i + b_i . u, the compressive normal force.
    let normal0: Vec<f64> = (0..n).map(|i| -normals[i].dot(&f_now[i])).collect();
    let normal_row: Vec<Vector> = (0..n).map(|i| -(&ft[i] * normals[i])).collect();

    // Cost: alpha |dq_des - Q u|^2 + beta sum |f_i + F_i u|^2
    //       + gamma sum_{i<j} (N_i - N_j)^2, as 1/2 u^T P u + c^T u.
    let mut p = (qm.transpose() * qm) * (2.0 * params.alpha);
    let mut c = -(qm.transpose() * dq_des) * (2.0 * params.alpha);
    for i in 0..n {
        p += (&ft[i] * ft[i].transpose()) * (2.0 * params.beta);
        c += (&ft[i] * f_now[i]) * (2.0 * params.beta);
        for j in i + 1..n {
            let d = &normal_row[i] - &normal_row[j];
            p += (&d * d.transpose()) * (2.0 * params.gamma);
            c += &d * (2.0 * params.gamma * (normal0[i] - normal0[j]));
        }
    }
    let scale = HESSIAN_SCALE / p.diagonal().amax().max(f64::MIN_POSITIVE);
    p *= scale;
    c *= scale;

    // Linear rows (the non-negative cone): Eq. 10, 13 and the sampled 11, 12.
    let mut lin_rows = Rows::new();
    for (j, l) in params.joint_limits_rad.iter().enumerate() {
        let row = qm.row(j).transpose();
        lin_rows.push(row.clone(), l[1] - q[j]);
        lin_rows.push(-row, q[j] - l[0]);
    }
    for i in 0..n {
        lin_rows.push(-normal_row[i].clone(), normal0[i] - params.f_break_n);
        lin_rows.push(normal_row[i].clone(), params.f_discomfort_n - normal0[i]);
    }
    if let SpatialFriction::Pyramid { facets } = params.friction {
        for i in 0..n {
            let (t1, t2) = tangent_basis(&normals[i]);
            for k in 0..facets {
                let a = 2.0 * std::f64::consts::PI * k as f64 / facets as f64;
                let cj = t1 * a.cos() + t2 * a.sin();
                let row = &ft[i] * cj - &normal_row[i] * params.mu;
                lin_rows.push(row, params.mu * normal0[i] - cj.dot(&f_now[i]));
            }
        }
    }
    if let SpatialStepLimit::Sampled { directions } = params.step {
        for s in sphere_directions(directions) {
            for i in 0..n {
                let mut row = Vector::zeros(nd);
                row.fixed_rows_mut::<3>(DIM3 * i).copy_from(&s);
                lin_rows.push(row, params.step_limit_m);
            }
        }
    }
    // Cones: the exact 11 and 12.
    let mut cones = vec![SupportedConeT::NonnegativeConeT(lin_rows.a.len())];
    let mut all = lin_rows;
    if params.friction == SpatialFriction::Exact {
        for i in 0..n {
            // s = (mu N_i, t1 . f_i, t2 . f_i) = b - A u in the cone.
            let (t1, t2) = tangent_basis(&normals[i]);
            all.push(-&normal_row[i] * params.mu, params.mu * normal0[i]);
            all.push(-(&ft[i] * t1), t1.dot(&f_now[i]));
            all.push(-(&ft[i] * t2), t2.dot(&f_now[i]));
            cones.push(SupportedConeT::SecondOrderConeT(3));
        }
    }
    if params.step == SpatialStepLimit::Exact {
        for i in 0..n {
            // s = (step, u_i) in the cone.
            all.push(Vector::zeros(nd), params.step_limit_m);
            for k in 0..DIM3 {
                let mut row = Vector::zeros(nd);
                row[DIM3 * i + k] = -1.0;
                all.push(row, 0.0);
            }
            cones.push(SupportedConeT::SecondOrderConeT(4));
        }
    }
    let a = Matrix::from_fn(all.a.len(), nd, |r, col| all.a[r][col]);
    let (status, x, iterations) = solve(&p, c.as_slice(), &a, &all.b, &cones);
    let solved = matches!(status, QpStatus::Solved | QpStatus::AlmostSolved);
    let mut dx_eq = if solved { Vector::from_vec(x) } else { Vector::zeros(nd) };
    for i in 0..n {
        let mut ui = dx_eq.fixed_rows_mut::<3>(DIM3 * i);
        let norm = ui.norm();
        if norm > params.step_limit_m {
            ui *= params.step_limit_m / norm;
        }
    }
    if !dx_eq.iter().all(|v| v.is_finite()) {
        dx_eq = Vector::zeros(nd);
    }
    Ok(SpatialStep { dq_pred: qm * &dx_eq, forces_pred_n: forces_n + fm * &dx_eq, dx_eq, status, iterations })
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

/// Clarabel on `min 1/2 u^T P u + c^T u, A u + s = b, s in cones`.
fn solve(
    p: &Matrix,
    c: &[f64],
    a: &Matrix,
    b: &[f64],
    cones: &[SupportedConeT<f64>],
) -> (QpStatus, Vec<f64>, u32) {
    let n = p.nrows();
    let Ok(settings) = DefaultSettingsBuilder::default().verbose(false).build() else {
        return (QpStatus::SetupFailed, vec![0.0; n], 0);
    };
    let Ok(mut solver) = DefaultSolver::new(&csc(p, true), c, &csc(a, false), b, cones, settings) else {
        return (QpStatus::SetupFailed, vec![0.0; n], 0);
    };
    solver.solve();
    (QpStatus::from(solver.solution.status), solver.solution.x.clone(), solver.solution.iterations)
}
