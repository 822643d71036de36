//! Static stability of a quasistatic equilibrium: is the limb held, or
//! balanced on the edge of falling?
//!
//! At fixed equilibrium positions `x_eq` the limb's total potential is
//! `V(q) = V_g(q) + 1/2 (x_eq - x(q))^T K (x_eq - x(q))` (gravity plus the
//! effectors' springs, Eq. 3). Its gradient is the residual of Eq. 6 and its
//! Hessian is the exact `m x m` matrix of Eq. 16,
//!
//! `A(q, f) = dg/dq + dh/dq + J^T K J - d(J^T f)/dq`, with `f = K (x_eq - x(q))`.
//!
//! An equilibrium is stable (a strict local minimum of `V`, and Newton's
//! method and the linear model of Eq. 17 are well posed) when `A` is positive
//! definite. Where its smallest eigenvalue crosses zero the equilibrium
//! branch folds: the limb snaps to another pose or falls off its supports.
//! [`LimbModel::stability`] returns that eigenvalue and its first-order
//! change with `q` and `f`, so a controller can keep a predicted pose away
//! from the fold.
//!
//! With passive torques `h` that are not the gradient of a potential (the
//! Riener & Edrich fits are not exactly), `A` is not symmetric; its symmetric
//! part is used, whose positive definiteness still means `dq^T A dq > 0` for
//! every `dq`: every small displacement is resisted.

use crate::error::ModelError;
use crate::model::LimbModel;
use crate::pose::Pose;
use crate::stiffness::Stiffness;
use crate::{DIM, Matrix, Vector};

/// Central-difference step for the derivative of the passive Jacobian, rad
/// (the only part of the gradient not written in closed form; the passive
/// moments are smooth exponentials of the angles, so the truncation error is
/// ~1e-12 relative).
const PASSIVE_FD_STEP_RAD: f64 = 1e-5;

/// Storage for [`LimbModel::min_stability_at`] (the contact Jacobian and
/// the Eq. 16 matrix), reused from one call to the next.
#[derive(Debug, Clone, Default)]
pub struct StabilityScratch {
    jac: Matrix,
    hessian: Matrix,
}

/// The smallest eigenvalue of a symmetric matrix (`None` when it is
/// empty): in closed form up to `2 x 2`, `(a + d) / 2 - hypot((a - d) / 2,
/// b)` for `[[a, b], [b, d]]` (the smaller root of its characteristic
/// polynomial), else by nalgebra's symmetric QR iteration.
fn min_symmetric_eigenvalue(a: &Matrix) -> Option<f64> {
    match a.nrows() {
        0 => None,
        1 => Some(a[(0, 0)]),
        2 => {
            let (p, b, d) = (a[(0, 0)], a[(0, 1)], a[(1, 1)]);
            Some(0.5 * (p + d) - (0.5 * (p - d)).hypot(b))
        }
        _ => a.symmetric_eigenvalues().iter().copied().min_by(f64::total_cmp),
    }
}

/// The weakest mode of an equilibrium and how it changes.
#[derive(Debug, Clone, PartialEq)]
pub struct Stability {
    /// Smallest eigenvalue of the (symmetric part of the) exact Eq. 16
    /// matrix: the stiffness of the limb's weakest mode, N m/rad. Negative
    /// means unstable.
    pub min_eigenvalue_nm_per_rad: f64,
    /// The weakest mode: the unit eigenvector of that eigenvalue, in
    /// absolute link angles.
    pub mode: Vector,
    /// `d lambda_min / dq` at fixed forces, N m/rad^2.
    pub grad_q: Vector,
    /// `d lambda_min / df` at fixed `q`, stacked `nd`, m/rad.
    pub grad_f: Vector,
    /// The full matrix `A(q, f)` (symmetric part), N m/rad.
    pub hessian: Matrix,
}

impl LimbModel {
    /// The stability alone: the smallest eigenvalue of the (symmetric part of
    /// the) exact Eq. 16 matrix at `q` held by `forces_n` (on the limb,
    /// stacked `nd`, N) from effectors of stiffness `K`, N m/rad, without the
    /// gradients of [`LimbModel::stability`] (what a monitor of the measured
    /// state needs each tick).
    pub fn min_stability(
        &self,
        q: &Vector,
        stiffness: &Stiffness,
        forces_n: &Vector,
    ) -> Result<f64, ModelError> {
        self.min_stability_at(&self.pose(q)?, stiffness, forces_n, &mut StabilityScratch::default())
    }

