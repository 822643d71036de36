//! Cartesian stiffness of the end effectors.

use nalgebra::Matrix2;
use serde::{Deserialize, Serialize};

use crate::error::ModelError;
use crate::{DIM, Matrix};

/// One symmetric positive-definite 2x2 stiffness matrix per end effector,
/// N/m (`K_i` in Eq. 3). [`Stiffness::matrix`] assembles the block-diagonal
/// `nd x nd` matrix `K` of Eq. 6.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stiffness {
    /// `K_i`, one per contact, N/m.
    pub blocks: Vec<Matrix2<f64>>,
}

/// Nominal effector stiffness of the paper, N/m (Section IV-C: `K = 1000 I`).
pub const NOMINAL_STIFFNESS_N_PER_M: f64 = 1000.0;

impl Stiffness {
    /// `n` isotropic effectors, `K_i = k I` with `k` in N/m.
    pub fn isotropic(n: usize, k_n_per_m: f64) -> Result<Self, ModelError> {
        let s = Self { blocks: vec![Matrix2::identity() * k_n_per_m; n] };
        s.validate()?;
        Ok(s)
    }

    /// Number of effectors.
    pub fn len(&self) -> usize {
        self.blocks.len()
    }

    /// True when there is no effector.
    pub fn is_empty(&self) -> bool {
        self.blocks.is_empty()
    }

    /// Each block must be finite, symmetric and positive definite.
    pub fn validate(&self) -> Result<(), ModelError> {
        for (i, k) in self.blocks.iter().enumerate() {
            // The field's name is built only for an error: this runs on
            // every linearisation.
            let field = || format!("stiffness.blocks[{i}]");
            if !k.iter().all(|v| v.is_finite()) {
                return Err(ModelError::InvalidParameter { field: field(), reason: "must be finite".into() });
            }
            let scale = k.abs().max().max(f64::MIN_POSITIVE);
            if (k[(0, 1)] - k[(1, 0)]).abs() > 1e-9 * scale {
                return Err(ModelError::InvalidParameter {
                    field: field(),
                    reason: "must be symmetric".into(),
                });
            }
            // A symmetric 2x2 matrix is positive definite iff its leading
            // principal minors are positive.
            if !(k[(0, 0)] > 0.0 && k.determinant() > 0.0) {
                return Err(ModelError::InvalidParameter {
                    field: field(),
                    reason: format!("must be positive definite, got {k}"),
                });
            }
        }
        Ok(())
    }

    /// Block-diagonal `K`, `nd x nd` (Eq. 6).
    pub fn matrix(&self) -> Matrix {
        let n = self.blocks.len();
        let mut out = Matrix::zeros(n * DIM, n * DIM);
        for (i, k) in self.blocks.iter().enumerate() {
            out.fixed_view_mut::<2, 2>(i * DIM, i * DIM).copy_from(k);
        }
        out
    }

    /// Block-diagonal compliance `K^-1`, `nd x nd`.
    pub fn compliance(&self) -> Result<Matrix, ModelError> {
        let n = self.blocks.len();
        let mut out = Matrix::zeros(n * DIM, n * DIM);
        for (i, k) in self.blocks.iter().enumerate() {
            let inv = k.try_inverse().ok_or(ModelError::Singular { what: "stiffness block", rcond: 0.0 })?;
            out.fixed_view_mut::<2, 2>(i * DIM, i * DIM).copy_from(&inv);
        }
        Ok(out)
    }
}
