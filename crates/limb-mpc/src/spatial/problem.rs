//! The 3D QP's data at one state ([`Problem`]): the cost of Eq. 7-9, the
//! linear rows of Eq. 10 and 13 and the pool of the sampled Eq. 11 and 12
//! ([`Pool`]), over the effectors' displacements.
//!
//! With `Q = dq/dx_eq` and `F = df/dx_eq` of the contact points (Eq. 17,
//! 19) and `S` the map from effector displacements `u` (stacked `3E`) to
//! the points' (each point moves with its effector), the predicted angles
//! are `q + Q S u`, the points' forces `f + F S u` and pad `e`'s resultant
//! `f_e + F_e u`, the sum over its points.

use limb_model::spatial::DIM3;
use limb_model::{ModelError, SpatialModel};
use nalgebra::Vector3;

use super::directions::{sphere_directions, tangent_basis};
use super::effectors::SpatialEffectors;
use super::params::{SpatialFriction, SpatialQpParams, SpatialStepLimit};
use crate::error::MpcError;
use crate::qp::HESSIAN_SCALE;
use crate::{Matrix, Vector};

/// One pad's resultant force and its normal and tangent directions.
#[derive(Debug, Clone)]
pub(crate) struct Pad {
    /// The resultant force on the limb now, N.
    pub force: Vector3<f64>,
    /// `F_e^T` (`3E x 3`): the resultant's change per effector displacement.
    pub ft: Matrix,
    /// The limb surface's outward unit normal (the mean of the points').
    pub normal: Vector3<f64>,
    /// A basis of the tangent plane.
    pub tangents: (Vector3<f64>, Vector3<f64>),
    /// The compressive normal force `N_e = -n . f_e` now, N.
    pub normal_n: f64,
    /// `dN_e/du` (`3E`).
    pub normal_row: Vector,
    /// The friction coefficient of this pad's cone in this step: the
    /// controller's `mu`, widened where the pad leans beyond it now by the
    /// share of the excess a step may keep
    /// ([`SpatialQpParams::friction_recovery`]).
    pub mu: f64,
}

impl Pad {
    /// The resultant force after the displacement `u`, N.
    pub fn force_after(&self, u: &Vector) -> Vector3<f64> {
        self.force + self.ft.tr_mul(u)
    }

    /// The compressive normal force and the tangential force (in the
    /// tangent basis) of a resultant `f`.
    pub fn split(&self, f: &Vector3<f64>) -> (f64, [f64; 2]) {
        (-self.normal.dot(f), [self.tangents.0.dot(f), self.tangents.1.dot(f)])
    }
}

/// A row `g . u <= h` over the effectors' displacements.
pub(crate) type Row = (Vector, f64);

/// The QP of one step, over `u` (m).
#[derive(Debug, Clone)]
pub(crate) struct Problem {
    /// `P` of `1/2 u^T P u + c^T u`, scaled so its largest diagonal entry is
    /// [`HESSIAN_SCALE`] (the minimiser is unchanged).
    pub p: Matrix,
    /// `c`, with the same scale.
    pub c: Vector,
    /// That scale: the cost's factor.
    pub cost_scale: f64,
    /// `Q S` (`m x 3E`).
    pub dq_du: Matrix,
    /// `F S` (`3n x 3E`): the contact points' forces per displacement.
    pub df_du: Matrix,
    /// The contact points' forces now (`3n`), N.
    pub forces_n: Vector,
    /// Each effector's pad.
    pub pads: Vec<Pad>,
    /// The linear rows always posed: Eq. 10, 13 (each pad, and each point
    /// of a patch compressive), and the stability row when asked for.
    pub rows: Vec<Row>,
    /// The sampled Eq. 12 and 11, when chosen.
    pub pool: Pool,
}

/// The sampled forms' rows: every pad's facets, every effector's step
/// directions. They are many (26 directions per effector in the paper's
/// 3D setting) and few bind, so the active set poses those that bind or
/// are violated ([`Problem::pool_row`], [`Problem::most_violated`]).
#[derive(Debug, Clone)]
pub(crate) struct Pool {
    /// The friction facets' tangent directions (Eq. 12's `c_j`, in each
    /// pad's tangent basis); empty for the exact cone.
    pub facets: Vec<[f64; 2]>,
    /// The step directions (Eq. 11's `s_j`); empty for the exact ball.
    pub directions: Vec<Vector3<f64>>,
}

/// One row of the [`Pool`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum PoolRow {
    /// Pad `e`'s facet `j`.
    Facet(usize, usize),
    /// Effector `e`'s step direction `j`.
    Direction(usize, usize),
}

