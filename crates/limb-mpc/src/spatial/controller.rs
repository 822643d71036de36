//! The 3D controller's step ([`SpatialController`]): the QP of
//! `spatial::problem` solved by the warm-started active set, Clarabel
//! behind it.
//!
//! The sampled forms of Eq. 11 and 12 are linear rows, which the active
//! set ([`crate::active_set`]) solves and certifies by the KKT conditions,
//! as the planar controller's QP. They are many (26 step directions per
//! effector and 8 facets per pad in the paper's 3D setting) and few bind:
//! the QP poses the rows that bound the previous step's minimiser, and
//! after each solve adds each pad's and each effector's most violated row,
//! until none is violated. A minimiser of part of the rows that satisfies
//! them all is the minimiser of the whole QP (the rows not posed hold with
//! zero multipliers, so the KKT conditions hold for the whole). The exact forms are second-order cones,
//! each a convex constraint `g_j(u) <= 0`: pad `e`'s friction `|f_t,e(u)| -
//! mu N_e(u)` and effector `e`'s step `|u_e| - step`. For them the active
//! set runs sequential quadratic programming: at the point `u` it solves
//! the QP in `du` with every cone linearised (`g_j(u) + grad g_j . du <=
//! 0`, the half-space that supports the cone where `u` points: a valid
//! cut whatever `u` is) and the cones' curvature in the Hessian (`P + sum
//! z_j hess g_j`, `z_j` the multipliers of the previous solve), moves to
//! `u + du`, and ends when `du` vanishes with `u` inside every cone to
//! [`CONE_TOL`]: there the sub-QP's certified KKT conditions are the conic
//! QP's own, so `u` is its minimiser (the problem is convex). Each step
//! starts from the previous step's point, active set and multipliers, and
//! converges in a few sub-QPs (Newton's rate near the solution); cuts
//! alone, without the curvature, zigzag between the facets they add and
//! converge linearly. When the active set finds no certified answer, or
//! the iterations run out ([`MAX_SQP_ITERATIONS`]), Clarabel solves the
//! conic QP (`spatial::conic`); a failed solve commands no step, and a
//! solved one is clipped to the step limit's norm whatever the solver
//! returned.

use limb_model::SpatialModel;
use limb_model::spatial::DIM3;
use nalgebra::Vector3;

use super::SpatialStep;
use super::effectors::SpatialEffectors;
use super::params::{SpatialFriction, SpatialQpParams, SpatialStepLimit};
use super::problem::{PoolRow, Problem};
use crate::active_set;
use crate::controller::{ACTIVE_SET_MAX_CORRECTIONS, QpSolverUsed};
use crate::error::MpcError;
use crate::solver::QpStatus;
use crate::{Matrix, Vector};

/// A cone's tolerance: `u` is inside a cone when its excess is at most
/// `CONE_TOL` of the cone's radius, `|f_t| - mu N <= CONE_TOL (1 + mu N)` in
/// newtons and `|u_e| - step <= CONE_TOL step`. The tangential force is
/// then within a millionth of the true cone (the paper's 8-facet pyramid
/// allows 8%); the step is clipped to the exact norm afterwards.
pub const CONE_TOL: f64 = 1e-6;

/// Most sub-QPs of one step before Clarabel takes over. From the previous
/// step's point a step takes three on the tests' closed loops (one to
/// move, one to converge, one to find the move zero), up to seven.
pub const MAX_SQP_ITERATIONS: u32 = 20;

/// A sub-QP's step counts as zero below this (in `u / step`, so a
/// nanometre on a centimetre's step).
const STEP_TOL: f64 = 1e-7;

/// A sampled form's row is violated when it exceeds its bound by more than
/// this part of its scale (`mu N` or the step), the active set's own
/// feasibility tolerance ([`active_set::FEAS_TOL`]).
const POOL_TOL: f64 = active_set::FEAS_TOL;

/// How [`SpatialController::step`] solves the QP.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SpatialMethod {
    /// The warm-started active set (sequential QPs for the exact cones),
    /// Clarabel when it finds no certified answer.
    #[default]
    WarmActiveSet,
    /// Clarabel every step.
    Clarabel,
}

/// One exact cone, `g(u) <= 0`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Cone {
    /// Pad `e`'s friction cone.
    Friction(usize),
    /// Effector `e`'s step ball.
    Step(usize),
}

