//! Errors of the limb model.

use thiserror::Error;

/// Everything that can go wrong in the limb model. Every public function that
/// takes user input returns `Result<_, ModelError>`; none panics.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelError {
    /// A parameter is out of its valid range; `field` names it
    /// (for example `links[1].mass_kg`).
    #[error("invalid parameter `{field}`: {reason}")]
    InvalidParameter {
        /// Dotted path of the offending field.
        field: String,
        /// Why it was rejected.
        reason: String,
    },
    /// A vector or matrix has the wrong size.
    #[error("dimension mismatch for `{what}`: expected {expected}, got {got}")]
    DimensionMismatch {
        /// Which argument.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// An input contains NaN or an infinity.
    #[error("`{what}` contains a non-finite value")]
    NonFinite {
        /// Which argument.
        what: &'static str,
    },
    /// A matrix that must be inverted is singular or badly conditioned.
    #[error("{what} is singular or badly conditioned (reciprocal condition number {rcond:e})")]
    Singular {
        /// Which matrix.
        what: &'static str,
        /// Ratio of smallest to largest singular value.
        rcond: f64,
    },
    /// Newton's method for the quasistatic equilibrium did not converge.
    #[error("equilibrium solver did not converge after {iterations} iterations (residual {residual:e} N m)")]
    NotConverged {
        /// Iterations performed.
        iterations: usize,
        /// Norm of the torque residual at the last iterate, N m.
        residual: f64,
    },
    /// The limb cannot be held with forces normal to its surface.
    #[error("no normal-only support exists: {reason}")]
    NoSupport {
        /// Why.
        reason: String,
    },
}

impl From<crate::check::Invalid> for ModelError {
    fn from(e: crate::check::Invalid) -> Self {
        ModelError::InvalidParameter { field: e.field, reason: e.reason }
    }
}

/// Return an error if any entry of `values` is NaN or infinite.
pub(crate) fn check_finite<'a>(
    what: &'static str,
    values: impl IntoIterator<Item = &'a f64>,
) -> Result<(), ModelError> {
    if values.into_iter().all(|v| v.is_finite()) { Ok(()) } else { Err(ModelError::NonFinite { what }) }
}

/// Return an error unless `got == expected`.
pub(crate) fn check_len(what: &'static str, expected: usize, got: usize) -> Result<(), ModelError> {
    if expected == got { Ok(()) } else { Err(ModelError::DimensionMismatch { what, expected, got }) }
}
