//! `LiftEnv`: the step-by-step trial behind `limb_mpc.gym.LegLiftEnv`.

use limb_sim::{LiftEnv, TrialConfig};
use numpy::{PyArray1, PyArray3, PyArrayMethods};
use pyo3::prelude::*;

use crate::errors::Result;
use pyo3::types::PyDict;

use std::sync::Mutex;

use crate::convert::{Int, count, guard, lock, to_py, vec_in};

/// A trial one controller tick at a time (1/3 s of simulated time at 1 kHz
/// per step). `LiftEnv(config=None)` takes a `TrialConfig` dict, builds the
/// world and places the leg at the start pose (releasing the GIL).
/// Usable from any thread; calls on one environment are serialised.
#[pyclass(name = "LiftEnv", module = "limb_mpc._core", frozen)]
pub struct PyLiftEnv {
    inner: Mutex<LiftEnv>,
}

#[pymethods]
impl PyLiftEnv {
    #[new]
    #[pyo3(signature = (config=None, preset=None))]
    fn new(py: Python<'_>, config: Option<&Bound<'_, PyAny>>, preset: Option<&str>) -> Result<Self> {
        let cfg: TrialConfig = crate::sim::trial_config(py, config, preset)?;
        let inner = guard(py, || py.detach(|| LiftEnv::new(cfg)))?;
        Ok(Self { inner: Mutex::new(inner) })
    }

    /// The observation (16,): `q_rad` (2), `goal_rad` (2), `contact_m` (4),
    /// `x_eq_m` (4), `force_n` (4).
    fn observation<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_vec(py, lock(py, "LiftEnv", &self.inner)?.observation().to_vec()))
    }

    /// The safety terms of the current state (a dict of 2-lists).
    fn safety<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyAny>> {
        Ok(to_py(py, &lock(py, "LiftEnv", &self.inner)?.safety())?)
    }

    /// Apply `action` (4,) (the change of both equilibrium positions, m,
    /// clipped to the step limits) and advance one tick. Returns a dict:
    /// `observation`, `reward`, `terms`, `safety`, `applied_action_m`,
    /// `terminated`, `truncated`, `goal_reached`, `violation` (the first safety
    /// event's kind, as text) and `events` (every safety event, as dicts).
    fn step<'py>(&self, py: Python<'py>, action: &Bound<'py, PyAny>) -> Result<Bound<'py, PyDict>> {
        let a = vec_in(py, "action", action, Some(4))?;
        let r = {
            let mut guarded = lock(py, "LiftEnv", &self.inner)?;
            let env: &mut LiftEnv = &mut guarded;
            guard(py, || py.detach(|| env.step([a[0], a[1], a[2], a[3]])))?
        };
        let d = PyDict::new(py);
        d.set_item("observation", PyArray1::from_vec(py, r.observation.to_vec()))?;
        d.set_item("reward", r.reward)?;
        d.set_item("terms", to_py(py, &r.terms)?)?;
        d.set_item("safety", to_py(py, &r.safety)?)?;
        d.set_item("applied_action_m", PyArray1::from_slice(py, &r.applied_action_m))?;
        d.set_item("terminated", r.terminated)?;
        d.set_item("truncated", r.truncated)?;
        d.set_item("goal_reached", r.goal_reached)?;
        d.set_item("violation", r.violation.map(|v| format!("{v:?}")))?;
        d.set_item("events", to_py(py, &r.events)?)?;
        Ok(d)
    }

    /// An RGB picture `(height, width, 3)` uint8 of platform, leg, effectors,
    /// equilibrium positions (red) and, with `goal=True`, the goal pose (green).
    #[pyo3(signature = (width=Int(Some(480)), height=Int(Some(360)), goal=true))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        width: Int,
        height: Int,
        goal: bool,
    ) -> Result<Bound<'py, PyArray3<u8>>> {
        let width = count(py, "width", width, 1 << 16)?;
        let height = count(py, "height", height, 1 << 16)?;
        let env = lock(py, "LiftEnv", &self.inner)?;
        let g = goal.then_some(env.config().goal_rad);
        let img = guard(py, || limb_sim::render::render(env.world(), width, height, g))?;
        let flat = PyArray1::from_vec(py, img.rgb);
        Ok(flat.reshape([img.height, img.width, 3])?)
    }

    /// The episode's `TrialConfig` as a dict.
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyAny>> {
        Ok(to_py(py, lock(py, "LiftEnv", &self.inner)?.config())?)
    }

    /// Ticks since the reset.
    #[getter]
    fn ticks(&self, py: Python<'_>) -> Result<usize> {
        Ok(lock(py, "LiftEnv", &self.inner)?.ticks())
    }

    /// Ticks after which the episode is truncated (`timeout_s` x control rate).
    #[getter]
    fn max_ticks(&self, py: Python<'_>) -> Result<usize> {
        Ok(lock(py, "LiftEnv", &self.inner)?.max_ticks())
    }

    fn __repr__(&self) -> String {
        match self.inner.try_lock() {
            Ok(env) => format!("LiftEnv(goal_rad={:?}, ticks={})", env.config().goal_rad, env.ticks()),
            Err(_) => "LiftEnv(busy)".to_string(),
        }
    }
}

/// The layout of the environment's observation vector
/// (`limb_sim::Observation::LAYOUT`): a dict of field name to `(start,
/// end, bound)`, in order.
#[pyfunction]
pub fn observation_layout<'py>(py: Python<'py>) -> Result<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for f in limb_sim::Observation::LAYOUT {
        d.set_item(f.name, (f.start, f.end, f.bound))?;
    }
    Ok(d)
}

/// The paper's three effector settings (`limb_sim::Stiffness`): a dict of
/// `"low"`, `"medium"`, `"high"` to `(K N/m, D N s/m)`.
#[pyfunction]
pub fn stiffness_presets<'py>(py: Python<'py>) -> Result<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for s in [limb_sim::Stiffness::Low, limb_sim::Stiffness::Medium, limb_sim::Stiffness::High] {
        let name =
            serde_json::to_value(s).ok().and_then(|v| v.as_str().map(str::to_owned)).unwrap_or_default();
        d.set_item(name, s.values())?;
    }
    Ok(d)
}

/// The trials of a study (a study dict or TOML path, as in
/// `examples/studies/`): a list of dicts with `study`, `id`, `goal_label`,
/// `factor`, `stiffness` and `config` (a `TrialConfig` dict for `run_trial`).
#[pyfunction]
#[pyo3(signature = (study, preset=None))]
pub fn study_trials<'py>(
    py: Python<'py>,
    study: &Bound<'py, PyAny>,
    preset: Option<&str>,
) -> Result<Bound<'py, PyAny>> {
    let s = crate::sim::study_file(py, study, preset)?;
    Ok(to_py(py, &s.trials())?)
}

/// The full `TrialConfig` of a dict (None: the defaults), every default
/// filled in, validated: ConfigError on unknown keys or bad values.
#[pyfunction]
#[pyo3(signature = (config=None, preset=None))]
pub fn trial_config<'py>(
    py: Python<'py>,
    config: Option<&Bound<'py, PyAny>>,
    preset: Option<&str>,
) -> Result<Bound<'py, PyAny>> {
    let cfg: TrialConfig = crate::sim::trial_config(py, config, preset)?;
    cfg.validate()?;
    Ok(to_py(py, &cfg)?)
}