/// A cone at a point: its value, gradient and Hessian (in `u`).
struct Linearised {
    value: f64,
    grad: Vector,
    hess: Option<Matrix>,
}

/// The 3D controller: a [`SpatialModel`], its effectors, their stiffness
/// and the QP's parameters, with the previous step's point, active set and
/// multipliers.
#[derive(Debug, Clone)]
pub struct SpatialController {
    model: SpatialModel,
    effectors: SpatialEffectors,
    stiffness: Matrix,
    params: SpatialQpParams,
    method: SpatialMethod,
    /// The previous step's minimiser, m (empty: none).
    last_u: Vector,
    /// Its active rows (the linear rows, then one per exact cone).
    warm: Vec<usize>,
    /// Its multipliers of the exact cones' rows.
    cone_z: Vec<f64>,
    /// The sampled forms' rows that bound it.
    posed: Vec<PoolRow>,
}

impl SpatialController {
    /// A controller of `model` whose contact points are held by
    /// `effectors`, the points' stiffness `stiffness` (`3n x 3n`, N/m;
    /// [`SpatialEffectors::shared_stiffness`]).
    pub fn new(
        model: SpatialModel,
        effectors: SpatialEffectors,
        stiffness: Matrix,
        params: SpatialQpParams,
        method: SpatialMethod,
    ) -> Result<Self, MpcError> {
        params.validate(model.num_dofs())?;
        let nd = DIM3 * model.num_contacts();
        effectors.check_for(&model)?;
        if stiffness.shape() != (nd, nd) || !stiffness.iter().all(|v| v.is_finite()) {
            return Err(MpcError::InvalidParameter {
                field: "stiffness".into(),
                reason: format!("needs a finite {nd} x {nd} matrix, got {:?}", stiffness.shape()),
            });
        }
        Ok(Self {
            model,
            effectors,
            stiffness,
            params,
            method,
            last_u: Vector::zeros(0),
            warm: Vec::new(),
            cone_z: Vec::new(),
            posed: Vec::new(),
        })
    }

    /// The QP's parameters.
    pub fn params(&self) -> &SpatialQpParams {
        &self.params
    }

    /// Its model of the limb.
    pub fn model(&self) -> &SpatialModel {
        &self.model
    }

    /// Which contact points each effector holds.
    pub fn effectors(&self) -> &SpatialEffectors {
        &self.effectors
    }

    /// The points' stiffness (`3n x 3n`, N/m).
    pub fn stiffness(&self) -> &Matrix {
        &self.stiffness
    }

    /// How many effectors it commands.
    pub fn num_effectors(&self) -> usize {
        self.effectors.num_effectors()
    }

    /// Forget the previous step (its point, active set and multipliers).
    pub fn reset(&mut self) {
        self.last_u = Vector::zeros(0);
        self.warm.clear();
        self.cone_z.clear();
        self.posed.clear();
    }

    /// One step at joint angles `q` with the contact points' forces on the
    /// limb `forces_n` (`3n`, N), towards the joint change `dq_des` (rad).
    pub fn step(&mut self, q: &Vector, forces_n: &Vector, dq_des: &Vector) -> Result<SpatialStep, MpcError> {
        let problem =
            Problem::new(&self.model, &self.effectors, q, &self.stiffness, forces_n, dq_des, &self.params)?;
        let certified = match self.method {
            SpatialMethod::WarmActiveSet => self.active_set(&problem),
            SpatialMethod::Clarabel => None,
        };
        Ok(match certified {
            Some((u, qps)) => super::finish(
                &problem,
                u,
                QpStatus::Solved,
                QpSolverUsed::ActiveSet,
                qps,
                false,
                &self.params,
            ),
            None => {
                self.reset();
                super::solve_conic(&problem, &self.params)
            }
        })
    }

