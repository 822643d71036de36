//! `Simulation`, `run_trial` and their results (studies: `evaluation`).

use std::sync::Mutex;

use limb_mpc::Preset;
use limb_sim::{SimWorld, TrialConfig, TrialResult, WorldConfig};
use nalgebra::Vector2;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use crate::errors::Result;
use pyo3::types::PyDict;

use crate::convert::{
    Int, config_err, count, from_dict, guard, interruptible, lock, read_text, to_json, to_py, vec_in, vec_out,
};

/// Physics steps per chunk of `Simulation.step` (one second of simulated
/// time: ~10 ms of wall time), between which signals are checked.
const STEP_CHUNK: usize = 1000;

/// A trial configuration from None (the default), a dict or a TOML path,
/// on top of `preset` (`"paper"` or `"recommended"`; None: the defaults,
/// which are `recommended`'s).
pub(crate) fn trial_config(
    py: Python<'_>,
    config: Option<&Bound<'_, PyAny>>,
    preset: Option<&str>,
    limb: Option<&Bound<'_, PyAny>>,
) -> Result<TrialConfig> {
    let overrides = config_doc(py, config)?;
    let preset = preset_arg(preset)?.unwrap_or_default();
    Ok(crate::limb::limb_trial(py, limb, preset)?.with_overrides(overrides)?)
}

/// A trial's `config` argument as a document: a dict, a TOML file's path,
/// or None (an empty document); `TypeError` for anything else.
pub(crate) fn config_doc(py: Python<'_>, config: Option<&Bound<'_, PyAny>>) -> Result<serde_json::Value> {
    Ok(match config {
        Some(c) if c.is_instance_of::<pyo3::types::PyString>() => {
            let path: String = c.extract()?;
            limb_sim::parse::toml_value(&read_text(py, &path)?)?
        }
        Some(c) if !c.is_none() => {
            if !c.is_instance_of::<PyDict>() {
                return Err(pyo3::exceptions::PyTypeError::new_err(
                    "`config` must be a dict, a TOML path or None",
                )
                .into());
            }
            to_json(py, c, "")?
        }
        _ => serde_json::json!({}),
    })
}

/// A preset name (`"paper"`, `"recommended"`) or None.
pub(crate) fn preset_arg(name: Option<&str>) -> Result<Option<Preset>> {
    Ok(name.map(Preset::from_name).transpose()?)
}

/// The physics world (Rapier 2D): platform, trunk, ragdoll leg, effectors.
/// Usable from any thread; calls on one simulation are serialised.
#[pyclass(name = "Simulation", module = "limb_mpc._core", frozen)]
pub struct PySimulation {
    world: Mutex<SimWorld>,
}

