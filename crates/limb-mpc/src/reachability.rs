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

use nalgebra::SymmetricEigen;
use serde::{Deserialize, Serialize};

use limb_model::{LimbModel, Stiffness};

use crate::active_set;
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

/// The least-norm forces `f_p` with `J^T f_p = load` and an orthonormal basis
/// `Z` (columns) of the null space of `J^T`, by modified Gram-Schmidt with
/// reorthogonalisation on the columns of `J` and then the unit vectors (the
/// chain has a handful of links and contacts, so this is cheaper than an
/// SVD). `None` when no forces balance the load.
fn balancing_forces(jt: &Matrix, load: &Vector) -> Option<(Vector, Matrix)> {
    let (m, nd) = jt.shape();
    let scale = jt.amax().max(f64::MIN_POSITIVE);
    let mut basis: Vec<Vector> = Vec::with_capacity(nd);
    let orthogonalise = |v: &mut Vector, basis: &[Vector]| {
        for _ in 0..2 {
            for b in basis {
                let d = b.dot(v);
                v.axpy(-d, b, 1.0);
            }
        }
    };
    for j in 0..m {
        let mut v = jt.row(j).transpose();
        orthogonalise(&mut v, &basis);
        let norm = v.norm();
        if norm > 1e-9 * scale {
            basis.push(v / norm);
        }
    }
    let rank = basis.len();
    // f_p = Q1 c (the least-norm solution lies in the range of J):
    // (J^T Q1) c = load, in the least-squares sense, then checked.
    let fp = if rank == 0 {
        Vector::zeros(nd)
    } else {
        let q1 = Matrix::from_columns(&basis);
        let b = jt * &q1;
        let c = (b.transpose() * &b).cholesky()?.solve(&(b.transpose() * load));
        &q1 * c
    };
    if !fp.iter().all(|v| v.is_finite()) || (jt * &fp - load).norm() > 1e-8 * (1.0 + load.norm()) {
        return None;
    }
    for i in 0..nd {
        if basis.len() == nd {
            break;
        }
        let mut v = Vector::zeros(nd);
        v[i] = 1.0;
        orthogonalise(&mut v, &basis);
        let norm = v.norm();
        if norm > 1e-6 {
            basis.push(v / norm);
        }
    }
    let z = if basis.len() > rank { Matrix::from_columns(&basis[rank..]) } else { Matrix::zeros(nd, 0) };
    Some((fp, z))
}

/// The least-norm `w` with `a_k^T w <= b_k` for every row and its active
/// rows, or `None` when the rows leave no point (to the active set's
/// feasibility tolerance). `warm`: rows guessed active (the previous
/// solution's, when rows have been added since); without a guess, the row
/// the origin violates most (by distance).
fn least_norm(r: usize, rows: &[(Vector, f64)], warm: &[usize]) -> Option<(Vector, Vec<usize>)> {
    let origin_ok = |(_, b): &(Vector, f64)| *b >= -active_set::FEAS_TOL * (1.0 + b.abs());
    if rows.iter().all(origin_ok) {
        return Some((Vector::zeros(r), Vec::new()));
    }
    if r == 0 {
        return None;
    }
    if r <= 2 {
        return least_norm_planar(rows);
    }
    let g = Matrix::from_fn(rows.len(), r, |i, j| rows[i].0[j]);
    let h = Vector::from_iterator(rows.len(), rows.iter().map(|(_, b)| *b));
    let p = Matrix::identity(r, r);
    let c = Vector::zeros(r);
    let worst = rows
        .iter()
        .enumerate()
        .map(|(k, (a, b))| (k, -b / a.norm().max(f64::MIN_POSITIVE)))
        .max_by(|x, y| x.1.total_cmp(&y.1))
        .map(|(k, _)| k);
    let guess: Vec<usize> = if warm.is_empty() { worst.into_iter().collect() } else { warm.to_vec() };
    match active_set::solve_or_why(active_set::Qp { p: &p, c: &c, g: &g, h: &h }, &guess, MAX_ITER) {
        Ok(s) => Some((s.x, s.active)),
        Err(active_set::Failure::Infeasible) => None,
        // The method could not certify the least-norm point (degenerate
        // vertices): any feasible point from its phase 1 will do.
        Err(_) => {
            let (x, _) = active_set::phase_one(&g, &h, MAX_ITER)?;
            active_set::is_feasible(&g, &h, &x).then_some((x, Vec::new()))
        }
    }
}

