//! The planar studies' results page (docs/results.md), written from the
//! records `limb_sim::study` keeps: the paper's Table I and Fig. 4 beside
//! what the paper reports (`limb_sim::paper`), the platform heights, every
//! failure and every deviation from the paper, the population of bodies,
//! the fault study, the other limbs, the same studies in other worlds and
//! the 3D studies' section ([`crate::spatial::section`]); the plots the
//! page shows ([`results_page`] draws them beside it); and the README's
//! headline table ([`refresh_headline`]).
//!
//! Every number on the page is computed from the records, read from the
//! configuration structs, or read from `limb_sim::paper`; nothing measured
//! is typed in.

mod deviations;
mod faults;
mod goals;
mod headline;
mod limbs;
mod plot;
mod population;
pub mod records;
mod table_i;
mod worlds;

use std::path::Path;

use minijinja::context;

use limb_sim::study::TrialRecord;

pub use headline::refresh_headline;
pub use limbs::LIMB_STUDIES;
pub use population::STUDIES as POPULATION_STUDIES;

use crate::ReportError;
use crate::templates::render;

/// Where the page reads what it reports besides the reported studies'
/// records: each a folder or file a study writes; one that is not there
/// leaves its section out (or its column `-`).
#[derive(Debug, Clone, Copy)]
pub struct Sources<'a> {
    /// The reported studies' folder (`evaluate --out`): the wall times of
    /// their whole runs (`run-<preset>.json`, `run-recommended-population+population_id.json`).
    pub runs: &'a Path,
    /// The cross-world records (`examples/python/cross_world.py`), one
    /// folder per world and sensing: the "Worlds" section.
    pub worlds: &'a Path,
    /// The 3D studies' records (`examples/study3d`): the "Three
    /// dimensions" section.
    pub study3d: &'a Path,
    /// The population studies run with the supervisor observing only
    /// (`evaluate --study population --unsupervised`): their needless stops.
    pub unsupervised_population: &'a Path,
    /// The population studies run with exact sensing (`evaluate --study
    /// population --exact-sensing`): the stops the sensing changes.
    pub exact_population: &'a Path,
}

/// The results page for `records` (this build's records of the reported
/// studies, in report order: see `limb_sim::study`), with what `sources`
/// hold beside them; the plots it shows (`fig4_goals*.png`,
/// `population.png`) are drawn into `docs`, the folder the page is to be
/// written to (its images are linked relative to it).
///
/// ```
/// use limb_report::planar::{Sources, results_page};
///
/// let dir = std::env::temp_dir().join("limb-report-doc-example");
/// let none = dir.join("none");
/// let sources = Sources {
///     runs: &none,
///     worlds: &none,
///     study3d: &none,
///     unsupervised_population: &none,
///     exact_population: &none,
/// };
/// // No records: the page says what it is and what each preset sets.
/// let page = results_page(&[], &sources, &dir)?;
/// assert!(page.starts_with("# Results: the paper's evaluation in this simulator"));
/// assert!(page.contains("## The presets") && !page.contains("## Table I"));
/// # Ok::<(), limb_report::ReportError>(())
/// ```
pub fn results_page(
    records: &[TrialRecord],
    sources: &Sources<'_>,
    docs: &Path,
) -> Result<String, ReportError> {
    std::fs::create_dir_all(docs)
        .map_err(|source| ReportError::Io { path: docs.display().to_string(), source })?;
    let ps = records::presets(records);
    let mut walls = Vec::new();
    for p in &ps {
        if let Some(v) = records::run_file(&sources.runs.join(format!("run-{}.json", p.name())))? {
            walls.push(context! {
                preset => p.name(),
                trials => v["trials"].to_string(),
                threads => v["threads"].to_string(),
                wall => format!("{:.1}", v["wall_s"].as_f64().unwrap_or(f64::NAN)),
            });
        }
    }
    let mut md = render(
        "planar/header.md",
        context! {
            records => sources.runs.join("trials.jsonl").display().to_string(),
            presets => ps.iter().map(|p| p.name()).collect::<Vec<_>>(),
            build => limb_sim::study::FINGERPRINT,
            walls => walls,
            machine => records::machine(),
        },
    )?;
    md += &deviations::presets_section()?;
    md += &table_i::table_i(records, &ps)?;
    md += &table_i::table_i_30(records, &ps)?;
    md += &goals::goal_study(records, &ps, docs)?;
    md += &goals::platform(records, &ps)?;
    md += &deviations::failures(records)?;
    md += &deviations::deviations(records, &ps)?;
    md += &population::population(records, sources, docs)?;
    md += &faults::faults_section(records)?;
    md += &limbs::limbs_section(records, &ps)?;
    md += &worlds::worlds_section(sources.worlds)?;
    md += &spatial_section(sources.study3d)?;
    Ok(md)
}

/// The 3D studies' section ([`crate::spatial::section`]) of the records at
/// `path` and, beside them, the same studies run in MuJoCo when run
/// (no records at `path`: no section).
fn spatial_section(path: &Path) -> Result<String, ReportError> {
    if !path.exists() {
        return Ok(String::new());
    }
    let mujoco = path.with_file_name(crate::spatial::MUJOCO_RECORDS);
    let other = limb_sim3d::records::records_if_any(&mujoco)?;
    let ours = limb_sim3d::records::read_records(path)?;
    let section = crate::spatial::section(&ours, path, other.as_deref().map(|o| (o, mujoco.as_path())))?;
    Ok(format!("\n{section}"))
}