impl Problem {
    /// The QP at joint angles `q`, contact points' forces on the limb
    /// `forces_n` (`3n`, N) and their stiffness `stiffness` (`3n x 3n`,
    /// N/m), towards the joint change `dq_des` (rad).
    pub fn new(
        model: &SpatialModel,
        effectors: &SpatialEffectors,
        q: &Vector,
        stiffness: &Matrix,
        forces_n: &Vector,
        dq_des: &Vector,
        params: &SpatialQpParams,
    ) -> Result<Self, MpcError> {
        let (m, n) = (model.num_dofs(), model.num_contacts());
        params.validate(m)?;
        effectors.check_for(model)?;
        if dq_des.len() != m {
            return Err(
                ModelError::DimensionMismatch { what: "dq_des", expected: m, got: dq_des.len() }.into()
            );
        }
        for (what, v) in [("dq_des", dq_des), ("forces_n", forces_n)] {
            if !v.iter().all(|x| x.is_finite()) {
                return Err(MpcError::InvalidState { what, reason: "must be finite".into() });
            }
        }
        let lin = model.linearize(q, stiffness, forces_n)?;
        let normals = model.normals(q)?;
        let ne = effectors.num_effectors();
        let nu = DIM3 * ne;
        // Q S and F S: each effector's columns are the sum of its points'.
        let merge = |a: &Matrix| {
            let mut out = Matrix::zeros(a.nrows(), nu);
            for i in 0..n {
                let e = effectors.effector_of(i);
                let mut block = out.columns_mut(DIM3 * e, DIM3);
                block += a.columns(DIM3 * i, DIM3);
            }
            out
        };
        let (dq_du, df_du) = (merge(&lin.dq_dxeq), merge(&lin.df_dxeq));
        let pads: Vec<Pad> = (0..ne)
            .map(|e| {
                let mut force = Vector3::zeros();
                let mut f_rows = Matrix::zeros(DIM3, nu);
                let mut normal = Vector3::zeros();
                for i in effectors.contacts_of(e) {
                    force += forces_n.fixed_rows::<3>(DIM3 * i);
                    f_rows += df_du.rows(DIM3 * i, DIM3);
                    normal += normals[i];
                }
                let normal = normal.normalize();
                let ft = f_rows.transpose();
                let normal_row = -(&ft * normal);
                let tangents = tangent_basis(&normal);
                let normal_n = -normal.dot(&force);
                let lean = tangents.0.dot(&force).hypot(tangents.1.dot(&force)) / normal_n;
                Pad {
                    force,
                    ft,
                    normal,
                    tangents,
                    normal_n,
                    normal_row,
                    mu: if lean.is_finite() && normal_n > 0.0 && lean > params.mu {
                        params.mu + (1.0 - params.friction_recovery) * (lean - params.mu)
                    } else {
                        params.mu
                    },
                }
            })
            .collect();

        // Cost: alpha |dq_des - Q S u|^2 + beta sum_e |f_e + F_e u|^2
        //       + gamma sum_{e<j} (N_e - N_j)^2, as 1/2 u^T P u + c^T u.
        let mut p = dq_du.tr_mul(&dq_du) * (2.0 * params.alpha);
        let mut c = -dq_du.tr_mul(dq_des) * (2.0 * params.alpha);
        for (e, pad) in pads.iter().enumerate() {
            p += (&pad.ft * pad.ft.transpose()) * (2.0 * params.beta);
            c += (&pad.ft * pad.force) * (2.0 * params.beta);
            for other in &pads[e + 1..] {
                let d = &pad.normal_row - &other.normal_row;
                p += (&d * d.transpose()) * (2.0 * params.gamma);
                c += &d * (2.0 * params.gamma * (pad.normal_n - other.normal_n));
            }
        }
        let scale = HESSIAN_SCALE / p.diagonal().amax().max(f64::MIN_POSITIVE);
        p *= scale;
        c *= scale;

        let mut rows = Vec::new();
        for (j, l) in params.joint_limits_rad.iter().enumerate() {
            let row = dq_du.row(j).transpose();
            rows.push((row.clone(), l[1] - q[j]));
            rows.push((-row, q[j] - l[0]));
        }
        for pad in &pads {
            rows.push((-pad.normal_row.clone(), pad.normal_n - params.f_break_n));
            rows.push((pad.normal_row.clone(), params.f_discomfort_n - pad.normal_n));
        }
        // A patch's every point compressive: the pad's centre of pressure
        // stays on its face (a point pulling is the pad tipping off an edge).
        for e in 0..ne {
            if effectors.contacts_of(e).count() > 1 {
                for i in effectors.contacts_of(e) {
                    let row = df_du.rows(DIM3 * i, DIM3).tr_mul(&normals[i]);
                    rows.push((row, -normals[i].dot(&forces_n.fixed_rows::<3>(DIM3 * i))));
                }
            }
        }
        // Not in the paper: the predicted stability lambda + dlambda/du . u
        // at least the margin, or, where the state is already below it, at
        // least what it is now (a state the margin does not hold is steered
        // up, never made worse, and no step is refused for it).
        if let Some(margin) = params.min_stability_nm_per_rad {
            let (lambda, grad_q, grad_f) = model.stability_gradient(q, stiffness, forces_n)?;
            let grad = dq_du.tr_mul(&grad_q) + df_du.tr_mul(&grad_f);
            rows.push((-grad, lambda - margin.min(lambda)));
        }
        let pool = Pool {
            facets: match params.friction {
                SpatialFriction::Pyramid { facets } => (0..facets)
                    .map(|k| {
                        let a = 2.0 * std::f64::consts::PI * k as f64 / facets as f64;
                        [a.cos(), a.sin()]
                    })
                    .collect(),
                SpatialFriction::Exact => Vec::new(),
            },
            directions: match params.step {
                SpatialStepLimit::Sampled { directions } => sphere_directions(directions),
                SpatialStepLimit::Exact => Vec::new(),
            },
        };
        Ok(Self { p, c, cost_scale: scale, dq_du, df_du, forces_n: forces_n.clone(), pads, rows, pool })
    }

