//! [`GravityEstimator`]: the limb's gravity moments, learnt from what the
//! robot measures; `limb_mpc::Supervisor::with_identification` feeds them to the
//! controller.
//!
//! At a quasi-static tick the measured forces hold the limb:
//! `J(q)^T f = g(q) + h(q)` (Eq. 6 at rest). In absolute link angles the
//! gravity term of link `j` is `g_j(q) = G_j cos q_j` (the model's
//! `LimbModel::gravity`), with `G_j = g_a (m_j c_j + L_j sum_{k>j} m_k)` the
//! moment of link `j` and everything distal to it: each tick is one linear
//! equation per joint in the unknown moment, `y_j = (J^T f - h)_j = G_j cos
//! q_j` (and, with [`EstimatorParams::estimate_across`], a second unknown
//! `G'_j sin q_j` for centres of mass off the link axis). They are solved by
//! recursive least squares with forgetting, one small problem per joint,
//! gated on a low joint speed (a moving limb is not in static balance) and
//! kept within a bound around the prior (the caregiver's model).

use serde::{Deserialize, Serialize};

use limb_model::LimbModel;

use crate::error::MpcError;
use crate::safety::Measurement;
use crate::{Matrix, Vector};

/// The estimator's settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EstimatorParams {
    /// Forgetting factor per accepted tick, in (0, 1]: 0.95 weighs the last
    /// ~20 ticks (7 s at 3 Hz).
    pub forgetting: f64,
    /// A tick counts as quasi-static when no joint moved faster than this
    /// since the last one, rad/s.
    pub max_joint_speed_rad_per_s: f64,
    /// The estimate stays within this fraction of the prior moment (0.5:
    /// between half and one and a half times the caregiver's model).
    pub prior_bound: f64,
    /// Also estimate a moment across each link (`sin q_j`), for centres of
    /// mass off the link axis; it needs the pose to vary to be told apart.
    pub estimate_across: bool,
    /// Also estimate a scale on these passive joint moments (the population study's
    /// "optionally a passive-moment scale"): the unknowns become every
    /// link's moment and one scale `s` in `J^T f = g(q) + s h_shape(q)`,
    /// solved together, `s` kept in `[0, passive_scale_max]`. The prior
    /// model's own passive moments must be none or this shape. Default none
    /// (off; omitted from a file when off). Measured on the tuning
    /// population (seed 1, realistic sensing): 201 of 273 reachable goals
    /// reached with it, 210 with the moments alone, 214 with identification
    /// off; no study turns it on.
    #[serde(skip_serializing_if = "is_no_passive")]
    pub passive_shape: limb_model::PassiveModel,
    /// Largest passive scale the estimate may take (default 2; omitted from
    /// a file when so).
    #[serde(skip_serializing_if = "is_default_scale_max")]
    pub passive_scale_max: f64,
}

impl Default for EstimatorParams {
    fn default() -> Self {
        Self {
            forgetting: 0.95,
            max_joint_speed_rad_per_s: 0.3,
            prior_bound: 0.5,
            estimate_across: false,
            passive_shape: limb_model::PassiveModel::None,
            passive_scale_max: 2.0,
        }
    }
}

fn is_no_passive(p: &limb_model::PassiveModel) -> bool {
    *p == limb_model::PassiveModel::None
}

fn is_default_scale_max(v: &f64) -> bool {
    *v == EstimatorParams::default().passive_scale_max
}

/// The joint problem of the moments and a passive scale: `theta = [G_0 ..
/// G_{m-1}, s]` with one covariance.
#[derive(Debug, Clone)]
struct PassiveRls {
    shape: limb_model::PassiveModel,
    theta: Vector,
    cov: Matrix,
    cap: f64,
}

/// Recursive least squares of the gravity moments; see the module docs.
#[derive(Debug, Clone)]
pub struct GravityEstimator {
    params: EstimatorParams,
    prior: Vec<f64>,
    theta: Vec<Vector>,
    cov: Vec<Matrix>,
    cov0: Vec<Matrix>,
    last: Option<(f64, Vector)>,
    accepted: usize,
    passive: Option<PassiveRls>,
}

