//! Errors of the simulator.

use limb_model::ModelError;
use limb_mpc::MpcError;
use thiserror::Error;

/// Everything that can go wrong building or running a simulation.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimError {
    /// A configuration value is out of range; `field` names it.
    #[error("invalid configuration `{field}`: {reason}")]
    Config {
        /// Dotted path of the offending field.
        field: String,
        /// Why it was rejected.
        reason: String,
    },
    /// A configuration file could not be read or parsed (unknown keys included).
    #[error("cannot read configuration: {0}")]
    Parse(String),
    /// The world reached a state the simulator cannot continue from.
    #[error("simulation failed: {0}")]
    Simulation(String),
    /// The limb model rejected something.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The controller rejected something.
    #[error(transparent)]
    Controller(#[from] MpcError),
    /// The caller asked the run to stop (`run_trial_until`, `run_missing_until`).
    #[error("interrupted")]
    Interrupted,
    /// Writing results failed.
    #[error("i/o error: {0}")]
    Io(String),
}

pub(crate) fn config_err(field: impl Into<String>, reason: impl Into<String>) -> SimError {
    SimError::Config { field: field.into(), reason: reason.into() }
}
