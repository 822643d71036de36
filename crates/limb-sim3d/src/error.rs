//! Errors of the 3D world.

use limb_model::ModelError;
use limb_mpc::MpcError;
use thiserror::Error;

/// Everything that can go wrong building or running the 3D world.
#[derive(Debug, Clone, Error)]
pub enum Sim3dError {
    /// A configuration value is out of range; `field` names it.
    #[error("invalid configuration `{field}`: {reason}")]
    Config {
        /// Dotted path of the offending field.
        field: String,
        /// Why it was rejected.
        reason: String,
    },
    /// The world reached a state the simulator cannot continue from.
    #[error("simulation failed: {0}")]
    Simulation(String),
    /// The limb model rejected something.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The controller rejected something.
    #[error(transparent)]
    Controller(#[from] MpcError),
}

/// A [`Sim3dError::Config`] for `field`.
pub(crate) fn config_err(field: &str, reason: impl Into<String>) -> Sim3dError {
    Sim3dError::Config { field: field.into(), reason: reason.into() }
}