impl GravityEstimator {
    /// Starting from the moments of `model` (the prior).
    pub fn new(model: &LimbModel, params: EstimatorParams) -> Result<Self, MpcError> {
        let ok = params.forgetting > 0.0
            && params.forgetting <= 1.0
            && params.max_joint_speed_rad_per_s.is_finite()
            && params.max_joint_speed_rad_per_s > 0.0
            && params.prior_bound.is_finite()
            && params.prior_bound > 0.0
            && params.prior_bound < 1.0
            && params.passive_scale_max.is_finite()
            && params.passive_scale_max > 0.0;
        if !ok {
            return Err(MpcError::InvalidParameter {
                field: "estimator".into(),
                reason: format!(
                    "forgetting in (0, 1], a positive speed gate, a prior bound in (0, 1), a positive passive_scale_max, got {params:?}"
                ),
            });
        }
        let prior = moments(model)?;
        let passive = match params.passive_shape {
            limb_model::PassiveModel::None => None,
            shape => {
                let own = model.params().passive;
                if own != limb_model::PassiveModel::None && own != shape {
                    return Err(MpcError::InvalidParameter {
                        field: "estimator.passive_shape".into(),
                        reason: format!("the model's passive moments are {own:?}, not {shape:?}"),
                    });
                }
                let s0 = if own == shape { model.params().passive_scale } else { 0.0 };
                let m = prior.len();
                let mut theta = Vector::zeros(m + 1);
                let mut cov = Matrix::zeros(m + 1, m + 1);
                for (j, g) in prior.iter().enumerate() {
                    theta[j] = *g;
                    cov[(j, j)] = g.abs().max(1.0).powi(2);
                }
                theta[m] = s0;
                cov[(m, m)] = 1.0;
                let cap = cov.trace();
                Some(PassiveRls { shape, theta, cov, cap })
            }
        };
        let dim = if params.estimate_across { 2 } else { 1 };
        // Initial covariance: the prior's own scale squared, so that the
        // first tick moves the estimate most of the way.
        let cov0: Vec<Matrix> =
            prior.iter().map(|g| Matrix::identity(dim, dim) * (g.abs().max(1.0)).powi(2)).collect();
        Ok(Self {
            params,
            theta: prior
                .iter()
                .map(|&g| {
                    let mut v = Vector::zeros(dim);
                    v[0] = g;
                    v
                })
                .collect(),
            cov: cov0.clone(),
            cov0,
            prior,
            last: None,
            accepted: 0,
            passive,
        })
    }

