//! `MpcParams`, `Controller`, `StepResult`, `WaypointFollower`.

use limb_model::{Stiffness, Vector};
use limb_mpc::{Controller, FollowerParams, MpcParams, MpcState, StepStatus, WaypointFollower};
use numpy::PyArray1;
use pyo3::prelude::*;

use pyo3::types::{PyDict, PyTuple};
use std::sync::Mutex;

use crate::convert::{Exc, Int, config_err, count, from_dict, guard, lock, raise, to_py, vec_in, vec_out};
use crate::errors::Result;
use crate::model::PyLimbModel;

/// Most solver iterations a Python caller may ask for (a controller's or a
/// `QpSolver`'s).
pub(crate) const MAX_SOLVER_ITER: usize = 100_000;

/// The controller's parameters (Section IV-A defaults), from keyword
/// arguments (`MpcParams(mu=0.2)`) or a dict (`MpcParams.from_dict(d)`).
/// `MpcParams.recommended()` adds this project's measured improvements.
#[pyclass(name = "MpcParams", module = "limb_mpc._core", frozen)]
#[derive(Debug, Clone)]
pub struct PyMpcParams {
    pub(crate) inner: MpcParams,
}

#[pymethods]
impl PyMpcParams {
    #[new]
    #[pyo3(signature = (**kwargs))]
    fn new(py: Python<'_>, kwargs: Option<&Bound<'_, PyDict>>) -> Result<Self> {
        let inner: MpcParams = from_dict(py, kwargs.map(|k| k.as_any()))?;
        inner.validate()?;
        Ok(Self { inner })
    }

    /// From a dict; unknown keys raise ConfigError.
    #[staticmethod]
    fn from_dict(py: Python<'_>, d: &Bound<'_, PyAny>) -> Result<Self> {
        let inner: MpcParams = from_dict(py, Some(d))?;
        inner.validate()?;
        Ok(Self { inner })
    }

    /// The paper's parameters with the exact linearisation, rotated contact
    /// frames and settling prediction on (see docs/controller.md).
    #[staticmethod]
    fn recommended() -> Self {
        Self { inner: MpcParams::recommended() }
    }

    /// The paper's QP: the defaults with a zero step when the QP fails (the
    /// `paper` preset's controller).
    #[staticmethod]
    fn paper() -> Self {
        Self { inner: MpcParams::paper() }
    }

    /// These parameters fitted to a limb (a `Limb`, `"leg"`, `"arm"`, a
    /// limb file or a dict): its joints' ranges as the joint limits, one
    /// `beta` per contact, its pads' smallest normal force as `f_break_n`
    /// (`limb_mpc::MpcParams::for_limb`).
    fn for_limb(&self, py: Python<'_>, limb: &Bound<'_, PyAny>) -> Result<Self> {
        let inner = self.inner.clone().for_limb(&crate::limb::description(py, limb)?);
        inner.validate()?;
        Ok(Self { inner })
    }

    /// As a dict.
    fn to_dict<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyAny>> {
        Ok(to_py(py, &self.inner)?)
    }

    fn __repr__(&self) -> String {
        let p = &self.inner;
        format!(
            "MpcParams(alpha={:e}, beta={:?}, gamma={}, step_limit_m={}, mu={}, f_break_n={}, f_discomfort_n={}, linearization={:?})",
            p.alpha, p.beta, p.gamma, p.step_limit_m, p.mu, p.f_break_n, p.f_discomfort_n, p.linearization
        )
    }
}

/// A read-only numpy array of `v`, to keep in a result.
fn read_only(py: Python<'_>, v: &Vector) -> PyResult<Py<PyArray1<f64>>> {
    let a = vec_out(py, v);
    a.call_method1("setflags", (false,))?;
    Ok(a.unbind())
}

