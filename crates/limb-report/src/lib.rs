//! # limb-report
//!
//! The studies' pages, written from their records: every number on them
//! counted from the records the studies wrote, nothing typed in. A page
//! defines no trial, so this crate is in no build's fingerprint
//! (`limb_fingerprint`): a page written differently reads the same
//! records, and its presentation never asks for a study to be run again.
//!
//! - [`spatial`]: the 3D studies' results page, the 3D tuning set's page,
//!   and their section of the project's results page.
//! - [`ReportError`]: a page that could not be read, filled or written.
//!
//! The pages' prose is in templates (`templates/`, MiniJinja), filled
//! from the values each page's code counts from the records.

pub mod spatial;
mod templates;

/// A page that could not be read, filled or written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// Reading or writing the file at `path` failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// A page's template could not be filled (a template or its values
    /// out of step: a fault of this crate, which its tests render).
    #[error("template {name}: {reason}")]
    Template {
        /// The template.
        name: String,
        /// Why.
        reason: String,
    },
}
