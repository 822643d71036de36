//! Errors of the controller.

use limb_model::ModelError;
use thiserror::Error;

/// Everything that can go wrong in the controller. A QP that cannot be
/// solved is **not** an error: [`crate::Controller::step`] then returns a
/// safe command with a [`crate::StepStatus`] that says what happened.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MpcError {
    /// A parameter is out of range; `field` names it.
    #[error("invalid parameter `{field}`: {reason}")]
    InvalidParameter {
        /// Dotted path of the offending field.
        field: String,
        /// Why it was rejected.
        reason: String,
    },
    /// A state vector is malformed (wrong size, NaN, infinite).
    #[error("invalid state `{what}`: {reason}")]
    InvalidState {
        /// Which input.
        what: &'static str,
        /// Why it was rejected.
        reason: String,
    },
    /// The limb model rejected the state or could not be linearised.
    #[error(transparent)]
    Model(#[from] ModelError),
}

impl From<limb_model::check::Invalid> for MpcError {
    fn from(e: limb_model::check::Invalid) -> Self {
        MpcError::InvalidParameter { field: e.field, reason: e.reason }
    }
}

/// Return an error unless `v` has length `len` and is finite.
pub(crate) fn check_vec(what: &'static str, v: &crate::Vector, len: usize) -> Result<(), MpcError> {
    if v.len() != len {
        return Err(MpcError::InvalidState {
            what,
            reason: format!("expected length {len}, got {}", v.len()),
        });
    }
    if !v.iter().all(|x| x.is_finite()) {
        return Err(MpcError::InvalidState { what, reason: "contains NaN or an infinity".into() });
    }
    Ok(())
}