/// The result of `Controller.step`.
#[pyclass(name = "StepResult", module = "limb_mpc._core", frozen)]
#[derive(Debug)]
pub struct PyStepResult {
    /// The command: change of the equilibrium positions, `(2n,)`, m
    /// (read-only).
    #[pyo3(get)]
    dx_eq: Py<PyArray1<f64>>,
    /// New equilibrium positions, `(2n,)`, m (read-only).
    #[pyo3(get)]
    x_eq: Py<PyArray1<f64>>,
    /// Predicted joint angles, rad (read-only).
    #[pyo3(get)]
    predicted_q: Py<PyArray1<f64>>,
    /// Predicted contact forces, N (read-only).
    #[pyo3(get)]
    predicted_f: Py<PyArray1<f64>>,
    /// `"solved"`, `"relaxed"` or `"zero_step"`.
    #[pyo3(get)]
    status: String,
    /// Detail of a relaxed or zero step.
    #[pyo3(get)]
    detail: String,
    /// Which solver produced the command: `"active_set"`, `"clarabel"` or `"none"`.
    #[pyo3(get)]
    solver: String,
    /// Status of the last problem solved (Clarabel's, or `"Solved"`).
    #[pyo3(get)]
    solver_status: String,
    /// Interior-point iterations plus active-set corrections.
    #[pyo3(get)]
    iterations: u32,
    /// Active constraints, e.g. `"friction0+"`.
    #[pyo3(get)]
    active: Vec<String>,
    /// The tracking cost at the command (Eq. 7).
    #[pyo3(get)]
    tracking_cost: f64,
    /// The force cost at the command (Eq. 8).
    #[pyo3(get)]
    force_cost: f64,
    /// The force-balance cost at the command (Eq. 9).
    #[pyo3(get)]
    balance_cost: f64,
}

#[pymethods]
impl PyStepResult {
    fn __repr__(&self) -> String {
        format!(
            "StepResult(status={:?}, dx_eq={}, iterations={}, active={:?})",
            self.status, self.dx_eq, self.iterations, self.active
        )
    }
}

/// The one-step MPC controller of Fig. 2 (unsupervised: see `Supervisor`).
/// Usable from any thread; calls on one controller are serialised.
#[pyclass(name = "Controller", module = "limb_mpc._core", frozen)]
pub struct PyController {
    inner: Mutex<Controller>,
    links: usize,
    contacts: usize,
    raise_on_failure: bool,
}

#[pymethods]
impl PyController {
    /// `Controller(model, params=None, stiffness=1000.0, max_iter=100,
    /// raise_on_failure=False)`: with `raise_on_failure`, a step whose QP
    /// could not be solved at all raises SolverError instead of returning a
    /// zero step.
    #[new]
    #[pyo3(signature = (model, params=None, stiffness=1000.0, max_iter=Int(Some(100)), raise_on_failure=false))]
    fn new(
        py: Python<'_>,
        model: &PyLimbModel,
        params: Option<&PyMpcParams>,
        stiffness: f64,
        max_iter: Int,
        raise_on_failure: bool,
    ) -> Result<Self> {
        let max_iter = count(py, "max_iter", max_iter, MAX_SOLVER_ITER)? as u32;
        let k = Stiffness::isotropic(model.inner.num_contacts(), stiffness)?;
        let p = params.map_or_else(MpcParams::default, |p| p.inner.clone());
        let inner = guard(py, || Controller::with_max_iter(model.inner.clone(), k, p, max_iter))?;
        Ok(Self {
            links: model.inner.num_links(),
            contacts: model.inner.num_contacts(),
            inner: Mutex::new(inner),
            raise_on_failure,
        })
    }

    /// One step: joint angles `q`, contact positions `x`, contact forces on
    /// the limb `f`, equilibrium positions `x_eq`, desired change `dq_des`.
    fn step(
        &self,
        py: Python<'_>,
        q: &Bound<'_, PyAny>,
        x: &Bound<'_, PyAny>,
        f: &Bound<'_, PyAny>,
        x_eq: &Bound<'_, PyAny>,
        dq_des: &Bound<'_, PyAny>,
    ) -> Result<PyStepResult> {
        let (state, dq) = self.state_in(py, [q, x, f, x_eq, dq_des])?;
        let r = {
            let mut c = lock(py, "Controller", &self.inner)?;
            guard(py, || c.step(&state, &dq))?
        };
        let detail = match &r.status {
            StepStatus::Solved => String::new(),
            StepStatus::Relaxed { violated, max_violation, hard_status } => {
                format!("violated {violated:?} by up to {max_violation:.3}; hard QP {hard_status}")
            }
            StepStatus::ZeroStep { reason } => reason.clone(),
        };
        if self.raise_on_failure && matches!(r.status, StepStatus::ZeroStep { .. }) {
            return Err(raise(py, Exc::Solver, detail).into());
        }
        Ok(PyStepResult {
            active: r.active.iter().map(ToString::to_string).collect(),
            dx_eq: read_only(py, &r.dx_eq)?,
            x_eq: read_only(py, &r.x_eq)?,
            predicted_q: read_only(py, &r.predicted_q)?,
            predicted_f: read_only(py, &r.predicted_f)?,
            status: r.status.name().to_string(),
            detail,
            solver: r.solver.to_string(),
            solver_status: r.solver_status.to_string(),
            iterations: r.iterations,
            tracking_cost: r.cost.tracking,
            force_cost: r.cost.force,
            balance_cost: r.cost.balance,
        })
    }

