//! `LiftEnv`: the step-by-step trial behind `limb_mpc.gym.LegLiftEnv`.

use limb_sim::{LiftEnv, TrialConfig};
use numpy::{PyArray1, PyArray3, PyArrayMethods};
use pyo3::prelude::*;

use crate::errors::Result;
use pyo3::types::PyDict;

use std::sync::Mutex;

use crate::convert::{Int, count, guard, lock, to_py, vec_in};

/// A trial one controller tick at a time (1/3 s of simulated time at 1 kHz
/// per step). `LiftEnv(config=None, preset=None, limb=None)` takes a
/// `TrialConfig` dict (on top of the limb's trial, as `run_trial`), builds
/// the world and places the limb at the start pose (releasing the GIL).
/// Usable from any thread; calls on one environment are serialised.
#[pyclass(name = "LiftEnv", module = "limb_mpc._core", frozen)]
pub struct PyLiftEnv {
    inner: Mutex<LiftEnv>,
}

#[pymethods]
impl PyLiftEnv {
    #[new]
    #[pyo3(signature = (config=None, preset=None, limb=None))]
    fn new(
        py: Python<'_>,
        config: Option<&Bound<'_, PyAny>>,
        preset: Option<&str>,
        limb: Option<&Bound<'_, PyAny>>,
    ) -> Result<Self> {
        let cfg: TrialConfig = crate::sim::trial_config(py, config, preset, limb)?;
        let inner = guard(py, || py.detach(|| LiftEnv::new(cfg)))?;
        Ok(Self { inner: Mutex::new(inner) })
    }

    /// The observation (`2 m + 6 n`, 16 for the leg): `q_rad` (m),
    /// `goal_rad` (m), `contact_m` (2n), `x_eq_m` (2n), `force_n` (2n)
    /// (`observation_layout(m, n)`).
    fn observation<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_vec(py, lock(py, "LiftEnv", &self.inner)?.observation().to_vec()))
    }

    /// The safety terms of the current state (a dict of 2-lists).
    fn safety<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyAny>> {
        Ok(to_py(py, &lock(py, "LiftEnv", &self.inner)?.safety())?)
    }

    /// Apply `action` (2n,) (the change of every equilibrium position, m,
    /// clipped to the step limits) and advance one tick. Returns a dict:
    /// `observation`, `reward`, `terms`, `safety`, `applied_action_m`,
    /// `terminated`, `truncated`, `goal_reached`, `violation` (the first safety
    /// event's kind: `{"kind": name, ...its fields}`, or None) and `events`
    /// (every safety event: `{"t_s", "kind", ...fields, "response"}`).
    fn step<'py>(&self, py: Python<'py>, action: &Bound<'py, PyAny>) -> Result<Bound<'py, PyDict>> {
        let r = {
            let mut guarded = lock(py, "LiftEnv", &self.inner)?;
            let env: &mut LiftEnv = &mut guarded;
            let a = vec_in(py, "action", action, Some(2 * env.num_effectors()))?;
            guard(py, || py.detach(|| env.step(a.as_slice())))?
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
        let violation = r.violation.as_ref().map(crate::convert::kind_value);
        d.set_item("violation", to_py(py, &violation)?)?;
        d.set_item("events", crate::convert::events_to_py(py, &r.events)?)?;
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
        let g = goal.then_some(env.config().goal_rad.as_slice());
        let img = guard(py, || limb_sim::render::render(env.world(), width, height, g))?;
        let flat = PyArray1::from_vec(py, img.rgb);
        Ok(flat.reshape([img.height, img.width, 3])?)
    }

    /// The episode's `TrialConfig` as a dict.
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyAny>> {
        Ok(to_py(py, lock(py, "LiftEnv", &self.inner)?.config())?)
    }

    /// Number of links `m` (the observation's angles).
    #[getter]
    fn num_links(&self, py: Python<'_>) -> Result<usize> {
        Ok(lock(py, "LiftEnv", &self.inner)?.num_links())
    }

    /// Number of effectors `n` (the action's length is `2 n`).
    #[getter]
    fn num_effectors(&self, py: Python<'_>) -> Result<usize> {
        Ok(lock(py, "LiftEnv", &self.inner)?.num_effectors())
    }

    /// The controller's model of the episode's limb
    /// (`TrialConfig::model`: the leg's or the limb's, with the episode's
    /// model errors).
    #[getter]
    fn model(&self, py: Python<'_>) -> Result<crate::model::PyLimbModel> {
        Ok(crate::model::PyLimbModel { inner: lock(py, "LiftEnv", &self.inner)?.config().model()? })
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

/// The layout of the environment's observation vector for `num_links`
/// links and `num_effectors` effectors (`limb_sim::Observation::layout`;
/// the leg's by default): a dict of field name to `(start, end, bound)`, in
/// order.
#[pyfunction]
#[pyo3(signature = (num_links=Int(Some(2)), num_effectors=Int(Some(2))))]
pub fn observation_layout<'py>(
    py: Python<'py>,
    num_links: Int,
    num_effectors: Int,
) -> Result<Bound<'py, PyDict>> {
    let m = count(py, "num_links", num_links, 64)?;
    let n = count(py, "num_effectors", num_effectors, 64)?;
    let d = PyDict::new(py);
    for f in limb_sim::Observation::layout(m, n) {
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

/// The ranges the paper's studies draw from (`limb_sim::paper`): the goal
/// study's (Fig. 4) `"thigh_rad"` and `"shank_rad"` as `(low, high)` and
/// `"max_knee_rad"` (no goal hyperextends the knee), and the robustness
/// study's `"model_error"` (modelled mass and length within this fraction,
/// Section V-B).
#[pyfunction]
pub fn study_ranges<'py>(py: Python<'py>) -> Result<Bound<'py, PyDict>> {
    use limb_sim::paper;
    let d = PyDict::new(py);
    let [lo, hi] = paper::GOAL_STUDY_THIGH_RAD;
    d.set_item("thigh_rad", (lo, hi))?;
    let [lo, hi] = paper::GOAL_STUDY_SHANK_RAD;
    d.set_item("shank_rad", (lo, hi))?;
    d.set_item("max_knee_rad", paper::GOAL_STUDY_MAX_KNEE_RAD)?;
    d.set_item("model_error", paper::MODEL_ERROR_FRACTION)?;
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
    let s = crate::evaluation::study_file(py, study, preset)?;
    Ok(to_py(py, &s.trials())?)
}

/// The full `TrialConfig` of a dict (None: the defaults), every default
/// filled in, validated: ConfigError on unknown keys or bad values.
#[pyfunction]
#[pyo3(signature = (config=None, preset=None, limb=None))]
pub fn trial_config<'py>(
    py: Python<'py>,
    config: Option<&Bound<'py, PyAny>>,
    preset: Option<&str>,
    limb: Option<&Bound<'py, PyAny>>,
) -> Result<Bound<'py, PyAny>> {
    let cfg: TrialConfig = crate::sim::trial_config(py, config, preset, limb)?;
    cfg.validate()?;
    Ok(to_py(py, &cfg)?)
}
