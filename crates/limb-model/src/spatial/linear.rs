//! The spatial chain's linear model (Eq. 14-19), the static stability of
//! an equilibrium and the equilibrium itself.

use super::{DIM3, SpatialLinearModel, SpatialModel, invalid};
use crate::error::{ModelError, check_len};
use crate::{Matrix, Vector};

impl SpatialModel {
    /// Linearise the quasistatic equilibrium `G(q) = J^T K (x_eq - x)` at
    /// `q` with the effectors' forces on the limb `forces_n` (stacked `3n`)
    /// and their Cartesian stiffness `stiffness` (`3n x 3n`, N/m):
    /// `dq/dx_eq = (dG/dq + J^T K J - d(J^T f)/dq)^-1 J^T K` (Eq. 17) and
    /// `df/dx_eq = K (I - J dq/dx_eq)` (Eq. 19). Returns
    /// [`ModelError::Singular`] when the `m x m` matrix is ill-conditioned
    /// ([`crate::linear::MIN_RCOND`]).
    pub fn linearize(
        &self,
        q: &Vector,
        stiffness: &Matrix,
        forces_n: &Vector,
    ) -> Result<SpatialLinearModel, ModelError> {
        const WHAT: &str = "dG/dq + J^T K J - d(J^T f)/dq (Eq. 16, d = 3)";
        let (jac, system) = self.hessian(q, stiffness, forces_n)?;
        crate::linear::check_conditioning(WHAT, &system)?;
        let jtk = jac.transpose() * stiffness;
        let dq_dxeq =
            system.clone().lu().solve(&jtk).ok_or(ModelError::Singular { what: WHAT, rcond: 0.0 })?;
        let nd = stiffness.nrows();
        let df_dxeq = stiffness * (Matrix::identity(nd, nd) - &jac * &dq_dxeq);
        Ok(SpatialLinearModel { dq_dxeq, df_dxeq, jacobian: jac, system })
    }

    /// The contact Jacobian and `dG/dq + J^T K J - d(J^T f)/dq` (the
    /// potential's Hessian at fixed `x_eq`), `stiffness` checked: `3n x 3n`
    /// and finite.
    pub(super) fn hessian(
        &self,
        q: &Vector,
        stiffness: &Matrix,
        forces_n: &Vector,
    ) -> Result<(Matrix, Matrix), ModelError> {
        let nd = DIM3 * self.num_contacts();
        check_len("stiffness (rows)", nd, stiffness.nrows())?;
        check_len("stiffness (columns)", nd, stiffness.ncols())?;
        if !stiffness.iter().all(|v| v.is_finite()) {
            return Err(invalid("stiffness", "must be finite"));
        }
        check_len("forces_n", nd, forces_n.len())?;
        let pose = self.pose(q)?;
        let jac = self.contact_jacobian_at(&pose);
        let mut h = jac.transpose() * stiffness * &jac;
        self.add_gravity_jacobian(&pose, &mut h);
        self.add_jacobian_transpose_derivative(&pose, forces_n, -1.0, &mut h);
        Ok((jac, h))
    }

    /// The static stability of the equilibrium at `q` held by springs of
    /// `stiffness` with forces `forces_n` on the limb: the smallest
    /// eigenvalue of the potential's Hessian at fixed `x_eq`
    /// ([`SpatialLinearModel::system`], symmetrised), N m/rad. Positive:
    /// every small displacement of the joints raises the potential.
    pub fn min_stability(
        &self,
        q: &Vector,
        stiffness: &Matrix,
        forces_n: &Vector,
    ) -> Result<f64, ModelError> {
        let (_, h) = self.hessian(q, stiffness, forces_n)?;
        let sym = (&h + h.transpose()) * 0.5;
        Ok(sym.symmetric_eigenvalues().min())
    }

