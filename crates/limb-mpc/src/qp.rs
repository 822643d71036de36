//! The QP of the paper's Fig. 2 in standard form.
//!
//! The decision variable is `u = dx_eq` (stacked `nd`, m). With the linear
//! model `Q = dq/dx_eq` (Eq. 17) and `F = df/dx_eq` (Eq. 19), the predicted
//! joint angles are `q + Q u` and the predicted forces `f + F u`. The cost
//!
//! `alpha |dq_des - Q u|^2` (Eq. 7)
//! `+ sum_i beta_i |f_i + F_i u|^2` (Eq. 8)
//! `+ sum_{i<j} gamma (n_i^T (f_i + F_i u) - n_j^T (f_j + F_j u))^2` (Eq. 9)
//!
//! is written `scale * (1/2 u^T P u + c^T u) + const`, and the constraints
//! (Eq. 10-13, and the optional stability row that is not in the paper) as
//! `G u <= h`, one row per [`ConstraintRow`].

use serde::{Deserialize, Serialize};

use limb_model::points::point as v2;
use limb_model::{ContactFrames, LinearModel, Stability};

use crate::params::MpcParams;
use crate::{Matrix, Vector};

/// After cost scaling, the largest diagonal entry of `P`. Chosen by
/// measurement: with 1 (or 1e-2), Clarabel's static regularisation (1e-8) is
/// no longer negligible against `P`'s smallest eigenvalues and it stops at
/// MaxIterations on some feasible states of the random-state test; 1e2 to
/// 1e4 solve them all in ~10 iterations.
pub const HESSIAN_SCALE: f64 = 1e3;

/// The four constraint families of Fig. 2.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ConstraintFamily {
    /// Eq. 10: a linear limit on the predicted joint angles.
    JointLimit,
    /// Eq. 11: the step limit of one effector along one direction `s_j`.
    StepLimit,
    /// Eq. 12: one side of the (sampled) friction cone of a contact.
    Friction,
    /// Eq. 13: the lower (`f_break`) or upper (`f_discomfort`) normal-force bound.
    NormalForce,
    /// Not in the paper: the predicted pose must stay statically stable, the
    /// smallest eigenvalue of the potential's Hessian (the exact matrix of
    /// Eq. 16) at least `min_stability_nm_per_rad`, to first order
    /// ([`limb_model::Stability`]). One row, present only when enabled.
    Stability,
}

impl ConstraintFamily {
    /// Families that the relaxed problem turns into soft constraints. Step
    /// limits are never relaxed.
    pub fn is_softenable(self) -> bool {
        !matches!(self, ConstraintFamily::StepLimit)
    }
}

/// What one row of `G u <= h` means.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ConstraintRow {
    /// The family.
    pub family: ConstraintFamily,
    /// The joint-limit index for [`ConstraintFamily::JointLimit`], else the contact index.
    pub index: usize,
    /// The step direction `j` for [`ConstraintFamily::StepLimit`], else 0.
    pub direction: usize,
    /// True for the upper side of a two-sided constraint (for friction: the
    /// distal side of the cone; for normal force: `f_discomfort`).
    pub upper: bool,
}

/// The row's one text form, as logs and Python show it: `joint1+` (joint
/// limit 1, upper side), `step10-` (effector 1, step direction 0, lower),
/// `friction0+`, `normal1-`, `stability`.
impl std::fmt::Display for ConstraintRow {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let side = if self.upper { '+' } else { '-' };
        match self.family {
            ConstraintFamily::JointLimit => write!(f, "joint{}{side}", self.index),
            ConstraintFamily::StepLimit => write!(f, "step{}{}{side}", self.index, self.direction),
            ConstraintFamily::Friction => write!(f, "friction{}{side}", self.index),
            ConstraintFamily::NormalForce => write!(f, "normal{}{side}", self.index),
            ConstraintFamily::Stability => f.write_str("stability"),
        }
    }
}

/// Values of the three cost terms at a solution, in the paper's (unscaled) units.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct CostTerms {
    /// Eq. 7, `alpha |dq_des - Q u|^2`.
    pub tracking: f64,
    /// Eq. 8, `sum_i beta_i |f_i + F_i u|^2`.
    pub force: f64,
    /// Eq. 9, the normal-force balance term.
    pub balance: f64,
}