    /// One step as [`Self::step`], built around the state the limb settles
    /// to under the present equilibrium positions rather than the measured
    /// one (the planar `MpcParams::predict_settling`): damped effectors lag
    /// their commanded equilibrium (`D / K = 0.6 s` at the nominal setting,
    /// longer than the 0.33 s control period), so part of the last command
    /// has not taken effect at a tick, and a controller blind to it commands
    /// it again and overshoots. `pending_m` is each effector's displacement
    /// still to come (stacked `3E`, m): `x_eq - x - K^-1 F`, its equilibrium
    /// less its pad's position less its pad's resultant force on the limb
    /// over the stiffness (zero in static equilibrium, Eq. 3). Each of an
    /// effector's points moves with it, and through the linear model (Eq.
    /// 17, 19) `q' = q + Q S p`, `f' = f + F S p`; the step is the QP's at
    /// `(q', f')` towards `dq_des - (q' - q)`, its `dq_pred` counted from
    /// the measured `q`.
    pub fn step_settling(
        &mut self,
        q: &Vector,
        forces_n: &Vector,
        pending_m: &Vector,
        dq_des: &Vector,
    ) -> Result<SpatialStep, MpcError> {
        let (n, ne) = (self.model.num_contacts(), self.effectors.num_effectors());
        if pending_m.len() != DIM3 * ne || !pending_m.iter().all(|v| v.is_finite()) {
            return Err(MpcError::InvalidState {
                what: "pending_m",
                reason: format!("needs {} finite displacements, got {} values", DIM3 * ne, pending_m.len()),
            });
        }
        let lin = self.model.linearize(q, &self.stiffness, forces_n)?;
        let mut points = Vector::zeros(DIM3 * n);
        for i in 0..n {
            let e = self.effectors.effector_of(i);
            points.fixed_rows_mut::<3>(DIM3 * i).copy_from(&pending_m.fixed_rows::<3>(DIM3 * e));
        }
        let settle_q = &lin.dq_dxeq * &points;
        let (q_settled, f_settled) = (q + &settle_q, forces_n + &lin.df_dxeq * &points);
        let mut step = self.step(&q_settled, &f_settled, &(dq_des - &settle_q))?;
        step.dq_pred += settle_q;
        Ok(step)
    }

    /// The exact cones, in the order of their rows.
    fn cones(&self, effectors: usize) -> Vec<Cone> {
        let mut cones = Vec::new();
        if self.params.friction == SpatialFriction::Exact {
            cones.extend((0..effectors).map(Cone::Friction));
        }
        if self.params.step == SpatialStepLimit::Exact {
            cones.extend((0..effectors).map(Cone::Step));
        }
        cones
    }

    /// Cone `cone` at `u`. A cone at its apex (no tangential force, no
    /// step) is linear there: its gradient's smooth part is dropped and it
    /// has no curvature.
    fn linearise(&self, problem: &Problem, cone: Cone, u: &Vector) -> Linearised {
        let nu = u.len();
        match cone {
            Cone::Friction(e) => {
                let pad = &problem.pads[e];
                let (normal, [a, b]) = pad.split(&pad.force_after(u));
                let t = a.hypot(b);
                let mu = pad.mu;
                let mut grad = -&pad.normal_row * mu;
                let mut hess = None;
                if t > 1e-12 * (1.0 + normal.abs()) {
                    let (t1, t2) = pad.tangents;
                    grad += &pad.ft * (t1 * (a / t) + t2 * (b / t));
                    // |T u + t0|'s Hessian: T^T (I - d d^T) T / t, and in
                    // the plane I - d d^T is the square of the direction
                    // normal to d.
                    let w = &pad.ft * (t1 * (-b / t) + t2 * (a / t));
                    hess = Some(&w * w.transpose() / t);
                }
                Linearised { value: t - mu * normal, grad, hess }
            }
            Cone::Step(e) => {
                let ue: Vector3<f64> = u.fixed_rows::<3>(DIM3 * e).into_owned();
                let r = ue.norm();
                let mut grad = Vector::zeros(nu);
                let mut hess = None;
                if r > 1e-12 * self.params.step_limit_m {
                    let d = ue / r;
                    grad.fixed_rows_mut::<3>(DIM3 * e).copy_from(&d);
                    let mut h = Matrix::zeros(nu, nu);
                    h.fixed_view_mut::<3, 3>(DIM3 * e, DIM3 * e)
                        .copy_from(&((nalgebra::Matrix3::identity() - d * d.transpose()) / r));
                    hess = Some(h);
                }
                Linearised { value: r - self.params.step_limit_m, grad, hess }
            }
        }
    }

    /// Whether `u` is inside cone `cone` to [`CONE_TOL`].
    fn inside(&self, problem: &Problem, cone: Cone, value: f64) -> bool {
        match cone {
            Cone::Friction(e) => {
                let radius = problem.pads[e].mu * problem.pads[e].normal_n.abs();
                value <= CONE_TOL * (1.0 + radius)
            }
            Cone::Step(_) => value <= CONE_TOL * self.params.step_limit_m,
        }
    }

