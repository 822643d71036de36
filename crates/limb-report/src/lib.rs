//! # limb-report
//!
//! The studies' pages, written from their records: every number on them
//! counted from the records the studies wrote, nothing typed in. A page
//! defines no trial, so this crate is in no build's fingerprint
//! (`limb_fingerprint`): a page written differently reads the same
//! records, and its presentation never asks for a study to be run again.
//!
//! - [`planar`]: the planar studies' results page (the paper's
//!   evaluation, the population, the faults, the other limbs, the worlds)
//!   with its plots, and the README's headline table.
//! - [`plot`]: the plots' bundled font and legend style.
//! - [`spatial`]: the 3D studies' results page, the 3D tuning set's page,
//!   and their section of the project's results page.
//! - [`tuning`]: the tuning pages, how the measured settings and limits
//!   were chosen.
//! - [`ReportError`]: a page that could not be read, filled or written.
//!
//! The pages' prose is in templates (`templates/`, MiniJinja), filled
//! from the values each page's code counts from the records.

pub mod planar;
pub mod plot;
pub mod spatial;
mod templates;
pub mod tuning;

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
    /// A study's records could not be read.
    #[error(transparent)]
    Records(#[from] limb_sim::SimError),
    /// The 3D studies' records could not be read.
    #[error(transparent)]
    SpatialRecords(#[from] limb_sim3d::Sim3dError),
    /// A study's run file (its wall time) at `path` is not JSON.
    #[error("{path}: {source}")]
    RunFile {
        /// The file.
        path: String,
        /// Why.
        source: serde_json::Error,
    },
    /// The file of the ranges a world's contact physics were drawn from
    /// (`contact_ranges.json`, written by `examples/python/cross_world.py`
    /// beside its records) at `path` is not what that script writes.
    #[error("{path}: {source}")]
    ContactRanges {
        /// The file.
        path: String,
        /// Why.
        source: serde_json::Error,
    },
    /// A plot could not be drawn into `path`.
    #[error("{path}: cannot draw the plot: {reason}")]
    Plot {
        /// The image.
        path: String,
        /// Why.
        reason: String,
    },
    /// The bundled font could not be registered with plotters.
    #[error("cannot load the bundled font")]
    Font,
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