    /// Benchmarking helper: run the same step `n` times inside Rust (no
    /// Python conversions) and return the mean wall time per step, s. `args`
    /// is the tuple of `step`'s arguments `(q, x, f, x_eq, dq_des)`. The
    /// difference to timing `step` from Python is the binding's overhead.
    #[pyo3(signature = (args, n=Int(Some(1000))))]
    fn time_rust_steps(&self, py: Python<'_>, args: &Bound<'_, PyTuple>, n: Int) -> Result<f64> {
        let n = count(py, "n", n, 10_000_000)?.max(1);
        if args.len() != 5 {
            let why =
                format!("`args` must be step's 5 arguments (q, x, f, x_eq, dq_des), got {}", args.len());
            return Err(config_err(py, why));
        }
        let a: Vec<Bound<'_, PyAny>> = args.iter().collect();
        let (state, dq) = self.state_in(py, [&a[0], &a[1], &a[2], &a[3], &a[4]])?;
        let mut c = lock(py, "Controller", &self.inner)?;
        let start = std::time::Instant::now();
        for k in 0..n {
            guard(py, || c.step(&state, &dq).map(|_| ()))?;
            if k % 1000 == 999 {
                py.check_signals()?;
            }
        }
        Ok(start.elapsed().as_secs_f64() / n as f64)
    }

    fn __repr__(&self) -> String {
        format!("Controller(links={}, contacts={})", self.links, self.contacts)
    }
}

impl PyController {
    /// The state and desired change from the Python arguments of `step`.
    fn state_in(&self, py: Python<'_>, a: [&Bound<'_, PyAny>; 5]) -> Result<(MpcState, Vector)> {
        let m = self.links;
        let nd = 2 * self.contacts;
        let state = MpcState {
            q: vec_in(py, "q", a[0], Some(m))?,
            x: vec_in(py, "x", a[1], Some(nd))?,
            f: vec_in(py, "f", a[2], Some(nd))?,
            x_eq: vec_in(py, "x_eq", a[3], Some(nd))?,
        };
        Ok((state, vec_in(py, "dq_des", a[4], Some(m))?))
    }
}

/// Waypoints from `q_start` to `q_goal` and the follower of Section IV-B.
#[pyclass(name = "WaypointFollower", module = "limb_mpc._core", frozen)]
pub struct PyWaypointFollower {
    inner: Mutex<WaypointFollower>,
}

#[pymethods]
impl PyWaypointFollower {
    #[new]
    #[pyo3(signature = (q_start, q_goal, params=None))]
    fn new(
        py: Python<'_>,
        q_start: &Bound<'_, PyAny>,
        q_goal: &Bound<'_, PyAny>,
        params: Option<&Bound<'_, PyAny>>,
    ) -> Result<Self> {
        let a = vec_in(py, "q_start", q_start, None)?;
        let b = vec_in(py, "q_goal", q_goal, Some(a.len()))?;
        let p: FollowerParams = from_dict(py, params)?;
        let inner = guard(py, || WaypointFollower::new(&a, &b, p))?;
        Ok(Self { inner: Mutex::new(inner) })
    }

    /// `(dq_des, active_waypoint, reached)` at joint angles `q`.
    fn update<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> Result<Bound<'py, PyTuple>> {
        let mut f = lock(py, "WaypointFollower", &self.inner)?;
        let qv = vec_in(py, "q", q, Some(f.trajectory().goal().len()))?;
        let out = guard(py, || f.update(&qv))?;
        let dq = vec_out(py, &out.dq_des).into_any();
        PyTuple::new(
            py,
            [
                dq,
                out.active.into_pyobject(py)?.into_any(),
                pyo3::types::PyBool::new(py, out.reached).to_owned().into_any(),
            ],
        )
        .map_err(Into::into)
    }

    /// The waypoints, `(N, m)`.
    #[getter]
    fn waypoints<'py>(&self, py: Python<'py>) -> Result<Bound<'py, numpy::PyArray2<f64>>> {
        let f = lock(py, "WaypointFollower", &self.inner)?;
        let rows: Vec<Vec<f64>> =
            f.trajectory().waypoints().iter().map(|w| w.iter().copied().collect()).collect();
        numpy::PyArray2::from_vec2(py, &rows).map_err(|e| config_err(py, e.to_string()))
    }
}