/// [`least_norm`] for `w` of one or two dimensions (a leg or an arm held at
/// two points), by enumeration: the least-norm point of a polygon is the
/// origin, the projection of the origin onto one row's line, or a vertex of
/// two rows, whichever satisfies the KKT conditions (multipliers
/// non-negative, every row held); the point is unique, so the first found is
/// it. Without allocation, which for the leg makes it several times faster
/// than the general active-set method. The active rows are returned for a
/// warm start.
fn least_norm_planar(rows: &[(Vector, f64)]) -> Option<(Vector, Vec<usize>)> {
    let r = rows.first()?.0.len();
    let a = |k: usize| -> [f64; 2] {
        let v = &rows[k].0;
        [v[0], if r == 2 { v[1] } else { 0.0 }]
    };
    let holds = |w: [f64; 2]| {
        rows.iter().all(|(v, b)| {
            let lhs = v[0] * w[0] + if r == 2 { v[1] * w[1] } else { 0.0 };
            lhs - b <= active_set::FEAS_TOL * (1.0 + b.abs())
        })
    };
    let out = |w: [f64; 2], act: Vec<usize>| Some((Vector::from_fn(r, |i, _| w[i]), act));
    // One active row k: w = (b_k / |a_k|^2) a_k, whose multiplier
    // -b_k / |a_k|^2 is positive only if b_k < 0 (the origin violates it).
    for (k, (_, b)) in rows.iter().enumerate() {
        let ak = a(k);
        let nn = ak[0] * ak[0] + ak[1] * ak[1];
        if *b < 0.0 && nn > 0.0 {
            let w = [ak[0] * b / nn, ak[1] * b / nn];
            if holds(w) {
                return out(w, vec![k]);
            }
        }
    }
    if r == 2 {
        for i in 0..rows.len() {
            for j in (i + 1)..rows.len() {
                let (ai, aj) = (a(i), a(j));
                let det = ai[0] * aj[1] - ai[1] * aj[0];
                let scale = (ai[0].hypot(ai[1])) * (aj[0].hypot(aj[1]));
                if det.abs() <= 1e-12 * scale {
                    continue;
                }
                let (bi, bj) = (rows[i].1, rows[j].1);
                // The vertex a_i^T w = b_i, a_j^T w = b_j ...
                let w = [(bi * aj[1] - bj * ai[1]) / det, (ai[0] * bj - aj[0] * bi) / det];
                // ... and its multipliers, from -w = l_i a_i + l_j a_j.
                let li = (-w[0] * aj[1] + w[1] * aj[0]) / det;
                let lj = (-ai[0] * w[1] + ai[1] * w[0]) / det;
                if li >= 0.0 && lj >= 0.0 && holds(w) {
                    return out(w, vec![i, j]);
                }
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

    use super::*;

    /// A small deterministic generator (no test dependency needed).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        }
    }

    /// The enumeration for one and two dimensions agrees with the general
    /// active-set method (a second solver) on random polygons, feasible and
    /// not, and its point satisfies the KKT conditions.
    #[test]
    fn planar_least_norm_agrees_with_the_active_set() {
        let mut rng = Lcg(7);
        let (mut found, mut empty, mut far) = (0, 0, 0);
        for case in 0..3000 {
            let r = 1 + case % 2;
            let rows: Vec<(Vector, f64)> = (0..2 + case % 9)
                .map(|_| (Vector::from_fn(r, |_, _| rng.next()), 2.0 * rng.next()))
                .collect();
            let planar = least_norm_planar(&rows);
            let g = Matrix::from_fn(rows.len(), r, |i, j| rows[i].0[j]);
            let h = Vector::from_iterator(rows.len(), rows.iter().map(|(_, b)| *b));
            let general = active_set::solve_or_why(
                active_set::Qp { p: &Matrix::identity(r, r), c: &Vector::zeros(r), g: &g, h: &h },
                &[],
                MAX_ITER,
            );
            match (&planar, &general) {
                (Some((w, _)), Ok(s)) => {
                    assert!((w - &s.x).amax() < 1e-7, "case {case}: {w} against {}", s.x);
                    found += 1;
                }
                // Far from the origin the general method's phase 1 gives up
                // (its regularisation, `active_set::PHASE_ONE_REGULARISATION`);
                // a point that holds every row proves the polygon non-empty.
                (Some((w, _)), Err(active_set::Failure::Infeasible)) => {
                    assert!(active_set::is_feasible(&g, &h, w) && w.norm() > 10.0, "case {case}: {w}");
                    far += 1;
                }
                (None, Err(active_set::Failure::Infeasible)) => empty += 1,
                // The origin is handled before the enumeration.
                (None, Ok(s)) if s.x.amax() == 0.0 => {}
                _ => panic!("case {case}: planar {planar:?}, active set {general:?}"),
            }
        }
        assert!(found > 300 && empty > 300 && far < found / 10, "found {found}, empty {empty}, far {far}");
    }
}
