//! The record store from Python (`limb_sim::study::Store`): what
//! `limb_mpc.sweep` writes through, so that a sweep's records are a study's
//! (same file, key, lock, repair and fingerprint) and a re-run with the
//! same `out` runs only what is missing. `record_trial` runs one trial
//! into its record line (in a sweep's worker process); `RecordStore`
//! holds the file open and appends the lines.

use std::sync::Mutex;

use limb_sim::study::{Store, StudyTrial, TrialRecord};
use limb_sim::{SimError, Stiffness, TrialConfig};
use pyo3::prelude::*;

use crate::convert::{config_err, interruptible, lock, to_py};
use crate::errors::Result;

/// The trial of a sweep's config: study `study`, id `id`, the config dict
/// on top of `preset` (as `run_trial`'s).
fn sweep_trial(
    py: Python<'_>,
    config: &Bound<'_, PyAny>,
    id: &str,
    study: &str,
    preset: Option<&str>,
) -> Result<StudyTrial> {
    let cfg: TrialConfig = crate::sim::trial_config(py, Some(config), preset, None)?;
    cfg.validate()?;
    let values = (cfg.stiffness_n_per_m, cfg.damping_ns_per_m);
    let stiffness =
        [Stiffness::Low, Stiffness::Medium, Stiffness::High].into_iter().find(|s| s.values() == values);
    Ok(StudyTrial {
        study: study.to_string(),
        id: id.to_string(),
        goal_label: None,
        factor: None,
        stiffness,
        preset: crate::sim::preset_arg(preset)?.unwrap_or_default(),
        config: cfg,
        person: None,
    })
}

/// Run one trial (a config dict, as for `run_trial`) as trial `id` of the
/// study `study`, and return its record as a JSON line (what
/// `RecordStore.append` takes): its metrics, or the error it ended in.
/// A config that cannot be read raises (`TypeError`, `ConfigError`), as
/// `run_trial` does; Ctrl-C interrupts it.
#[pyfunction]
#[pyo3(signature = (config, id, study="sweep", preset=None))]
pub fn record_trial(
    py: Python<'_>,
    config: &Bound<'_, PyAny>,
    id: &str,
    study: &str,
    preset: Option<&str>,
) -> Result<String> {
    let trial = sweep_trial(py, config, id, study, preset)?;
    let key = trial.key()?;
    let start = std::time::Instant::now();
    let ran = interruptible(py, |stop| limb_sim::run_trial_until(&trial.config, stop))?;
    let (summary, refused) = match ran {
        Ok(r) => (Ok(r.summary), false),
        Err(SimError::Interrupted) => return Err(SimError::Interrupted.into()),
        Err(e) => (Err(e.to_string()), e.is_refusal()),
    };
    let rec = TrialRecord::of_this_build(trial, key, summary, refused, start.elapsed().as_secs_f64(), "");
    Ok(serde_json::to_string(&rec).map_err(|e| SimError::Simulation(format!("a record: {e}")))?)
}

/// A study's record file, `trials.jsonl` in the folder `out`, open to add
/// records: `RecordStore(out)`. While it is open no other run may write
/// the file (a second open raises `SimulationError`); opening it sets torn and
/// unreadable lines aside (to `trials.jsonl.rejected`). Use it as a
/// context manager, or `close()` it.
#[pyclass(name = "RecordStore", module = "limb_mpc._core", frozen)]
pub struct PyRecordStore {
    store: Mutex<Option<Store>>,
    path: String,
}

impl PyRecordStore {
    fn with<T>(&self, py: Python<'_>, f: impl FnOnce(&Store) -> Result<T>) -> Result<T> {
        let guard = lock(py, "RecordStore", &self.store)?;
        match guard.as_ref() {
            Some(s) => f(s),
            None => Err(config_err(py, format!("RecordStore({:?}) is closed", self.path))),
        }
    }
}

#[pymethods]
impl PyRecordStore {
    #[new]
    fn new(out: &str) -> Result<Self> {
        let jsonl = std::path::Path::new(out).join("trials.jsonl");
        let store = Store::open(&jsonl, "", |_, _| {})?;
        Ok(Self { store: Mutex::new(Some(store)), path: jsonl.display().to_string() })
    }

    /// The record key of a config dict as trial `id` of `study` (on top of
    /// `preset`): the key a study's record of that trial has.
    #[pyo3(signature = (config, id, study="sweep", preset=None))]
    fn key(
        &self,
        py: Python<'_>,
        config: &Bound<'_, PyAny>,
        id: &str,
        study: &str,
        preset: Option<&str>,
    ) -> Result<String> {
        Ok(sweep_trial(py, config, id, study, preset)?.key()?)
    }

    /// The current record of `key` (this build's, with metrics or a
    /// refusal) the file held when it was opened, as `read_records` gives
    /// it; None if it has none.
    fn get<'py>(&self, py: Python<'py>, key: &str) -> Result<Option<Bound<'py, PyAny>>> {
        self.with(py, |s| Ok(s.get(key).map(|r| to_py(py, r)).transpose()?))
    }

    /// Append a record line (from `record_trial`) and hand it to the disk.
    /// A line that is not a record of this build is refused
    /// (`ConfigError`).
    fn append(&self, py: Python<'_>, line: &str) -> Result<()> {
        let rec: TrialRecord = serde_json::from_str(line)
            .map_err(|e| config_err::<crate::errors::Error, _>(py, format!("line: {e}")))?;
        if rec.fingerprint != limb_sim::study::FINGERPRINT {
            return Err(config_err(
                py,
                format!(
                    "line: a record of build {:?}, not of this build {:?}",
                    rec.fingerprint,
                    limb_sim::study::FINGERPRINT
                ),
            ));
        }
        self.with(py, |s| Ok(s.append(&rec)?))
    }

    /// Release the file (its lock); further calls raise.
    fn close(&self, py: Python<'_>) -> Result<()> {
        lock(py, "RecordStore", &self.store)?.take();
        Ok(())
    }

    fn __enter__(slf: Py<Self>) -> Py<Self> {
        slf
    }

    #[pyo3(signature = (*_args))]
    fn __exit__(&self, py: Python<'_>, _args: &Bound<'_, pyo3::types::PyTuple>) -> Result<bool> {
        self.close(py)?;
        Ok(false)
    }

    /// The record file's path.
    #[getter]
    fn path(&self) -> String {
        self.path.clone()
    }

    fn __repr__(&self) -> String {
        format!("RecordStore({:?})", self.path)
    }
}
