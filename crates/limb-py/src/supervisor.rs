//! `Supervisor`: the controller, a lift-and-return task and the safety
//! checks (`limb_mpc::Supervisor`), one tick at a time.

use std::sync::Mutex;

use limb_model::{Stiffness, Vector};
use limb_mpc::{
    Command, Controller, EstimatorParams, FollowerParams, Measurement, MpcParams, MpcState, SafetyParams,
    Supervisor, Task,
};
use pyo3::prelude::*;

use crate::errors::Result;
use pyo3::types::PyDict;

use crate::control::PyMpcParams;
use crate::convert::{from_dict, guard, lock, real_vector, to_py, vec_in, vec_out};
use crate::model::PyLimbModel;

/// A 1-D float64 array of length `len`; NaN and infinities are kept (the
/// supervisor reports them as sensor faults).
fn raw_vec_in(py: Python<'_>, what: &str, a: &Bound<'_, PyAny>, len: usize) -> Result<Vector> {
    Ok(real_vector(py, what, a, Some(len))?)
}

/// The supervised controller: the way to run the controller on a robot.
/// See `limb_mpc::Supervisor` (Rust) for the checks and the response table.
#[pyclass(name = "Supervisor", module = "limb_mpc._core", frozen)]
pub struct PySupervisor {
    inner: Mutex<Supervisor>,
    links: usize,
    contacts: usize,
}

