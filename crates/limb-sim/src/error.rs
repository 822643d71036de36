//! Errors of the simulator.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use limb_model::ModelError;
use limb_mpc::MpcError;
use thiserror::Error;

/// Everything that can go wrong building or running a simulation.
#[derive(Debug, Clone, Error)]
pub enum SimError {
    /// A configuration value is out of range; `field` names it.
    #[error("invalid configuration `{field}`: {reason}")]
    Config {
        /// Dotted path of the offending field.
        field: String,
        /// Why it was rejected.
        reason: String,
    },
    /// A configuration document could not be read (bad syntax, a wrong
    /// type, an unknown or missing key).
    #[error("cannot read configuration: {0}")]
    Parse(#[from] ParseError),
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
    /// Reading or writing a file failed.
    #[error("i/o error: {}: {source}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// What the operating system said.
        #[source]
        source: Arc<std::io::Error>,
    },
    /// Another run holds the lock of a record file.
    #[error("i/o error: {}: another run is writing this record file (its lock {} is held)", path.display(), lock.display())]
    Locked {
        /// The record file.
        path: PathBuf,
        /// Its lock file.
        lock: PathBuf,
    },
    /// The worker threads of a study could not be started.
    #[error("cannot start the study's worker threads: {source}")]
    Threads {
        /// Rayon's error.
        #[source]
        source: Arc<rayon::ThreadPoolBuildError>,
    },
    /// A value could not be written as JSON or TOML.
    #[error("cannot encode {what}: {source}")]
    Encode {
        /// What was being written.
        what: &'static str,
        /// The encoder's error.
        #[source]
        source: Arc<dyn std::error::Error + Send + Sync>,
    },
}

impl SimError {
    /// Whether the error refuses the trial's configuration itself (a value
    /// out of range, an unreadable document, a model or controller
    /// parameter rejected): running it again gives the same error. A world
    /// that failed, a file, a lock or an interruption are not.
    pub fn is_refusal(&self) -> bool {
        let model = |e: &ModelError| {
            matches!(e, ModelError::InvalidParameter { .. } | ModelError::DimensionMismatch { .. })
        };
        match self {
            Self::Config { .. } | Self::Parse(_) => true,
            Self::Model(e) => model(e),
            Self::Controller(MpcError::InvalidParameter { .. }) => true,
            Self::Controller(MpcError::Model(e)) => model(e),
            _ => false,
        }
    }
}

/// What kind of mistake a configuration document holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParseErrorKind {
    /// Not TOML or JSON at all (or trailing text after the document).
    Syntax,
    /// A value of the wrong type (a string for a number, ...): Python's
    /// `TypeError`.
    WrongType,
    /// A key the structure does not have.
    UnknownKey,
    /// A required key is absent.
    MissingKey,
    /// Any other value the structure rejects (a wrong array length, an
    /// unknown enum variant).
    Invalid,
}

/// Why a configuration document could not be read, and where.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("{}{message}", if path.is_empty() { String::new() } else { format!("`{path}`: ") })]
pub struct ParseError {
    /// Dotted path of the field where reading failed (`mpc.beta[1]`), empty
    /// for the document itself.
    pub path: String,
    /// What kind of mistake.
    pub kind: ParseErrorKind,
    /// The parser's message.
    pub message: String,
}

impl ParseError {
    /// A deserializer's error `message` at `path`, its kind read from the
    /// message serde writes for each (`invalid type`, `unknown field`,
    /// `missing field`).
    pub fn data(path: impl Into<String>, message: impl Into<String>) -> Self {
        let message = message.into();
        let kind = if message.starts_with("invalid type") {
            ParseErrorKind::WrongType
        } else if message.starts_with("unknown field") {
            ParseErrorKind::UnknownKey
        } else if message.starts_with("missing field") {
            ParseErrorKind::MissingKey
        } else {
            ParseErrorKind::Invalid
        };
        let path = path.into();
        Self { path: if path == "." { String::new() } else { path }, kind, message }
    }

    /// A syntax error of the document.
    pub fn syntax(message: impl Into<String>) -> Self {
        Self { path: String::new(), kind: ParseErrorKind::Syntax, message: message.into() }
    }
}

impl From<limb_model::check::Invalid> for SimError {
    fn from(e: limb_model::check::Invalid) -> Self {
        SimError::Config { field: e.field, reason: e.reason }
    }
}

pub(crate) fn config_err(field: impl Into<String>, reason: impl Into<String>) -> SimError {
    SimError::Config { field: field.into(), reason: reason.into() }
}

/// An i/o error on `path`, keeping the operating system's error.
pub(crate) fn io_err(path: &Path) -> impl Fn(std::io::Error) -> SimError + Copy + '_ {
    move |e| SimError::Io { path: path.to_path_buf(), source: Arc::new(e) }
}

/// An encoding error writing `what`.
pub(crate) fn encode_err<E: std::error::Error + Send + Sync + 'static>(
    what: &'static str,
) -> impl Fn(E) -> SimError + Copy {
    move |e| SimError::Encode { what, source: Arc::new(e) }
}