    /// [`Self::min_stability`] at a pose, building its matrices in
    /// `scratch`.
    pub fn min_stability_at(
        &self,
        pose: &Pose,
        stiffness: &Stiffness,
        forces_n: &Vector,
        scratch: &mut StabilityScratch,
    ) -> Result<f64, ModelError> {
        let StabilityScratch { jac, hessian } = scratch;
        self.stability_hessian_into(pose, stiffness, forces_n, jac, hessian)?;
        let lambda = min_symmetric_eigenvalue(hessian)
            .ok_or(ModelError::Singular { what: "Eq. 16 matrix (empty)", rcond: 0.0 })?;
        if !lambda.is_finite() {
            return Err(ModelError::NonFinite { what: "Eq. 16 matrix eigenvalues" });
        }
        Ok(lambda)
    }

    /// The symmetric part of the exact Eq. 16 matrix, `m x m`.
    fn stability_hessian(
        &self,
        q: &Vector,
        stiffness: &Stiffness,
        forces_n: &Vector,
    ) -> Result<Matrix, ModelError> {
        let StabilityScratch { mut jac, mut hessian } = StabilityScratch::default();
        self.stability_hessian_into(&self.pose(q)?, stiffness, forces_n, &mut jac, &mut hessian)?;
        Ok(hessian)
    }

    /// [`Self::stability_hessian`] into `a`, built in one matrix: `dh/dq`,
    /// then `J^T K J` contact by contact (`K` is block diagonal), then the
    /// diagonal `dg/dq` and `d(J^T f)/dq` in place; `jac` holds `J`.
    fn stability_hessian_into(
        &self,
        pose: &Pose,
        stiffness: &Stiffness,
        forces_n: &Vector,
        jac: &mut Matrix,
        a: &mut Matrix,
    ) -> Result<(), ModelError> {
        self.check_contact_vector("forces_n", forces_n)?;
        self.check_stiffness(stiffness)?;
        let m = self.num_links();
        self.contact_jacobian_into(pose, None, jac)?;
        self.passive_jacobian_into(pose, a)?;
        for (i, k) in stiffness.blocks.iter().enumerate() {
            let rows = jac.fixed_rows::<DIM>(i * DIM);
            for c in 0..m {
                let kc = k * rows.column(c);
                for r in 0..m {
                    a[(r, c)] += rows.column(r).dot(&kc);
                }
            }
        }
        self.add_gravity_jacobian(|j| pose.along(j), a);
        self.add_jacobian_transpose_derivative(|j| pose.along(j), forces_n, -1.0, a);
        for r in 0..m {
            for c in r + 1..m {
                let s = 0.5 * (a[(r, c)] + a[(c, r)]);
                a[(r, c)] = s;
                a[(c, r)] = s;
            }
        }
        Ok(())
    }

    /// The smallest eigenvalue of the symmetric part of the exact Eq. 16
    /// matrix, its unit eigenvector and the matrix.
    fn weakest_mode(
        &self,
        q: &Vector,
        stiffness: &Stiffness,
        forces_n: &Vector,
    ) -> Result<(f64, Vector, Matrix), ModelError> {
        let hessian = self.stability_hessian(q, stiffness, forces_n)?;
        let eig = hessian.clone().symmetric_eigen();
        let (imin, lambda) = eig
            .eigenvalues
            .iter()
            .copied()
            .enumerate()
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .ok_or(ModelError::Singular { what: "Eq. 16 matrix (empty)", rcond: 0.0 })?;
        let v = eig.eigenvectors.column(imin).into_owned();
        if !(lambda.is_finite() && v.iter().all(|x| x.is_finite())) {
            return Err(ModelError::NonFinite { what: "Eq. 16 matrix eigen-decomposition" });
        }
        Ok((lambda, v, hessian))
    }