#[pymethods]
impl PySupervisor {
    /// `Supervisor(model, q_start, goal, hold_s=5.0, params=None,
    /// stiffness=1000.0, safety=None, follower=None, limb=None,
    /// angle_filter_gain=None, identification=None)`: lift from `q_start`
    /// to `goal`, hold `hold_s`, return; `params` an `MpcParams` (default
    /// `MpcParams.recommended()`), `safety` and `follower` dicts of
    /// `SafetyParams` and `FollowerParams` (unknown keys raise ConfigError;
    /// missing keys take the defaults, `safety_params()`, whose
    /// `sensor_noise` is realistic sensing: 0.01 rad, 1 N, 1 mm). `limb` (a
    /// `Limb`, a preset name, a path or a dict) fits the limits to a limb
    /// description (`SafetyParams::for_limb`: its pads' force, widths, joint
    /// damping) before `safety` is read on top. `angle_filter_gain` in
    /// (0, 1] blends the measured angles with the controller's prediction
    /// (`Supervisor::with_angle_filter`); `identification` (True or an
    /// `EstimatorParams` dict) learns the limb's gravity moments online.
    #[new]
    #[pyo3(signature = (model, q_start, goal, hold_s=5.0, params=None, stiffness=1000.0, safety=None, follower=None, limb=None, angle_filter_gain=None, identification=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        model: &PyLimbModel,
        q_start: &Bound<'_, PyAny>,
        goal: &Bound<'_, PyAny>,
        hold_s: f64,
        params: Option<&PyMpcParams>,
        stiffness: f64,
        safety: Option<&Bound<'_, PyAny>>,
        follower: Option<&Bound<'_, PyAny>>,
        limb: Option<&Bound<'_, PyAny>>,
        angle_filter_gain: Option<f64>,
        identification: Option<&Bound<'_, PyAny>>,
    ) -> Result<Self> {
        let m = &model.inner;
        let (links, contacts) = (m.num_links(), m.num_contacts());
        let start = vec_in(py, "q_start", q_start, Some(links))?;
        let goal = vec_in(py, "goal", goal, Some(links))?;
        let k = Stiffness::isotropic(contacts, stiffness)?;
        let p = params.map_or_else(MpcParams::recommended, |p| p.inner.clone());
        let safety = safety_for(py, limb, safety)?;
        let follower: FollowerParams = from_dict(py, follower)?;
        let estimator: Option<EstimatorParams> = match identification {
            None => None,
            Some(v) if v.is_instance_of::<pyo3::types::PyBool>() => {
                v.extract::<bool>()?.then(EstimatorParams::default)
            }
            Some(v) if v.is_none() => None,
            Some(v) => Some(from_dict(py, Some(v))?),
        };
        let controller = Controller::new(m.clone(), k, p)?;
        let task = Task::lift_and_return(&start, &goal, hold_s, follower)?;
        // The reachability check of the whole task runs here.
        let mut inner = guard(py, || Supervisor::new(controller, task, safety))?;
        if let Some(g) = angle_filter_gain {
            inner = inner.with_angle_filter(g)?;
        }
        if let Some(e) = estimator {
            inner = inner.with_identification(e)?;
        }
        Ok(Self { inner: Mutex::new(inner), links, contacts })
    }

    /// One tick at time `t_s` with the measured joint angles `q`, contact
    /// positions `x`, contact forces on the limb `f`, equilibrium positions
    /// `x_eq` and, optionally, each contact's measured slip along its link
    /// `slip_m` and where each contact's force acts, `pressure_centers_m`
    /// (stacked like `x`; used by the gravity estimator). NaN readings are sensor faults, not errors. Returns a dict:
    /// `command` (`"move"`, `"hold"`, `"retreat"`, `"done"`), `x_eq` (the
    /// equilibrium positions to command), `mode`, `events` (list of flat
    /// dicts: `t_s`, `kind` (the event's name), its fields, `response`) and
    /// `readings`.
    #[pyo3(signature = (t_s, q, x, f, x_eq, slip_m=None, pressure_centers_m=None))]
    #[allow(clippy::too_many_arguments)]
    fn tick<'py>(
        &self,
        py: Python<'py>,
        t_s: f64,
        q: &Bound<'py, PyAny>,
        x: &Bound<'py, PyAny>,
        f: &Bound<'py, PyAny>,
        x_eq: &Bound<'py, PyAny>,
        slip_m: Option<&Bound<'py, PyAny>>,
        pressure_centers_m: Option<&Bound<'py, PyAny>>,
    ) -> Result<Bound<'py, PyDict>> {
        let nd = 2 * self.contacts;
        let state = MpcState {
            q: raw_vec_in(py, "q", q, self.links)?,
            x: raw_vec_in(py, "x", x, nd)?,
            f: raw_vec_in(py, "f", f, nd)?,
            x_eq: raw_vec_in(py, "x_eq", x_eq, nd)?,
        };
        let slip = slip_m.map(|s| raw_vec_in(py, "slip_m", s, self.contacts)).transpose()?;
        let pressure = pressure_centers_m.map(|p| raw_vec_in(py, "pressure_centers_m", p, nd)).transpose()?;
        let m = Measurement { t_s, state, slip_m: slip, pressure_centers_m: pressure };
        // A tick takes microseconds: it runs with the GIL held.
        let tick = {
            let mut sup = lock(py, "Supervisor", &self.inner)?;
            guard(py, || sup.tick(&m))?
        };
        let d = command_dict(py, &tick.command, tick.mode, &tick.events)?;
        d.set_item("readings", to_py(py, &tick.readings)?)?;
        Ok(d)
    }

    /// Every event so far (list of dicts).
    #[getter]
    fn events<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyAny>> {
        let sup = lock(py, "Supervisor", &self.inner)?;
        Ok(crate::convert::events_to_py(py, sup.events())?)
    }

    /// `"running"`, `"completed"`, `"refused"` or `"stopped"`.
    #[getter]
    fn outcome<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyAny>> {
        let sup = lock(py, "Supervisor", &self.inner)?;
        Ok(to_py(py, sup.outcome())?)
    }

    /// True once the supervisor has nothing more to do.
    #[getter]
    fn done(&self, py: Python<'_>) -> Result<bool> {
        let sup = lock(py, "Supervisor", &self.inner)?;
        Ok(sup.is_done())
    }

    /// The gravity moments along each link the estimator has learned,
    /// `G_j`, N m, or None without identification.
    #[getter]
    fn identified_moments_nm<'py>(&self, py: Python<'py>) -> Result<Option<Bound<'py, PyAny>>> {
        let sup = lock(py, "Supervisor", &self.inner)?;
        Ok(sup.estimator().map(|e| to_py(py, &e.moments_nm())).transpose()?)
    }

    fn __repr__(&self) -> String {
        format!("Supervisor(links={}, contacts={})", self.links, self.contacts)
    }
}