impl CostTerms {
    /// The total cost.
    pub fn total(&self) -> f64 {
        self.tracking + self.force + self.balance
    }
}

/// The QP at one control step: `minimise 1/2 u^T P u + c^T u` subject to
/// `G u <= h` (already divided by [`QpData::scale`]).
#[derive(Debug, Clone, PartialEq)]
pub struct QpData {
    /// Hessian `P`, `nd x nd`, symmetric.
    pub p: Matrix,
    /// Linear cost `c`, `nd`.
    pub c: Vector,
    /// Constraint matrix `G`, one row per entry of `rows`.
    pub g: Matrix,
    /// Right-hand side `h`.
    pub h: Vector,
    /// Meaning of each row of `G`.
    pub rows: Vec<ConstraintRow>,
    /// The factor the paper's cost was divided by.
    pub scale: f64,
    /// Inputs kept to evaluate the cost terms.
    terms: TermData,
}

#[derive(Debug, Clone, PartialEq)]
struct TermData {
    q: Vector,
    alpha: f64,
    beta: Vec<f64>,
    gamma: f64,
    dq_des: Vector,
    q_map: Matrix,
    f: Vector,
    f_map: Matrix,
    normals: Vector,
}

/// What [`QpData::build`] assembles the QP from, all at the state it is
/// built at (the measured one, or where the limb settles with
/// `predict_settling`). Owned: the QP keeps what its cost terms need.
#[derive(Debug, Clone)]
pub struct QpInputs {
    /// Joint angles, rad.
    pub q: Vector,
    /// Desired change of the joint angles from `q`, rad.
    pub dq_des: Vector,
    /// Contact forces on the limb, stacked `nd`, N.
    pub f: Vector,
    /// The linear model: `dq/dx_eq` (Eq. 17) and `df/dx_eq` (Eq. 19).
    pub linear: LinearModel,
    /// The contacts' normals, tangents and links.
    pub frames: ContactFrames,
    /// The state's stability (needed when `min_stability_nm_per_rad` is
    /// set; without it the row is `0 <= 0`, which is how the fixed row
    /// layout is learnt).
    pub stability: Option<Stability>,
    /// How far the normal-force bounds (Eq. 13) stay inside `f_break` and
    /// `f_discomfort` (the controller's resolved
    /// [`crate::MpcParams::normal_force_reserve`]).
    pub force_reserve: crate::NormalForceReserve,
}