    /// The active set (sequential QPs for the exact cones, the sampled
    /// forms' rows posed as they bind): the certified minimiser and how many
    /// QPs it solved, or `None` for Clarabel to solve.
    fn active_set(&mut self, problem: &Problem) -> Option<(Vector, u32)> {
        let s = self.params.step_limit_m;
        let nu = problem.c.len();
        let cones = self.cones(problem.num_effectors());
        let (fixed, nc) = (problem.rows.len(), cones.len());
        // In v = u / s (|v_e| <= 1), as the planar controller's QP: the
        // objective divided by s^2 keeps P and takes c / s.
        let c_v = &problem.c / s;
        let warm_ok = self.last_u.len() == nu && self.cone_z.len() == nc;
        // The sequential QPs move from the previous step's point; without
        // cones every solve is of the QP itself, from no move.
        let mut v = if warm_ok && nc > 0 { &self.last_u / s } else { Vector::zeros(nu) };
        let mut z = if warm_ok { self.cone_z.clone() } else { vec![0.0; nc] };
        let mut warm = if warm_ok { std::mem::take(&mut self.warm) } else { Vec::new() };
        let mut posed = if warm_ok { std::mem::take(&mut self.posed) } else { Vec::new() };
        for iteration in 1..=MAX_SQP_ITERATIONS {
            let u = &v * s;
            let lin: Vec<Linearised> = cones.iter().map(|&c| self.linearise(problem, c, &u)).collect();
            // The sub-QP in dv: the objective's Hessian with the cones'
            // curvature (in v: s^2 z_j hess g_j), its gradient at v; the
            // linear rows at v + dv; each cone linearised at v.
            let mut h_v = problem.p.clone();
            for (l, &zj) in lin.iter().zip(&z) {
                if let Some(hess) = &l.hess
                    && zj > 0.0
                {
                    h_v += hess * (zj * s * s);
                }
            }
            let grad = &problem.p * &v + &c_v;
            let rows = fixed + nc + posed.len();
            let mut g = Matrix::zeros(rows, nu);
            let mut h = Vector::zeros(rows);
            let linear = problem.rows.iter().cloned().enumerate().chain(
                posed.iter().enumerate().map(|(k, &r)| (fixed + nc + k, problem.pool_row(r, &self.params))),
            );
            for (r, (row, bound)) in linear {
                g.row_mut(r).tr_copy_from(&(&row * s));
                h[r] = bound - g.row(r).tr_dot(&v);
            }
            for (j, l) in lin.iter().enumerate() {
                g.row_mut(fixed + j).tr_copy_from(&(&l.grad * s));
                h[fixed + j] = -l.value;
            }
            let qp = active_set::Qp { p: &h_v, c: &grad, g: &g, h: &h };
            let sol = active_set::solve(qp, &warm, ACTIVE_SET_MAX_CORRECTIONS)?;
            v += &sol.x;
            z = sol.z.iter().skip(fixed).take(nc).copied().collect();
            warm = sol.active;
            let u = &v * s;
            let more: Vec<PoolRow> = problem
                .most_violated(&u, &self.params, POOL_TOL)
                .into_iter()
                .filter(|r| !posed.contains(r))
                .collect();
            let still = nc == 0 || sol.x.amax() <= STEP_TOL;
            if more.is_empty()
                && still
                && cones.iter().zip(&lin).all(|(&c, l)| self.inside(problem, c, l.value))
            {
                // The next step poses the pool rows that bind now, and
                // guesses the rows active now, in its layout.
                self.posed.clear();
                self.warm.clear();
                for &k in &warm {
                    if k < fixed + nc {
                        self.warm.push(k);
                    } else {
                        self.warm.push(fixed + nc + self.posed.len());
                        self.posed.push(posed[k - fixed - nc]);
                    }
                }
                self.last_u = u.clone();
                self.cone_z = z;
                return Some((u, iteration));
            }
            if nc == 0 {
                v = Vector::zeros(nu);
            }
            // The rows added are where the minimiser will lie: guess them
            // active beside the rows active now.
            warm.extend(rows..rows + more.len());
            posed.extend(more);
        }
        None
    }
}