/// A tick's answer as the bindings return it: `command` (`"move"`,
/// `"hold"`, `"retreat"`, `"done"`), `x_eq` (the equilibrium positions to
/// command), `mode` and `events` (flat dicts). Shared by `Supervisor` and
/// `SpatialSupervisor`.
pub(crate) fn command_dict<'py>(
    py: Python<'py>,
    command: &Command,
    mode: limb_mpc::Mode,
    events: &[limb_mpc::SafetyEvent],
) -> Result<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let name = match command {
        Command::Move { .. } => "move",
        Command::Hold { .. } => "hold",
        Command::Retreat { .. } => "retreat",
        Command::Done { .. } => "done",
    };
    d.set_item("command", name)?;
    d.set_item("x_eq", vec_out(py, command.x_eq()))?;
    d.set_item("mode", to_py(py, &mode)?)?;
    d.set_item("events", crate::convert::events_to_py(py, events)?)?;
    Ok(d)
}

/// The supervisor's limits: the defaults, fitted to `limb` when given
/// (`SafetyParams::for_limb`), with the keys of `safety` read on top
/// (unknown keys are a ConfigError).
fn safety_for(
    py: Python<'_>,
    limb: Option<&Bound<'_, PyAny>>,
    safety: Option<&Bound<'_, PyAny>>,
) -> Result<SafetyParams> {
    let base = match limb {
        Some(l) if !l.is_none() => SafetyParams::default().for_limb(&crate::limb::description(py, l)?),
        _ => SafetyParams::default(),
    };
    let mut doc =
        serde_json::to_value(&base).map_err(|e| crate::convert::config_err::<PyErr, _>(py, e.to_string()))?;
    if let Some(s) = safety.filter(|s| !s.is_none()) {
        let over = crate::convert::to_json(py, s, "safety")?;
        let (Some(d), Some(o)) = (doc.as_object_mut(), over.as_object()) else {
            return Err(pyo3::exceptions::PyTypeError::new_err("`safety` must be a dict").into());
        };
        for (k, v) in o {
            d.insert(k.clone(), v.clone());
        }
    }
    Ok(crate::convert::from_value(doc)?)
}

/// The supervisor's limits as a dict: the defaults (each documented on
/// `limb_mpc::SafetyParams`), fitted to `limb` when given.
#[pyfunction]
#[pyo3(signature = (limb=None))]
pub fn safety_params<'py>(py: Python<'py>, limb: Option<&Bound<'py, PyAny>>) -> Result<Bound<'py, PyAny>> {
    Ok(to_py(py, &safety_for(py, limb, None)?)?)
}

/// The supervisor's limits while tuning them (`limb_sim::tuning::measuring`:
/// every check measuring, none tripping) as a dict of the keys that differ
/// from the defaults, to read on top of a study's own `safety`.
#[pyfunction]
pub fn measuring_safety_params<'py>(py: Python<'py>) -> Result<Bound<'py, PyAny>> {
    let json = |p: &SafetyParams| {
        serde_json::to_value(p).map_err(|e| crate::convert::config_err::<PyErr, _>(py, e.to_string()))
    };
    let (measuring, defaults) = (json(&limb_sim::tuning::measuring())?, json(&SafetyParams::default())?);
    let changed: serde_json::Map<String, serde_json::Value> = match (measuring, defaults) {
        (serde_json::Value::Object(m), serde_json::Value::Object(d)) => {
            m.into_iter().filter(|(k, v)| d.get(k) != Some(v)).collect()
        }
        _ => serde_json::Map::new(),
    };
    Ok(to_py(py, &changed)?)
}