impl QpData {
    /// The problem as [`crate::active_set::solve`] takes it.
    pub fn view(&self) -> crate::active_set::Qp<'_> {
        crate::active_set::Qp { p: &self.p, c: &self.c, g: &self.g, h: &self.h }
    }

    /// Number of rows of `G` for a limb with `n` contacts under `params`.
    pub fn num_rows(params: &MpcParams, n: usize) -> usize {
        2 * params.joint_limits.len()
            + 2 * n * params.step_directions.len()
            + 4 * n
            + usize::from(params.min_stability_nm_per_rad.is_some())
    }

    /// Assemble the QP (Fig. 2) from the linear model and the state.
    pub fn build(inp: QpInputs, params: &MpcParams) -> Self {
        let QpInputs { q, dq_des, f, linear, frames, stability, force_reserve } = inp;
        let nd = f.len();
        let n = nd / 2;
        let (q_map, f_map, f) = (&linear.dq_dxeq, &linear.df_dxeq, &f);
        // Hessian and gradient of the unscaled cost (the factor 2 of the
        // squares is folded into P so that the cost is 1/2 u^T P u + c^T u).
        let mut p = 2.0 * params.alpha * q_map.transpose() * q_map;
        let mut c = -2.0 * params.alpha * q_map.transpose() * &dq_des;
        for i in 0..n {
            let fi_map = f_map.rows(2 * i, 2);
            let fi = f.rows(2 * i, 2);
            let b = params.beta[i];
            p += 2.0 * b * fi_map.transpose() * fi_map;
            c += 2.0 * b * fi_map.transpose() * fi;
        }
        // w_i = F_i^T n_i: the gradient of contact i's normal component.
        let w: Vec<Vector> = (0..n).map(|i| f_map.rows(2 * i, 2).transpose() * frames.normal(i)).collect();
        let fn_: Vec<f64> = (0..n).map(|i| frames.normal(i).dot(&v2(f, i))).collect();
        for i in 0..n {
            for j in i + 1..n {
                let wij = &w[i] - &w[j];
                let dij = fn_[i] - fn_[j];
                p += 2.0 * params.gamma * &wij * wij.transpose();
                c += 2.0 * params.gamma * dij * &wij;
            }
        }
        // Scale so the largest diagonal entry of P is HESSIAN_SCALE.
        let scale = if params.scale_cost {
            let d = p.diagonal().amax();
            if d.is_finite() && d > 0.0 { d / HESSIAN_SCALE } else { 1.0 }
        } else {
            1.0
        };
        p /= scale;
        c /= scale;
        // Symmetrise against rounding.
        let p = 0.5 * (&p + p.transpose());

        let rows_n = Self::num_rows(params, n);
        let mut g = Matrix::zeros(rows_n, nd);
        let mut h = Vector::zeros(rows_n);
        let mut rows = Vec::with_capacity(rows_n);
        let mut r = 0;
        let mut push = |g_row: &Vector, h_val: f64, row: ConstraintRow, g: &mut Matrix, h: &mut Vector| {
            g.set_row(r, &g_row.transpose());
            h[r] = h_val;
            rows.push(row);
            r += 1;
        };
        // Eq. 10: min <= a^T (q + Q u) <= max.
        for (k, lim) in params.joint_limits.iter().enumerate() {
            let a = Vector::from_column_slice(&lim.coefficients);
            let aq = a.dot(&q);
            let row = q_map.transpose() * &a;
            let base =
                ConstraintRow { family: ConstraintFamily::JointLimit, index: k, direction: 0, upper: true };
            push(&row, lim.max_rad - aq, base, &mut g, &mut h);
            push(&(-&row), aq - lim.min_rad, ConstraintRow { upper: false, ..base }, &mut g, &mut h);
        }
        // Eq. 11: -step <= s_j^T u_i <= step.
        for i in 0..n {
            for (j, s) in params.step_directions.iter().enumerate() {
                let mut row = Vector::zeros(nd);
                row[2 * i] = s[0];
                row[2 * i + 1] = s[1];
                let base = ConstraintRow {
                    family: ConstraintFamily::StepLimit,
                    index: i,
                    direction: j,
                    upper: true,
                };
                push(&row, params.step_limit_m, base, &mut g, &mut h);
                push(&(-&row), params.step_limit_m, ConstraintRow { upper: false, ..base }, &mut g, &mut h);
            }
        }
        // Normal and tangential components of the predicted force, each
        // `value + grad^T u`. In the paper's form they are taken in the
        // current contact frame: n^T (f + F u), c^T (f + F u). With
        // `rotate_contact_frames` they are taken in the frame of the
        // *predicted* pose, to first order: the frame turns with its link by
        // dq_l = Q_l u, and dn/dq_l = c, dc/dq_l = -n, which adds
        // (c^T f) Q_l u to the normal and -(n^T f) Q_l u to the tangential
        // component.
        let components: Vec<_> = (0..n)
            .map(|i| {
                let ni = frames.normal(i);
                let ci = frames.tangent(i);
                let fi = v2(f, i);
                let fi_map = f_map.rows(2 * i, 2);
                let mut grad_n = Vector::from_column_slice((fi_map.transpose() * ni).as_slice());
                let mut grad_c = Vector::from_column_slice((fi_map.transpose() * ci).as_slice());
                if params.rotate_contact_frames {
                    let ql = q_map.row(frames.links[i]).transpose();
                    grad_n += ci.dot(&fi) * &ql;
                    grad_c -= ni.dot(&fi) * &ql;
                }
                (ni.dot(&fi), grad_n, ci.dot(&fi), grad_c)
            })
            .collect();
        // Eq. 12 (d = 2, one tangent; c_i is orthogonal to n_i so
        // c^T (I - n n^T) = c^T): mu N <= T <= -mu N with N, T the predicted
        // normal and tangential components, i.e. T + mu N <= 0 and
        // mu N - T <= 0.
        let mu = (1.0 - params.friction_reserve) * params.mu;
        for (i, (nv, ng, cv, cg)) in components.iter().enumerate() {
            for (upper, sign) in [(true, 1.0), (false, -1.0)] {
                let row = sign * cg + mu * ng;
                let base =
                    ConstraintRow { family: ConstraintFamily::Friction, index: i, direction: 0, upper };
                push(&row, -(sign * cv + mu * nv), base, &mut g, &mut h);
            }
        }
        // Eq. 13 (its strict inequalities non-strict, as a QP needs): f_break <= -N <= f_discomfort,
        // each bound moved inward by the controller's reserve (`MpcParams::normal_force_reserve`).
        let (f_low, f_high) = force_reserve.bounds_n(params.f_break_n, params.f_discomfort_n);
        for (i, (nv, ng, _, _)) in components.iter().enumerate() {
            let base =
                ConstraintRow { family: ConstraintFamily::NormalForce, index: i, direction: 0, upper: true };
            // -N <= f_high:  -ng^T u <= f_high + nv
            push(&(-ng), f_high + nv, base, &mut g, &mut h);
            // -N >= f_low:  ng^T u <= -f_low - nv
            push(ng, -f_low - nv, ConstraintRow { upper: false, ..base }, &mut g, &mut h);
        }
        // Stability (not in the paper): lambda(q + Q u, f + F u) >= margin,
        // linearised as lambda + (Q^T dl/dq + F^T dl/df)^T u >= margin.
        if let Some(margin) = params.min_stability_nm_per_rad {
            let row =
                ConstraintRow { family: ConstraintFamily::Stability, index: 0, direction: 0, upper: false };
            match &stability {
                Some(st) => {
                    let grad = q_map.transpose() * &st.grad_q + f_map.transpose() * &st.grad_f;
                    push(&(-grad), st.min_eigenvalue_nm_per_rad - margin, row, &mut g, &mut h);
                }
                None => push(&Vector::zeros(nd), 0.0, row, &mut g, &mut h),
            }
        }
        debug_assert_eq!(r, rows_n);
        let terms = TermData {
            q,
            alpha: params.alpha,
            beta: params.beta.clone(),
            gamma: params.gamma,
            dq_des,
            f: f.clone(),
            q_map: linear.dq_dxeq,
            f_map: linear.df_dxeq,
            normals: frames.normals,
        };
        Self { p, c, g, h, rows, scale, terms }
    }

    /// The scaled objective `1/2 u^T P u + c^T u` (without its constant).
    pub fn objective(&self, u: &Vector) -> f64 {
        0.5 * u.dot(&(&self.p * u)) + self.c.dot(u)
    }

    /// Constraint slack `h - G u` (non-negative when feasible).
    pub fn slack(&self, u: &Vector) -> Vector {
        &self.h - &self.g * u
    }

    /// Largest constraint violation `max(0, max_k (G u - h)_k)`.
    pub fn max_violation(&self, u: &Vector) -> f64 {
        self.slack(u).iter().fold(0.0f64, |m, &s| m.max(-s))
    }

    /// The three cost terms at `u`, unscaled (Eq. 7-9).
    pub fn cost_terms(&self, u: &Vector) -> CostTerms {
        let t = &self.terms;
        let tracking = t.alpha * (&t.dq_des - &t.q_map * u).norm_squared();
        let f_pred = &t.f + &t.f_map * u;
        let n = f_pred.len() / 2;
        let force = (0..n).map(|i| t.beta[i] * v2(&f_pred, i).norm_squared()).sum();
        let normal: Vec<f64> = (0..n).map(|i| v2(&t.normals, i).dot(&v2(&f_pred, i))).collect();
        let mut balance = 0.0;
        for i in 0..n {
            for j in i + 1..n {
                balance += t.gamma * (normal[i] - normal[j]).powi(2);
            }
        }
        CostTerms { tracking, force, balance }
    }

    /// Predicted joint angles `q + Q u` from the state the QP was built at.
    pub fn predicted_q(&self, u: &Vector) -> Vector {
        &self.terms.q + &self.terms.q_map * u
    }

    /// Predicted contact forces `f + F u`.
    pub fn predicted_f(&self, u: &Vector) -> Vector {
        &self.terms.f + &self.terms.f_map * u
    }
}