#[pymethods]
impl PySimulation {
    /// `Simulation(config=None, q0=None, contact_distances_m=None, limb=None)`;
    /// `config` is a `WorldConfig` dict or a TOML path; `limb` a limb
    /// (`"leg"`, `"arm"`, `"leg3"`, a `Limb`, a path or a dict) that the
    /// world holds. `q0` (one angle per link) and `contact_distances_m` (one
    /// per effector) default to the limb's trial's (for the leg
    /// `(0.2, -0.1)` and `(0.2, 0.198)`).
    #[new]
    #[pyo3(signature = (config=None, q0=None, contact_distances_m=None, limb=None))]
    fn new(
        py: Python<'_>,
        config: Option<&Bound<'_, PyAny>>,
        q0: Option<&Bound<'_, PyAny>>,
        contact_distances_m: Option<&Bound<'_, PyAny>>,
        limb: Option<&Bound<'_, PyAny>>,
    ) -> Result<Self> {
        // Defaults: the limb's trial's start pose, pads and world.
        let defaults = crate::limb::limb_trial(py, limb, Preset::default())?;
        let list = |what: &str, v: Option<&Bound<'_, PyAny>>, default: Vec<f64>| -> Result<Vec<f64>> {
            match v {
                Some(v) if !v.is_none() => Ok(vec_in(py, what, v, None)?.iter().copied().collect()),
                _ => Ok(default),
            }
        };
        let q0 = list("q0", q0, defaults.start_rad.clone())?;
        let contact_distances_m =
            list("contact_distances_m", contact_distances_m, defaults.contact_distances_m.clone())?;
        let mut cfg: WorldConfig = match config {
            Some(c) if c.is_instance_of::<pyo3::types::PyString>() => {
                let path: String = c.extract()?;
                let text = read_text(py, &path)?;
                limb_sim::parse::from_toml(&text)?
            }
            Some(c) if !c.is_none() => from_dict(py, Some(c))?,
            _ => defaults.world.clone(),
        };
        if limb.is_some_and(|l| !l.is_none()) {
            cfg.limb = defaults.world.limb.clone();
        }
        let world = guard(py, || SimWorld::new(&cfg, &q0, &contact_distances_m))?;
        Ok(Self { world: Mutex::new(world) })
    }

    /// Advance `n` physics steps (1 ms each by default), without the GIL,
    /// in chunks between which Ctrl-C is honoured.
    #[pyo3(signature = (n=Int(Some(1))))]
    fn step(&self, py: Python<'_>, n: Int) -> Result<()> {
        let mut left = count(py, "n", n, 1_000_000_000)?;
        let mut guarded = lock(py, "Simulation", &self.world)?;
        let w: &mut SimWorld = &mut guarded;
        while left > 0 {
            let chunk = left.min(STEP_CHUNK);
            guard(py, || py.detach(|| w.step_n(chunk)))?;
            left -= chunk;
            py.check_signals()?;
        }
        Ok(())
    }

    /// Set the equilibrium positions `[x0, y0, x1, y1, ...]` (two per
    /// effector), m.
    fn set_equilibrium(&self, py: Python<'_>, x_eq: &Bound<'_, PyAny>) -> Result<()> {
        let mut world = lock(py, "Simulation", &self.world)?;
        let v = vec_in(py, "x_eq", x_eq, Some(2 * world.num_effectors()))?;
        world.set_equilibrium_stacked(&v)?;
        Ok(())
    }

    /// Number of links `m` of the limb.
    #[getter]
    fn num_links(&self, py: Python<'_>) -> Result<usize> {
        Ok(lock(py, "Simulation", &self.world)?.num_links())
    }

    /// Number of effectors `n`.
    #[getter]
    fn num_effectors(&self, py: Python<'_>) -> Result<usize> {
        Ok(lock(py, "Simulation", &self.world)?.num_effectors())
    }

    /// The sensed state: `t_s`, `q` (m,), `contact_m` (2n,), `force_n`
    /// (2n,), `x_eq` (2n,), `effector_pose` (n, 3), `trunk_displacement_m`.
    fn state<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyDict>> {
        let s = lock(py, "Simulation", &self.world)?.sense();
        let flat = |p: &[Vector2<f64>]| limb_model::points::stack(p);
        let d = PyDict::new(py);
        d.set_item("t_s", s.t_s)?;
        d.set_item("q", PyArray1::from_slice(py, &s.q))?;
        d.set_item("contact_m", vec_out(py, &flat(&s.contact_m)))?;
        d.set_item("force_n", vec_out(py, &flat(&s.force_n)))?;
        d.set_item("x_eq", vec_out(py, &flat(&s.x_eq)))?;
        let poses: Vec<Vec<f64>> = s.effector_pose.iter().map(|p| p.to_vec()).collect();
        d.set_item(
            "effector_pose",
            PyArray2::from_vec2(py, &poses).map_err(|e| config_err::<PyErr, _>(py, e.to_string()))?,
        )?;
        d.set_item("trunk_displacement_m", s.trunk_displacement_m)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        match self.world.try_lock() {
            Ok(w) => format!("Simulation(t_s={:.3})", w.time_s()),
            Err(_) => "Simulation(busy)".to_string(),
        }
    }
}

/// A finished trial: `summary` (dict) and time series (arrays).
#[pyclass(name = "TrialResult", module = "limb_mpc._core", frozen)]
pub struct PyTrialResult {
    inner: TrialResult,
}

#[pymethods]
impl PyTrialResult {
    /// The metrics (Section IV-E) as a dict.
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyAny>> {
        Ok(to_py(py, &self.inner.summary)?)
    }
    /// True if the trial succeeded by the paper's criteria.
    #[getter]
    fn success(&self) -> bool {
        self.inner.summary.success
    }
    /// Time since the trial began, s, `(N,)`.
    #[getter]
    fn t_s<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self.inner.timeseries.iter().map(|r| r.t_s).collect();
        PyArray1::from_vec(py, v)
    }
    /// Link angles, rad, `(N, m)`.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray2<f64>>> {
        self.rows(py, self.inner.config.goal_rad.len(), |r| &r.q_rad)
    }
    /// Targets `q + dq_des`, rad, `(N, m)`.
    #[getter]
    fn target<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray2<f64>>> {
        self.rows(py, self.inner.config.goal_rad.len(), |r| &r.target_rad)
    }
    /// Normal forces of the effectors on the limb, N, `(N, n)`.
    #[getter]
    fn normal_force_n<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray2<f64>>> {
        self.rows(py, self.inner.config.contact_distances_m.len(), |r| &r.normal_force_n)
    }
    /// Tangential forces, N, `(N, n)`.
    #[getter]
    fn tangential_force_n<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray2<f64>>> {
        self.rows(py, self.inner.config.contact_distances_m.len(), |r| &r.tangential_force_n)
    }
    /// Slip along the links, m, `(N, n)`.
    #[getter]
    fn slip_m<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray2<f64>>> {
        self.rows(py, self.inner.config.contact_distances_m.len(), |r| &r.slip_m)
    }
    /// Task phase per tick, `(N,)`: 0 lift, 1 hold, 2 return, 3 done
    /// (`limb_sim::TrialPhase::index`).
    #[getter]
    fn phase<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        PyArray1::from_vec(py, self.inner.timeseries.iter().map(|r| r.phase.index() as i64).collect())
    }
    /// Write `summary.json` and `timeseries.csv` into `directory`.
    fn write(&self, directory: &str) -> Result<()> {
        Ok(self.inner.write(std::path::Path::new(directory))?)
    }
    fn __repr__(&self) -> String {
        let s = &self.inner.summary;
        format!(
            "TrialResult(success={}, status={:?}, goal={:?}, ticks={})",
            s.success,
            s.status,
            s.goal,
            self.inner.timeseries.len()
        )
    }
}