    /// The stability ([`Self::min_stability`]) and its gradients, for a
    /// controller's first-order stability row: `(lambda, d lambda/dq at
    /// fixed forces, d lambda/df at fixed q)`, N m/rad, N m/rad^2 and
    /// m/rad. With `v` the weakest mode (the unit eigenvector), `d lambda =
    /// v^T dH v` for a simple eigenvalue. The potential's Hessian `H` is
    /// linear in the forces through `-d(J^T f)/dq`, the Hessian of `f .
    /// x(q)`, so `d lambda/df_i = -d^2 x_i(q + s v)/ds^2`, the contact
    /// points' second derivative along the mode (central differences of
    /// the positions); `d lambda/dq_j` is `v^T dH/dq_j v` by central
    /// differences of `H` (step 1e-5 rad).
    pub fn stability_gradient(
        &self,
        q: &Vector,
        stiffness: &Matrix,
        forces_n: &Vector,
    ) -> Result<(f64, Vector, Vector), ModelError> {
        let sym = |q: &Vector| -> Result<Matrix, ModelError> {
            let (_, h) = self.hessian(q, stiffness, forces_n)?;
            Ok((&h + h.transpose()) * 0.5)
        };
        let h0 = sym(q)?;
        let eig = h0.clone().symmetric_eigen();
        let (k, lambda) = eig
            .eigenvalues
            .iter()
            .copied()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .ok_or_else(|| invalid("q", "needs at least one joint coordinate"))?;
        let v = eig.eigenvectors.column(k).clone_owned();
        let m = self.num_dofs();
        let step = 1e-5;
        let mut grad_q = Vector::zeros(m);
        for j in 0..m {
            let (mut up, mut down) = (q.clone(), q.clone());
            up[j] += step;
            down[j] -= step;
            let (hu, hd) = (sym(&up)?, sym(&down)?);
            grad_q[j] = (v.dot(&(&hu * &v)) - v.dot(&(&hd * &v))) / (2.0 * step);
        }
        let along = 1e-4;
        let x = |s: f64| self.contact_positions(&(q + &v * s));
        let second = (x(along)? - x(0.0)? * 2.0 + x(-along)?) / (along * along);
        Ok((lambda, grad_q, -second))
    }

    /// The quasistatic equilibrium for effectors at `x_eq` (stacked `3n`)
    /// with stiffness `stiffness`, by Newton's method from `q0` with a
    /// backtracking line search on the residual: `q` with `G(q) = J^T K
    /// (x_eq - x(q))` to `tol` N m, and the forces on the limb there.
    /// [`ModelError::NotConverged`] after `max_iter` steps. Newton's method
    /// finds an equilibrium, not necessarily a stable one: see
    /// [`Self::min_stability`].
    pub fn equilibrium(
        &self,
        q0: &Vector,
        stiffness: &Matrix,
        x_eq: &Vector,
        tol: f64,
        max_iter: usize,
    ) -> Result<(Vector, Vector), ModelError> {
        check_len("x_eq", DIM3 * self.num_contacts(), x_eq.len())?;
        let residual_at = |q: &Vector| -> Result<(Vector, Vector), ModelError> {
            let pose = self.pose(q)?;
            let f = stiffness * (x_eq - self.contact_positions_at(&pose));
            Ok((self.gravity_at(&pose) - self.contact_jacobian_at(&pose).transpose() * &f, f))
        };
        let mut q = q0.clone();
        let (mut residual, mut f) = residual_at(&q)?;
        for _ in 0..max_iter {
            if residual.amax() <= tol {
                return Ok((q, f));
            }
            let lin = self.linearize(&q, stiffness, &f)?;
            let step = lin.system.lu().solve(&residual).ok_or(ModelError::Singular {
                what: "the equilibrium's Newton matrix (d = 3)",
                rcond: 0.0,
            })?;
            // Halve the step until the residual shrinks (at most 2^-20).
            let mut scale = 1.0;
            loop {
                let trial = &q - &step * scale;
                let (r, f_trial) = residual_at(&trial)?;
                if r.norm() < residual.norm() || scale < 1e-6 {
                    (q, residual, f) = (trial, r, f_trial);
                    break;
                }
                scale *= 0.5;
            }
        }
        Err(ModelError::NotConverged { iterations: max_iter, residual: residual.amax() })
    }
}