    /// Use one measurement (of the limb described by `model`'s kinematics
    /// and passive moments). Returns whether it was accepted (finite,
    /// quasi-static).
    pub fn update(&mut self, model: &LimbModel, m: &Measurement) -> Result<bool, MpcError> {
        let s = &m.state;
        let finite = |v: &Vector| v.iter().all(|x| x.is_finite());
        if !(m.t_s.is_finite() && finite(&s.q) && finite(&s.f)) {
            return Ok(false);
        }
        let prev = self.last.replace((m.t_s, s.q.clone()));
        let Some((t0, q0)) = prev else { return Ok(false) };
        let dt = m.t_s - t0;
        if dt.is_nan()
            || dt <= 0.0
            || crate::distance::max_abs_diff(s.q.as_slice(), q0.as_slice()) / dt
                > self.params.max_joint_speed_rad_per_s
        {
            return Ok(false);
        }
        // The forces act where they are measured to act (the pads' centres
        // of pressure, else the contact positions: a pad that slipped, a
        // surface at another radius than the model's), else where the model
        // puts the contacts.
        let at = [m.pressure_centers_m.as_ref(), Some(&s.x)].into_iter().flatten().find(|p| finite(p));
        let jac = match at {
            Some(p) => model.contact_jacobian_at(&s.q, p)?,
            None => model.contact_jacobian(&s.q)?,
        };
        let lambda = self.params.forgetting;
        if let Some(rls) = self.passive.as_mut() {
            // The scale covers the passive moments, the prior's included.
            let y = jac.transpose() * &s.f;
            let h = rls.shape.torque(&s.q);
            let m = self.prior.len();
            for j in 0..m {
                let mut phi = Vector::zeros(m + 1);
                phi[j] = s.q[j].cos();
                phi[m] = h[j];
                // Forgetting once per tick: on the last joint's update.
                let l = if j + 1 == m { lambda } else { 1.0 };
                rls_step(&mut rls.theta, &mut rls.cov, &phi, y[j], l);
            }
            cap_trace(&mut rls.cov, rls.cap);
            for j in 0..m {
                let (g0, b) = (self.prior[j], self.params.prior_bound * self.prior[j].abs());
                rls.theta[j] = rls.theta[j].clamp(g0 - b, g0 + b);
                self.theta[j][0] = rls.theta[j];
            }
            rls.theta[m] = rls.theta[m].clamp(0.0, self.params.passive_scale_max);
            self.accepted += 1;
            return Ok(true);
        }
        let y = jac.transpose() * &s.f - model.passive_torque(&s.q)?;
        for j in 0..self.prior.len() {
            let dim = self.theta[j].len();
            let mut phi = Vector::zeros(dim);
            phi[0] = s.q[j].cos();
            if dim > 1 {
                phi[1] = s.q[j].sin();
            }
            rls_step(&mut self.theta[j], &mut self.cov[j], &phi, y[j], lambda);
            // No wind-up along directions the pose does not excite.
            cap_trace(&mut self.cov[j], self.cov0[j].trace());
            let g0 = self.prior[j];
            let b = self.params.prior_bound * g0.abs();
            self.theta[j][0] = self.theta[j][0].clamp(g0 - b, g0 + b);
            if dim > 1 {
                self.theta[j][1] = self.theta[j][1].clamp(-b, b);
            }
        }
        self.accepted += 1;
        Ok(true)
    }

    /// The estimated moments along each link, `G_j`, N m.
    pub fn moments_nm(&self) -> Vec<f64> {
        self.theta.iter().map(|t| t[0]).collect()
    }

    /// The estimated passive scale and the shape it scales, when
    /// [`EstimatorParams::passive_shape`] is set.
    pub fn passive(&self) -> Option<(limb_model::PassiveModel, f64)> {
        self.passive.as_ref().map(|r| (r.shape, r.theta[self.prior.len()]))
    }

    /// The prior's moments, N m.
    pub fn prior_nm(&self) -> &[f64] {
        &self.prior
    }

    /// Measurements accepted so far.
    pub fn accepted(&self) -> usize {
        self.accepted
    }
}

/// One recursive-least-squares update of `theta` (covariance `cov`) with
/// the measurement `y = phi^T theta` and forgetting `lambda`.
fn rls_step(theta: &mut Vector, cov: &mut Matrix, phi: &Vector, y: f64, lambda: f64) {
    let pphi = &*cov * phi;
    let k = &pphi / (lambda + phi.dot(&pphi));
    *theta += &k * (y - phi.dot(theta));
    *cov = (&*cov - &k * pphi.transpose()) / lambda;
}

/// Scale `cov` down to trace `cap` when above it.
fn cap_trace(cov: &mut Matrix, cap: f64) {
    if cov.trace() > cap {
        *cov *= cap / cov.trace();
    }
}

/// The gravity moments `G_j` of a model, N m (`g_j(q) = G_j cos q_j`).
pub fn moments(model: &LimbModel) -> Result<Vec<f64>, MpcError> {
    let m = model.num_links();
    let g = model.gravity(&Vector::zeros(m))?;
    Ok(g.iter().copied().collect())
}
