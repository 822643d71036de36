//! Passive joint torques `h(q)` (paper Eq. 5).
//!
//! Sign convention: `h(q)` is the generalised force the robot must supply *in
//! addition to gravity*, `g(q) + h(q) = J^T f`. A passive human torque
//! `tau_passive` (positive in the direction of increasing `q`) therefore
//! enters as `h = -tau_passive`.

use serde::{Deserialize, Serialize};

use crate::error::ModelError;
use crate::{Matrix, Vector};

/// Which passive joint-torque model the limb has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PassiveModel {
    /// No passive torques, `h(q) = 0` (the paper's evaluation).
    #[default]
    None,
    /// Passive elastic hip and knee moments of Riener & Edrich, "Identification
    /// of passive elastic joint moments in the lower extremities", J Biomech
    /// 32:539-544 (1999), with the ankle at 0 deg. Only for a two-link leg
    /// (thigh, shank). Their angles are in degrees, flexion positive:
    /// hip flexion `phi_H = q_t`, knee flexion `phi_K = q_t - q_s` (our knee
    /// angle `q_s - q_t` is negative when flexed); their moments are flexion
    /// moments in N m, `M_H` on the thigh and `M_K` on the shank. By virtual
    /// work the generalised passive torques in absolute angles are
    /// `tau_t = M_H + M_K`, `tau_s = -M_K`.
    RienerEdrich1999,
}

const DEG_PER_RAD: f64 = 180.0 / std::f64::consts::PI;

/// One term `a * exp(c0 + ch * phi_H + ck * phi_K)` of the Riener & Edrich
/// fits (angles in degrees).
struct ExpTerm {
    a: f64,
    c0: f64,
    ch: f64,
    ck: f64,
}

/// `M_H(phi_H, phi_K) = exp(1.4655 - 0.0034 phi_K - 0.0750 phi_H)
///  - exp(1.3403 - 0.0226 phi_K + 0.0305 phi_H) + 8.072`.
const HIP_TERMS: [ExpTerm; 2] = [
    ExpTerm { a: 1.0, c0: 1.4655, ch: -0.0750, ck: -0.0034 },
    ExpTerm { a: -1.0, c0: 1.3403, ch: 0.0305, ck: -0.0226 },
];
const HIP_CONST: f64 = 8.072;
/// `M_K(phi_H, phi_K) = exp(1.800 - 0.0352 phi_K + 0.0217 phi_H)
///  - exp(-3.971 + 0.0495 phi_K - 0.0128 phi_H) - 4.820 + exp(2.220 - 0.150 phi_K)`
/// with the ankle angle `phi_A = 0`.
const KNEE_TERMS: [ExpTerm; 3] = [
    ExpTerm { a: 1.0, c0: 1.800, ch: 0.0217, ck: -0.0352 },
    ExpTerm { a: -1.0, c0: -3.971, ch: -0.0128, ck: 0.0495 },
    ExpTerm { a: 1.0, c0: 2.220, ch: 0.0, ck: -0.150 },
];
const KNEE_CONST: f64 = -4.820;

/// Value and gradient (w.r.t. `phi_H`, `phi_K` in degrees) of a fit.
fn eval(terms: &[ExpTerm], constant: f64, phi_h: f64, phi_k: f64) -> (f64, f64, f64) {
    terms.iter().fold((constant, 0.0, 0.0), |(v, dh, dk), t| {
        let e = t.a * (t.c0 + t.ch * phi_h + t.ck * phi_k).exp();
        (v + e, dh + t.ch * e, dk + t.ck * e)
    })
}

impl PassiveModel {
    /// Check that the model fits a chain of `num_links` links.
    pub fn validate_for(&self, num_links: usize) -> Result<(), ModelError> {
        match self {
            PassiveModel::RienerEdrich1999 if num_links != 2 => Err(ModelError::InvalidParameter {
                field: "passive".into(),
                reason: format!("riener_edrich1999 needs a two-link leg, the limb has {num_links} links"),
            }),
            _ => Ok(()),
        }
    }

    /// Hip and knee flexion moments `(M_H, M_K)` in N m at absolute angles `q`
    /// (Riener & Edrich 1999), with their derivatives w.r.t. `(q_t, q_s)` in
    /// N m/rad as `[[dM_H/dq_t, dM_H/dq_s], [dM_K/dq_t, dM_K/dq_s]]`.
    fn riener_edrich(q: &Vector) -> ([f64; 2], [[f64; 2]; 2]) {
        let phi_h = q[0] * DEG_PER_RAD;
        let phi_k = (q[0] - q[1]) * DEG_PER_RAD;
        let (mh, mh_h, mh_k) = eval(&HIP_TERMS, HIP_CONST, phi_h, phi_k);
        let (mk, mk_h, mk_k) = eval(&KNEE_TERMS, KNEE_CONST, phi_h, phi_k);
        // d phi_H / dq = [1, 0] deg/rad, d phi_K / dq = [1, -1] deg/rad.
        let grad = |dh: f64, dk: f64| [(dh + dk) * DEG_PER_RAD, -dk * DEG_PER_RAD];
        ([mh, mk], [grad(mh_h, mh_k), grad(mk_h, mk_k)])
    }

    /// `h(q)`, N m (Eq. 5). `q` must have the limb's length (checked by
    /// [`crate::LimbModel`]).
    pub fn torque(&self, q: &Vector) -> Vector {
        let mut out = Vector::zeros(q.len());
        self.torque_into(q, &mut out);
        out
    }

    /// [`Self::torque`] into `out` (its storage reused).
    pub fn torque_into(&self, q: &Vector, out: &mut Vector) {
        if out.len() != q.len() {
            *out = Vector::zeros(q.len());
        }
        match self {
            PassiveModel::None => out.fill(0.0),
            PassiveModel::RienerEdrich1999 => {
                let ([mh, mk], _) = Self::riener_edrich(q);
                // h = -tau_passive, tau = [M_H + M_K, -M_K].
                out[0] = -(mh + mk);
                out[1] = mk;
            }
        }
    }

    /// `dh/dq`, N m/rad, `m x m`.
    pub fn jacobian(&self, q: &Vector) -> Matrix {
        let mut out = Matrix::zeros(q.len(), q.len());
        self.jacobian_into(q, &mut out);
        out
    }

    /// [`Self::jacobian`] into `out` (its storage reused).
    pub fn jacobian_into(&self, q: &Vector, out: &mut Matrix) {
        crate::storage::zeroed(out, q.len(), q.len());
        match self {
            PassiveModel::None => {}
            PassiveModel::RienerEdrich1999 => {
                let (_, [dmh, dmk]) = Self::riener_edrich(q);
                out.as_mut_slice().copy_from_slice(&[-(dmh[0] + dmk[0]), dmk[0], -(dmh[1] + dmk[1]), dmk[1]]);
            }
        }
    }
}
