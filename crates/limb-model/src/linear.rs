//! The linear model of Section III-C: how joint angles and contact forces
//! change with the equilibrium positions of the effectors.

use serde::{Deserialize, Serialize};

use crate::error::ModelError;
use crate::model::LimbModel;
use crate::stiffness::Stiffness;
use crate::{Matrix, Vector};

/// Which linearisation of the quasistatic equilibrium to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Linearization {
    /// The paper's form (Eq. 16-17): the contact Jacobian is treated as
    /// constant, dropping `(dJ^T/dq) f`.
    #[default]
    ConstantJacobian,
    /// The exact derivative of the equilibrium map `g + h = J^T K (x_eq - x)`,
    /// keeping `(dJ^T/dq) f`.
    Exact,
}

/// Smallest accepted reciprocal condition number (smallest over largest
/// singular value) of the `m x m` matrix of Eq. 16. Below it, `dq/dx_eq`
/// would amplify rounding error by more than 1e10.
pub const MIN_RCOND: f64 = 1e-10;

/// The linear model at one state.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearModel {
    /// `dq/dx_eq`, rad/m, `m x nd` (Eq. 17).
    pub dq_dxeq: Matrix,
    /// `df/dx_eq`, N/m, `nd x nd` (Eq. 19).
    pub df_dxeq: Matrix,
    /// The contact Jacobian `J(q)`, `nd x m`, used to build it.
    pub jacobian: Matrix,
    /// The `m x m` matrix `dg/dq + dh/dq + J^T K J [- d(J^T f)/dq]` of Eq. 16.
    pub system: Matrix,
}

impl LimbModel {
    /// Linearise the quasistatic model at `q`:
    /// `dq/dx_eq = (dg/dq + dh/dq + J^T K J - [d(J^T f)/dq])^-1 J^T K` (Eq. 17)
    /// and `df/dx_eq = K (I - J dq/dx_eq)` (Eq. 19). The bracketed term is
    /// kept only with [`Linearization::Exact`], which uses `forces_n` (the
    /// contact forces applied to the limb, stacked `nd`, N); the paper's form
    /// ignores them.
    ///
    /// Returns [`ModelError::Singular`] when the `m x m` matrix has a
    /// reciprocal condition number below [`MIN_RCOND`].
    pub fn linearize(
        &self,
        q: &Vector,
        stiffness: &Stiffness,
        forces_n: &Vector,
        form: Linearization,
    ) -> Result<LinearModel, ModelError> {
        self.check_stiffness(stiffness)?;
        self.check_contact_vector("forces_n", forces_n)?;
        let k = stiffness.matrix();
        let jac = self.contact_jacobian(q)?;
        let jtk = jac.transpose() * &k;
        let mut system = self.gravity_jacobian(q)? + self.passive_jacobian(q)? + &jtk * &jac;
        if form == Linearization::Exact {
            system -= self.jacobian_transpose_derivative(q, forces_n)?;
        }
        check_conditioning("dg/dq + dh/dq + J^T K J (Eq. 16)", &system)?;
        let lu = system.clone().lu();
        let dq_dxeq = lu
            .solve(&jtk)
            .ok_or(ModelError::Singular { what: "dg/dq + dh/dq + J^T K J (Eq. 16)", rcond: 0.0 })?;
        let nd = k.nrows();
        let df_dxeq = &k * (Matrix::identity(nd, nd) - &jac * &dq_dxeq);
        Ok(LinearModel { dq_dxeq, df_dxeq, jacobian: jac, system })
    }

    /// Check that `stiffness` has one valid block per contact.
    pub fn check_stiffness(&self, stiffness: &Stiffness) -> Result<(), ModelError> {
        crate::error::check_len("stiffness.blocks", self.num_contacts(), stiffness.len())?;
        stiffness.validate()
    }
}

/// Reject a square matrix that is singular, non-finite or has reciprocal
/// condition number below [`MIN_RCOND`].
pub(crate) fn check_conditioning(what: &'static str, a: &Matrix) -> Result<(), ModelError> {
    if !a.iter().all(|v| v.is_finite()) {
        return Err(ModelError::Singular { what, rcond: f64::NAN });
    }
    let sv = a.singular_values();
    let max = sv.max();
    let min = sv.min();
    let rcond = if max > 0.0 { min / max } else { 0.0 };
    if rcond < MIN_RCOND { Err(ModelError::Singular { what, rcond }) } else { Ok(()) }
}