    /// The static stability of the limb at `q` held by contact forces
    /// `forces_n` (on the limb, stacked `nd`, N) from effectors of stiffness
    /// `K`: the smallest eigenvalue `lambda` of the Hessian of the total
    /// potential (the exact matrix of Eq. 16) and its gradients.
    ///
    /// With `v` the unit eigenvector, `d lambda = v^T dA v` (first-order
    /// perturbation of a simple eigenvalue), and with `s_ij = d^2 x_i/dq_j^2`,
    /// `t_ij = d^3 x_i/dq_j^3`:
    ///
    /// - `d lambda/dq_j = -M_j cos(q_j) v_j^2 + 2 v_j (J v)^T K S_j
    ///   - v_j^2 sum_i f_i^T t_ij + v^T (d^2 h/dq dq_j) v`,
    ///   where `S_j` stacks `s_ij` over the contacts (column `j` of `dJ/dq_j`)
    ///   and `M_j cos q_j` is gravity's third derivative;
    /// - `d lambda/df_i = -sum_j v_j^2 s_ij`.
    ///
    /// When the two smallest eigenvalues coincide the gradient is that of
    /// one of them (a one-sided derivative), which is still a valid
    /// linearisation of an upper bound on `lambda`.
    pub fn stability(
        &self,
        q: &Vector,
        stiffness: &Stiffness,
        forces_n: &Vector,
    ) -> Result<Stability, ModelError> {
        let (lambda, v, hessian) = self.weakest_mode(q, stiffness, forces_n)?;
        let m = self.num_links();
        let n = self.num_contacts();
        let k = stiffness.matrix();
        let jac = self.contact_jacobian(q)?;
        let kjv = &k * (&jac * &v);
        let mut grad_q = Vector::zeros(m);
        let mut grad_f = Vector::zeros(n * DIM);
        for j in 0..m {
            let mut g = -self.gravity_curvature(q, j) * v[j] * v[j];
            for i in 0..n {
                let (s, t) = self.contact_curvature(q, i, j);
                let fi = forces_n.fixed_rows::<2>(i * DIM);
                let kjv_i = kjv.fixed_rows::<2>(i * DIM);
                g += 2.0 * v[j] * kjv_i.dot(&s) - v[j] * v[j] * fi.dot(&t);
                let mut gf = grad_f.fixed_rows_mut::<2>(i * DIM);
                gf -= v[j] * v[j] * s;
            }
            grad_q[j] = g;
        }
        if self.params().passive != crate::PassiveModel::None {
            for j in 0..m {
                let mut qp = q.clone();
                let mut qm = q.clone();
                qp[j] += PASSIVE_FD_STEP_RAD;
                qm[j] -= PASSIVE_FD_STEP_RAD;
                let dh =
                    (self.passive_jacobian(&qp)? - self.passive_jacobian(&qm)?) / (2.0 * PASSIVE_FD_STEP_RAD);
                grad_q[j] += v.dot(&(&dh * &v));
            }
        }
        Ok(Stability { min_eigenvalue_nm_per_rad: lambda, mode: v, grad_q, grad_f, hessian })
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

    use super::*;

    #[test]
    fn the_closed_form_smallest_eigenvalue_matches_the_qr_iteration() {
        // Symmetric matrices of the sizes with a closed form and one
        // without, definite, indefinite, nearly singular and diagonal.
        let cases: [&[f64]; 6] = [
            &[2.0],
            &[4.0, 1.0, 1.0, 3.0],
            &[-5.0, 2.5, 2.5, 7.0],
            &[1e3, 999.999, 999.999, 1e3],
            &[3.0, 0.0, 0.0, -1.0],
            &[2.0, -1.0, 0.5, -1.0, 3.0, 0.2, 0.5, 0.2, -4.0],
        ];
        for c in cases {
            let m = (c.len() as f64).sqrt() as usize;
            let a = Matrix::from_row_slice(m, m, c);
            let qr = a.symmetric_eigenvalues().iter().copied().min_by(f64::total_cmp).unwrap();
            let closed = min_symmetric_eigenvalue(&a).unwrap();
            assert!((closed - qr).abs() <= 1e-12 * a.norm(), "{a}: {closed} vs {qr}");
        }
        assert_eq!(min_symmetric_eigenvalue(&Matrix::zeros(0, 0)), None);
    }
}
