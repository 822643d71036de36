//! [`Reachability`]: can a pose be held statically, inside the controller's
//! constraints?
//!
//! At a pose `q` the contact forces that hold the limb still satisfy
//! `J(q)^T f = g(q) + h(q)` (Eq. 5-6 at rest). Those forces form an affine
//! family `f = f_p + Z w` (`f_p` the least-norm solution, `Z` an orthonormal
//! basis of the null space of `J^T`). The controller also requires, for each
//! contact, `f_break <= N_i <= f_max,i` (Eq. 13, with the supervisor's
//! per-contact limits) and `|T_i| <= (1 - reserve) mu N_i` (Eq. 12): a
//! polygon (polytope) in `w`. With a stability margin, the exact Eq. 16
//! matrix `A(q, f)` must have `lambda_min(A) >= margin`; `A` is affine in `f`,
//! so `lambda_min` is concave in `w` and for any unit `v`,
//! `lambda_min(A(f)) <= v^T A(f) v`, a linear function of `w`: every such
//! `v` gives a valid cut `v^T A(f) v >= margin` (the argument of the proof
//! that Goal 1 at K = 500 N/m cannot be held, docs/controller.md).
//!
//! [`Reachability::check`] decides, in order: the joint limits; whether
//! any forces balance the load (`NoSupport`); the normal bounds alone; the
//! friction cones with them; then the stability margin by Kelley's cutting
//! planes: the least-norm `w` inside the polytope and the cuts so far is
//! found by the active-set method; if `A` there meets the margin the pose is
//! holdable (a certificate: those forces), otherwise the cut of `A`'s weakest
//! mode there is added. An empty polytope is a certificate of the opposite.
//! After [`MAX_CUTS`] cuts without a decision the pose counts as not
//! holdable (conservative).

mod polytope;

use nalgebra::SymmetricEigen;
use polytope::{balancing_forces, least_norm};
use serde::{Deserialize, Serialize};

use limb_model::{LimbModel, Stiffness};

use crate::error::{MpcError, check_vec};
use crate::params::MpcParams;
use crate::{Matrix, Vector};

/// Why a pose cannot be held.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UnreachableReason {
    /// Outside a joint limit of the controller (Eq. 10).
    JointLimit {
        /// The limit's name.
        limit: String,
    },
    /// No contact forces at all balance gravity and the passive moments
    /// (fewer contact directions than links, or a singular pose).
    NoSupport,
    /// Every balancing set of forces pulls on the limb or presses harder
    /// than a contact's limit (Eq. 13).
    NormalBounds,
    /// Every balancing set of forces within the normal bounds leaves a
    /// friction cone (Eq. 12, with the controller's reserve).
    FrictionCone,
    /// Every admissible set of forces leaves the pose less stable than the
    /// controller's margin (`MpcParams::min_stability_nm_per_rad`).
    Stability {
        /// The stability at the last forces tried, N m/rad.
        best_tried_nm_per_rad: f64,
    },
}

/// A pose that cannot be held, on a task's path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Unreachable {
    /// The first pose found that cannot be held, rad.
    pub pose_rad: Vec<f64>,
    /// Why.
    pub reason: UnreachableReason,
    /// The last pose of the path before it that can be held, rad (`None` if
    /// not even the first one can).
    pub last_reachable_rad: Option<Vec<f64>>,
    /// Index of the task phase whose path it is on.
    pub phase: usize,
}

/// Forces that hold a pose.
#[derive(Debug, Clone, PartialEq)]
pub struct Holding {
    /// The least-norm admissible contact forces on the limb, stacked, N.
    pub forces_n: Vector,
    /// Their stability, N m/rad (when a margin is required).
    pub stability_nm_per_rad: Option<f64>,
    /// Cutting planes used.
    pub cuts: usize,
}

/// Largest number of stability cuts before a pose counts as not holdable.
/// Each cut removes the least-norm point of the current outer polygon; for
/// the leg the decision takes 1-4 cuts (`tests/reachability.rs`), so 24 is a
/// bound for safety, not a tuned value.
pub const MAX_CUTS: usize = 24;

/// Kelley's cuts approach the boundary of the stable set from outside, so a
/// pose whose best stability is exactly the margin is decided only in the
/// limit; a point within this of the margin counts as meeting it, N m/rad
/// (a thousandth of the leg's weakest mode at rest, ~10 N m/rad).
pub const STABILITY_TOL_NM_PER_RAD: f64 = 1e-2;

/// Active-set iterations per solve (the polygon has `4 n` rows plus the cuts).
const MAX_ITER: u32 = 60;

/// The static-holdability test of the controller's model and constraints.
#[derive(Debug, Clone)]
pub struct Reachability {
    model: LimbModel,
    stiffness: Stiffness,
    mu: f64,
    f_break_n: f64,
    f_max_n: Vec<f64>,
    margin: Option<f64>,
    joint_limits: Vec<crate::JointLimit>,
}