impl From<TrialResult> for PyTrialResult {
    fn from(inner: TrialResult) -> Self {
        Self { inner }
    }
}

impl PyTrialResult {
    /// One row of `width` per tick, from `f`.
    fn rows<'py>(
        &self,
        py: Python<'py>,
        width: usize,
        f: impl Fn(&limb_sim::TickRow) -> &Vec<f64>,
    ) -> Result<Bound<'py, PyArray2<f64>>> {
        let rows: Vec<Vec<f64>> = self.inner.timeseries.iter().map(|r| f(r).clone()).collect();
        if rows.is_empty() {
            return Ok(PyArray2::zeros(py, [0, width], false));
        }
        PyArray2::from_vec2(py, &rows).map_err(|e| config_err(py, e.to_string()))
    }
}

/// Run one trial (place, settle, lift, hold, return) from a `TrialConfig`
/// dict or TOML path (None: Goal 1, nominal) on top of `preset` and `limb`
/// (None: the ragdoll leg; `"arm"`, `"leg3"`, a `Limb`, a path or a dict:
/// that limb's world and poses). `limb="leg3d"`: the spatial leg in the 3D
/// world, `config` a `SpatialTrialConfig` (its result a
/// `SpatialTrialResult`). Releases the GIL; Ctrl-C interrupts the planar
/// trial.
#[pyfunction]
#[pyo3(signature = (config=None, preset=None, limb=None))]
pub fn run_trial<'py>(
    py: Python<'py>,
    config: Option<&Bound<'py, PyAny>>,
    preset: Option<&str>,
    limb: Option<&Bound<'py, PyAny>>,
) -> Result<Bound<'py, PyAny>> {
    if let Some(l) = limb
        && l.is_instance_of::<pyo3::types::PyString>()
        && l.extract::<String>()? == "leg3d"
    {
        return Ok(Bound::new(py, run_spatial(py, config, preset)?)?.into_any());
    }
    let cfg = trial_config(py, config, preset, limb)?;
    let r = interruptible(py, |stop| limb_sim::run_trial_until(&cfg, stop))?;
    Ok(Bound::new(py, PyTrialResult { inner: r? })?.into_any())
}

/// The 3D trial of `run_trial(limb="leg3d")`.
fn run_spatial(
    py: Python<'_>,
    config: Option<&Bound<'_, PyAny>>,
    preset: Option<&str>,
) -> Result<PySpatialTrialResult> {
    let cfg = spatial_trial_config(py, config, preset)?;
    let inner = py.detach(|| limb_sim3d::run_spatial_trial(&cfg))?;
    Ok(PySpatialTrialResult { inner })
}

/// A `SpatialTrialConfig` from a dict or TOML path (None: the default
/// lift); a planar `preset` is refused.
pub(crate) fn spatial_trial_config(
    py: Python<'_>,
    config: Option<&Bound<'_, PyAny>>,
    preset: Option<&str>,
) -> Result<limb_sim3d::SpatialTrialConfig> {
    if preset.is_some() {
        return Err(crate::errors::raise(
            py,
            crate::errors::Exc::Config,
            "`preset` is a planar controller's; the 3D trial takes its QP in `config`".into(),
        )
        .into());
    }
    let doc = config_doc(py, config)?;
    Ok(limb_sim::parse::from_value(doc)?)
}

/// The result of a 3D trial (`run_trial(limb="leg3d")`).
#[pyclass(name = "SpatialTrialResult", module = "limb_mpc", frozen)]
pub struct PySpatialTrialResult {
    inner: limb_sim3d::SpatialTrialSummary,
}

impl From<limb_sim3d::SpatialTrialSummary> for PySpatialTrialResult {
    fn from(inner: limb_sim3d::SpatialTrialSummary) -> Self {
        Self { inner }
    }
}

#[pymethods]
impl PySpatialTrialResult {
    /// What the trial measured (`limb_sim3d::SpatialTrialSummary`) as a dict.
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyAny>> {
        Ok(to_py(py, &self.inner)?)
    }
    /// True if the lift reached its goal and the trial completed without a
    /// safety stop.
    #[getter]
    fn success(&self) -> bool {
        self.inner.reached && self.inner.completed && self.inner.safety_stop.is_none()
    }
    fn __repr__(&self) -> String {
        let py_bool = |b: bool| if b { "True" } else { "False" };
        format!(
            "SpatialTrialResult(success={}, reached={}, completed={}, peak_normal_force_n={:.1})",
            py_bool(self.success()),
            py_bool(self.inner.reached),
            py_bool(self.inner.completed),
            self.inner.max_normal_force_n
        )
    }
}
