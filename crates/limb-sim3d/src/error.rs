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
    /// A records file holds a record another build ran (its code differs
    /// from this build's), which a report must not read as this build's.
    #[error(
        "{path}: the record of {trial} was run by build {found:?}, this is build {build}: run the study again before reporting it"
    )]
    OtherBuild {
        /// The records file.
        path: String,
        /// The first trial of another build.
        trial: String,
        /// The build that ran it (empty: a record from before records
        /// carried their build).
        found: String,
        /// This build ([`crate::fingerprint::FINGERPRINT`]).
        build: String,
    },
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