impl Reachability {
    /// For the controller's `model`, effector `stiffness` and parameters
    /// `mpc`, with the per-contact normal-force limits `max_normal_n` (each
    /// capped at `f_discomfort_n`; empty: `f_discomfort_n`).
    pub fn new(
        model: LimbModel,
        stiffness: Stiffness,
        mpc: &MpcParams,
        max_normal_n: &[f64],
    ) -> Result<Self, MpcError> {
        mpc.validate_for(model.num_links(), model.num_contacts())?;
        model.check_stiffness(&stiffness)?;
        let n = model.num_contacts();
        if !max_normal_n.is_empty() && max_normal_n.len() != n {
            return Err(MpcError::InvalidParameter {
                field: "max_normal_n".into(),
                reason: format!("needs one limit per contact ({n}), got {}", max_normal_n.len()),
            });
        }
        let f_max_n = (0..n)
            .map(|i| max_normal_n.get(i).copied().unwrap_or(f64::INFINITY).min(mpc.f_discomfort_n))
            .collect();
        Ok(Self {
            model,
            stiffness,
            mu: (1.0 - mpc.friction_reserve) * mpc.mu,
            f_break_n: mpc.f_break_n,
            f_max_n,
            margin: mpc.min_stability_nm_per_rad,
            joint_limits: mpc.joint_limits.clone(),
        })
    }

    /// The same test with its own friction reserve (in [0, 1)) and stability
    /// margin (N m/rad, `None`: no stability requirement) instead of the
    /// controller's. The controller's reserve and margin are margins on its
    /// *first-order predictions*; whether a pose can be held at all is
    /// asked of the pose itself: the supervisor uses no reserve and a margin
    /// of 0 ([`crate::SafetyParams::reachability_friction_reserve`]).
    pub fn with_margins(
        mut self,
        mu: f64,
        friction_reserve: f64,
        min_stability_nm_per_rad: Option<f64>,
    ) -> Result<Self, MpcError> {
        limb_model::check::fraction("friction_reserve", friction_reserve)?;
        if min_stability_nm_per_rad.is_some_and(|v| !v.is_finite()) || !(mu.is_finite() && mu >= 0.0) {
            return Err(MpcError::InvalidParameter {
                field: "min_stability_nm_per_rad".into(),
                reason: "must be finite (and mu finite, non-negative)".into(),
            });
        }
        self.mu = (1.0 - friction_reserve) * mu;
        self.margin = min_stability_nm_per_rad;
        Ok(self)
    }

    /// The test the supervisor applies before a task
    /// ([`crate::Supervisor::reachability`]): the controller's constraints,
    /// the supervisor's per-contact normal-force limits
    /// ([`crate::SafetyParams::normal_force_limits_n`]) and its margins
    /// (no friction reserve, stability margin 0 by default), for any model:
    /// the controller's, or (in a simulator) the true body's.
    pub fn for_supervisor(
        model: LimbModel,
        stiffness: Stiffness,
        mpc: &MpcParams,
        safety: &crate::SafetyParams,
    ) -> Result<Self, MpcError> {
        safety.validate_for(model.num_contacts())?;
        let limits = safety.normal_force_limits_n(model.num_contacts(), mpc.f_discomfort_n);
        Self::new(model, stiffness, mpc, &limits)?.with_margins(
            mpc.mu,
            safety.reachability_friction_reserve,
            safety.reachability_min_stability_nm_per_rad,
        )
    }

    /// [`Reachability::check_path`] as the [`Unreachable`] of task phase
    /// `phase`: `Ok(None)` if every pose from `from` to `to` can be held.
    pub fn first_unreachable(
        &self,
        phase: usize,
        from: &Vector,
        to: &Vector,
        q_step_rad: f64,
    ) -> Result<Option<Unreachable>, MpcError> {
        Ok(self.check_path(from, to, q_step_rad)?.map(|(pose, reason, last)| Unreachable {
            pose_rad: pose.iter().copied().collect(),
            reason,
            last_reachable_rad: last.map(|v| v.iter().copied().collect()),
            phase,
        }))
    }

