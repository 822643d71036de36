//! Studies from Python: `evaluate` (a study run through the resumable
//! store), `read_records` and `assess` (what an evaluation counts of one
//! record).

use limb_sim::study::{StudyFile, run_missing_until};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{Int, count, interruptible, read_text, to_json, to_py};
use crate::errors::Result;
use crate::sim::preset_arg;

/// A study from a dict or a TOML path, validated, on top of `preset` (None:
/// the study's own).
pub(crate) fn study_file(
    py: Python<'_>,
    study: &Bound<'_, PyAny>,
    preset: Option<&str>,
) -> Result<StudyFile> {
    let preset = preset_arg(preset)?;
    let doc = if study.is_instance_of::<pyo3::types::PyString>() {
        let path: String = study.extract()?;
        let text = read_text(py, &path)?;
        limb_sim::parse::toml_value(&text)?
    } else {
        if !study.is_instance_of::<PyDict>() {
            return Err(
                pyo3::exceptions::PyTypeError::new_err("`study` must be a dict or a TOML path").into()
            );
        }
        to_json(py, study, "")?
    };
    Ok(StudyFile::from_value_with_preset(doc, preset)?)
}

/// Run a study (a study dict or TOML path, as in examples/studies/),
/// resumable through `out/trials.jsonl`; returns the records run by this
/// call as dicts. Releases the GIL.
#[pyfunction]
#[pyo3(signature = (study, out, threads=Int(Some(1)), preset=None))]
pub fn evaluate<'py>(
    py: Python<'py>,
    study: &Bound<'py, PyAny>,
    out: &str,
    threads: Int,
    preset: Option<&str>,
) -> Result<Bound<'py, PyAny>> {
    let threads = count(py, "threads", threads, limb_sim::study::MAX_THREADS)?;
    let s = study_file(py, study, preset)?;
    let trials = s.trials();
    let jsonl = std::path::Path::new(out).join("trials.jsonl");
    let records = interruptible(py, |stop| run_missing_until(&trials, &jsonl, threads, |_| {}, stop))?;
    Ok(to_py(py, &records?)?)
}

/// Every record of a study's `trials.jsonl` at `path`, as dicts of one
/// shape (`id`, `config`, ..., `summary` or `error`, the other None), old
/// files' `{"Ok": ...}` encoding read too (`limb_sim::study::read_records`).
#[pyfunction]
pub fn read_records<'py>(py: Python<'py>, path: &str) -> Result<Bound<'py, PyAny>> {
    let records = limb_sim::study::read_records(std::path::Path::new(path))?;
    Ok(to_py(py, &records)?)
}

/// What an evaluation counts of one record (`limb_sim::evaluation`).
#[derive(serde::Serialize)]
struct Assessment {
    harms: Vec<limb_sim::evaluation::Harm>,
    outcome: limb_sim::evaluation::Outcome,
    reachable: Option<bool>,
    caused_by_sensing: Option<bool>,
    fault: Option<limb_sim::evaluation::FaultVerdict>,
}

/// What [`assess`] reads of a record: the same in a study's records and a
/// sweep's (other keys are left alone).
#[derive(serde::Deserialize)]
struct Assessed {
    config: limb_sim::TrialConfig,
    summary: Option<limb_sim::TrialSummary>,
    #[serde(default)]
    error: Option<String>,
}

/// What an evaluation counts of one record (a dict of `evaluate`,
/// `evaluate_in`, `read_records` or `sweep`), by the definitions every report uses
/// (`limb_sim::evaluation`): its harm events, its outcome, whether its
/// task was reachable for the true body, whether the sensing caused its
/// safety stop, and for a trial with injected faults the fault study's
/// verdict.
#[pyfunction]
pub fn assess<'py>(py: Python<'py>, record: &Bound<'py, PyAny>) -> Result<Bound<'py, PyAny>> {
    if !record.is_instance_of::<PyDict>() {
        return Err(pyo3::exceptions::PyTypeError::new_err(format!(
            "record: expected a dict, got {}",
            record.get_type().name()?
        ))
        .into());
    }
    let r: Assessed = crate::convert::from_value(to_json(py, record, "record")?)?;
    let cfg = &r.config;
    let summary = r.summary.as_ref();
    let error = r.error.as_deref().unwrap_or("no summary");
    let a = Assessment {
        harms: summary.map(|s| limb_sim::evaluation::harms(cfg, s)).unwrap_or_default(),
        outcome: limb_sim::evaluation::Outcome::of(cfg, summary.ok_or(error)),
        reachable: limb_sim::evaluation::reachable(cfg, summary),
        caused_by_sensing: summary.and_then(limb_sim::evaluation::caused_by_sensing),
        fault: summary
            .filter(|_| cfg.faults != limb_sim::Faults::default())
            .map(|s| limb_sim::evaluation::fault_verdict(cfg, s)),
    };
    Ok(to_py(py, &a)?)
}