    /// How many effectors (`u` is `3E`).
    pub fn num_effectors(&self) -> usize {
        self.pads.len()
    }

    /// Pad `e`'s friction facet in the tangent direction `dir` (unit, in
    /// the pad's tangent basis): `dir . f_t <= mu N`, a supporting
    /// half-space of the cone `|f_t| <= mu N` (Eq. 12's `c_ij`), `mu` the
    /// pad's ([`Pad::mu`]).
    pub fn friction_row(&self, e: usize, dir: [f64; 2]) -> Row {
        let pad = &self.pads[e];
        let mu = pad.mu;
        let c = pad.tangents.0 * dir[0] + pad.tangents.1 * dir[1];
        (&pad.ft * c - &pad.normal_row * mu, mu * pad.normal_n - c.dot(&pad.force))
    }

    /// Effector `e`'s step in the direction `s` (unit): `s . u_e <= step`, a
    /// supporting half-space of the ball `|u_e| <= step` (Eq. 11's `s_j`).
    pub fn step_row(&self, e: usize, s: &Vector3<f64>, step_m: f64) -> Row {
        let mut row = Vector::zeros(DIM3 * self.num_effectors());
        row.fixed_rows_mut::<3>(DIM3 * e).copy_from(s);
        (row, step_m)
    }

    /// Every row of the pool, pads' facets first.
    pub fn pool_rows(&self) -> impl Iterator<Item = PoolRow> + '_ {
        let ne = self.num_effectors();
        let facets =
            (0..ne).flat_map(move |e| (0..self.pool.facets.len()).map(move |j| PoolRow::Facet(e, j)));
        let dirs =
            (0..ne).flat_map(move |e| (0..self.pool.directions.len()).map(move |j| PoolRow::Direction(e, j)));
        facets.chain(dirs)
    }

    /// A pool row as `g . u <= h`.
    pub fn pool_row(&self, row: PoolRow, params: &SpatialQpParams) -> Row {
        match row {
            PoolRow::Facet(e, j) => self.friction_row(e, self.pool.facets[j]),
            PoolRow::Direction(e, j) => self.step_row(e, &self.pool.directions[j], params.step_limit_m),
        }
    }

    /// Each pad's and each effector's most violated pool row at `u`, where
    /// the violation exceeds `tol` of the row's scale (`mu N` or the step):
    /// the rows a solve on part of the pool must add.
    pub fn most_violated(&self, u: &Vector, params: &SpatialQpParams, tol: f64) -> Vec<PoolRow> {
        let mut out = Vec::new();
        if !self.pool.facets.is_empty() {
            for (e, pad) in self.pads.iter().enumerate() {
                let (normal, t) = pad.split(&pad.force_after(u));
                let radius = pad.mu * normal;
                let worst =
                    self.pool.facets.iter().enumerate().map(|(j, c)| (j, c[0] * t[0] + c[1] * t[1] - radius));
                if let Some((j, v)) = worst.max_by(|a, b| a.1.total_cmp(&b.1))
                    && v > tol * (1.0 + radius.abs())
                {
                    out.push(PoolRow::Facet(e, j));
                }
            }
        }
        if !self.pool.directions.is_empty() {
            let step = params.step_limit_m;
            for e in 0..self.num_effectors() {
                let ue = u.fixed_rows::<3>(DIM3 * e);
                let worst = self.pool.directions.iter().enumerate().map(|(j, s)| (j, s.dot(&ue) - step));
                if let Some((j, v)) = worst.max_by(|a, b| a.1.total_cmp(&b.1))
                    && v > tol * step
                {
                    out.push(PoolRow::Direction(e, j));
                }
            }
        }
        out
    }

    /// The contact points' forces after `u` (`3n`), N.
    pub fn forces_after(&self, u: &Vector) -> Vector {
        &self.forces_n + &self.df_du * u
    }
}