    /// Can the limb be held at `q`? `Ok(Ok(holding))` with forces that do it,
    /// `Ok(Err(reason))` when none do; `Err` only for a malformed `q`.
    pub fn check(&self, q: &Vector) -> Result<Result<Holding, UnreachableReason>, MpcError> {
        check_vec("q", q, self.model.num_links())?;
        let qs: Vec<f64> = q.iter().copied().collect();
        for lim in &self.joint_limits {
            let v = lim.value(&qs);
            if v < lim.min_rad || v > lim.max_rad {
                return Ok(Err(UnreachableReason::JointLimit { limit: lim.name.clone() }));
            }
        }
        let n = self.model.num_contacts();
        let load = self.model.static_load(q)?;
        let jt = self.model.contact_jacobian(q)?.transpose();
        // Least-norm balancing forces and the null space of J^T.
        let Some((fp, z)) = balancing_forces(&jt, &load) else {
            return Ok(Err(UnreachableReason::NoSupport));
        };
        let r = z.ncols();

        // The polygon's rows in w: normal bounds, then friction.
        let frames = self.model.contact_frames(q)?;
        let mut rows: Vec<(Vector, f64)> = Vec::with_capacity(4 * n);
        let mut friction: Vec<(Vector, f64)> = Vec::with_capacity(2 * n);
        for i in 0..n {
            let (ni, ti) = (frames.normal(i), frames.tangent(i));
            let fpi = limb_model::points::point(&fp, i);
            let zi = z.rows(2 * i, 2);
            // N = N0 + aN w (compressive), T = T0 + aT w.
            let n0 = -ni.dot(&fpi);
            let an: Vector = -(zi.transpose() * ni);
            let t0 = ti.dot(&fpi);
            let at: Vector = zi.transpose() * ti;
            rows.push((-&an, n0 - self.f_break_n));
            rows.push((an.clone(), self.f_max_n[i] - n0));
            friction.push((&at - self.mu * &an, self.mu * n0 - t0));
            friction.push((-&at - self.mu * &an, self.mu * n0 + t0));
        }
        let point = |rows: &[(Vector, f64)], warm: &[usize]| least_norm(r, rows, warm);
        let normal_rows = rows.len();
        rows.extend(friction);
        let Some((mut w, mut active)) = point(&rows, &[]) else {
            // Which constraints leave no point: the normal bounds alone, or
            // only with the cones.
            return Ok(Err(if point(&rows[..normal_rows], &[]).is_none() {
                UnreachableReason::NormalBounds
            } else {
                UnreachableReason::FrictionCone
            }));
        };
        let Some(margin) = self.margin else {
            return Ok(Ok(Holding { forces_n: &fp + &z * &w, stability_nm_per_rad: None, cuts: 0 }));
        };
        // A(f) = A0 - D(f), D linear in f: D(fp + Z w) = D(fp) + sum_k w_k D(Z_k).
        let m = self.model.num_links();
        let jac = jt.transpose();
        let pj = self.model.passive_jacobian(q)?;
        let a0 = self.model.gravity_jacobian(q)?
            + 0.5 * (&pj + pj.transpose())
            + jac.transpose() * self.stiffness.matrix() * &jac;
        let a_p = &a0 - self.model.jacobian_transpose_derivative(q, &fp)?;
        let d_k: Vec<Matrix> = (0..r)
            .map(|k| self.model.jacobian_transpose_derivative(q, &z.column(k).into_owned()))
            .collect::<Result<_, _>>()?;
        let a_of = |w: &Vector| {
            let mut a = a_p.clone();
            for (k, dk) in d_k.iter().enumerate() {
                a -= dk * w[k];
            }
            a
        };
        // Cut for a unit v: sum_k (v^T D_k v) w_k <= v^T A_p v - margin.
        let cut = |v: &Vector| {
            let g = Vector::from_fn(r, |k, _| (v.transpose() * &d_k[k] * v)[(0, 0)]);
            (g, (v.transpose() * &a_p * v)[(0, 0)] - margin)
        };
        let mut lambda = f64::NEG_INFINITY;
        for cuts in 0..=MAX_CUTS {
            // The first test is at the least-norm forces inside the cones;
            // after it, the point of the polygon and the cuts so far.
            if cuts > 0 {
                // Warm: the last active rows and the new cut.
                active.push(rows.len() - 1);
                match point(&rows, &active) {
                    Some((x, act)) => (w, active) = (x, act),
                    None => {
                        return Ok(Err(UnreachableReason::Stability { best_tried_nm_per_rad: lambda }));
                    }
                }
            }
            let a = a_of(&w);
            let e = SymmetricEigen::new(a);
            let (k, &l) = e
                .eigenvalues
                .iter()
                .enumerate()
                .min_by(|a, b| a.1.total_cmp(b.1))
                .ok_or(MpcError::InvalidState { what: "q", reason: "empty limb".into() })?;
            lambda = l;
            if l >= margin - STABILITY_TOL_NM_PER_RAD {
                return Ok(Ok(Holding { forces_n: &fp + &z * &w, stability_nm_per_rad: Some(l), cuts }));
            }
            if cuts == 0 {
                // `lambda_min(A) <= A_jj`: the diagonal's cuts as well.
                for j in 0..m {
                    let mut e = Vector::zeros(m);
                    e[j] = 1.0;
                    rows.push(cut(&e));
                }
            }
            rows.push(cut(&e.eigenvectors.column(k).into_owned()));
        }
        Ok(Err(UnreachableReason::Stability { best_tried_nm_per_rad: lambda }))
    }

    /// Check the straight joint-space path from `from` to `to`, sampled every
    /// `q_step_rad` (the follower's waypoints, [`crate::Trajectory`]) and at
    /// `to`. `Ok(None)` if every pose can be held, else the first one that
    /// cannot, its reason and the last one before it that can.
    pub fn check_path(
        &self,
        from: &Vector,
        to: &Vector,
        q_step_rad: f64,
    ) -> Result<Option<(Vector, UnreachableReason, Option<Vector>)>, MpcError> {
        let traj = crate::Trajectory::new(from, to, q_step_rad)?;
        let mut last = None;
        for wp in traj.waypoints() {
            if let Err(reason) = self.check(wp)? {
                return Ok(Some((wp.clone(), reason, last)));
            }
            last = Some(wp.clone());
        }
        Ok(None)
    }
}
