//! `run_trial_in`: the trial protocol of `limb_sim` over a world written in
//! Python (another physics engine, a robot's driver): any object with the
//! methods of `limb_sim::World`, called with the GIL held.
//!
//! The object's protocol (the `.pyi` stub repeats it for Python readers):
//! - `sense() -> dict`: `t_s`, `q` (m,), `contact_m` (2n,), `force_n` (2n,)
//!   (the effectors' forces on the limb), `x_eq` (2n,); optional
//!   `pressure_center_m` (2n,), `effector_pose` (n, 3),
//!   `trunk_displacement_m`, `joint_anchor_error_m`;
//! - `set_equilibrium(x_eq)`: a float64 array (2n,);
//! - `advance(duration_s) -> dict | None`: optional
//!   `peak_normal_force_n` and `min_normal_force_n` (n,), the interval's
//!   physics-rate aggregates;
//! - attributes `pad_links` (n ints) and `link_lengths_m` (m floats);
//! - optional methods `set_loads(push, knee_torque_nm)`,
//!   `add_platform_block(x_m, width_m, height_m)`, `obstacle_force_n()`,
//!   `gravity_moments_nm()`.

use std::cell::RefCell;

use limb_sim::{Interval, LimbLoads, Sensed, SimError, World};
use nalgebra::Vector2;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::real_vector;
use crate::errors::Result;
use crate::sim::{PyTrialResult, trial_config};

/// A Python object seen as a `limb_sim::World`. The first Python error is
/// kept and raised again once the trial has ended, so that a world's own
/// `TypeError` reaches its caller as itself.
struct PyWorld<'py> {
    obj: Bound<'py, PyAny>,
    pad_links: Vec<usize>,
    link_lengths_m: Vec<f64>,
    error: RefCell<Option<PyErr>>,
}

impl<'py> PyWorld<'py> {
    fn new(obj: Bound<'py, PyAny>) -> PyResult<Self> {
        let attr = |name: &str| {
            obj.getattr(name).map_err(|_| {
                pyo3::exceptions::PyTypeError::new_err(format!(
                    "`world` must have `{name}` (and sense, set_equilibrium, advance: see run_trial_in)"
                ))
            })
        };
        let type_err = |name: &str, what: &str| {
            pyo3::exceptions::PyTypeError::new_err(format!("`world.{name}` must be {what}"))
        };
        let pad_links: Vec<usize> =
            attr("pad_links")?.extract().map_err(|_| type_err("pad_links", "a list of link indices"))?;
        let link_lengths_m: Vec<f64> = attr("link_lengths_m")?
            .extract()
            .map_err(|_| type_err("link_lengths_m", "a list of lengths, m"))?;
        for method in ["sense", "set_equilibrium", "advance"] {
            if !attr(method)?.is_callable() {
                return Err(type_err(method, "a method"));
            }
        }
        Ok(Self { obj, pad_links, link_lengths_m, error: RefCell::new(None) })
    }

    /// Keep the first Python error; a `SimError` names the method.
    fn fail(&self, method: &str, e: PyErr) -> SimError {
        let text = format!("the world's {method}() failed: {e}");
        self.error.borrow_mut().get_or_insert(e);
        SimError::Simulation(text)
    }

    fn vector(&self, d: &Bound<'py, PyDict>, key: &str, len: usize) -> PyResult<Vec<f64>> {
        let py = d.py();
        let v = d
            .get_item(key)?
            .ok_or_else(|| pyo3::exceptions::PyKeyError::new_err(format!("sense() needs `{key}`")))?;
        Ok(real_vector(py, key, &v, Some(len))?.iter().copied().collect())
    }

    fn points(&self, d: &Bound<'py, PyDict>, key: &str, n: usize) -> PyResult<Vec<Vector2<f64>>> {
        let v = self.vector(d, key, 2 * n)?;
        Ok((0..n).map(|i| Vector2::new(v[2 * i], v[2 * i + 1])).collect())
    }

    fn sensed(&self) -> PyResult<Sensed> {
        let d = self.obj.call_method0("sense")?;
        let d = d.cast::<PyDict>().map_err(|_| {
            pyo3::exceptions::PyTypeError::new_err("sense() must return a dict of the sensed state")
        })?;
        let (m, n) = (self.link_lengths_m.len(), self.pad_links.len());
        let scalar = |key: &str| -> PyResult<f64> {
            match d.get_item(key)? {
                Some(v) => v.extract(),
                None => Ok(0.0),
            }
        };
        let contact_m = self.points(d, "contact_m", n)?;
        let pressure_center_m = match d.get_item("pressure_center_m")? {
            Some(_) => self.points(d, "pressure_center_m", n)?,
            None => contact_m.clone(),
        };
        let effector_pose = match d.get_item("effector_pose")? {
            Some(p) => p.extract::<Vec<[f64; 3]>>().or_else(|_| {
                let np = self.obj.py().import("numpy")?;
                np.call_method1("asarray", (p,))?.call_method0("tolist")?.extract::<Vec<[f64; 3]>>()
            })?,
            None => vec![[0.0; 3]; n],
        };
        Ok(Sensed {
            t_s: d
                .get_item("t_s")?
                .ok_or_else(|| pyo3::exceptions::PyKeyError::new_err("sense() needs `t_s`"))?
                .extract()?,
            q: self.vector(d, "q", m)?,
            contact_m,
            pressure_center_m,
            force_n: self.points(d, "force_n", n)?,
            impedance_n: vec![Vector2::zeros(); n],
            effector_pose,
            x_eq: self.points(d, "x_eq", n)?,
            trunk_displacement_m: scalar("trunk_displacement_m")?,
            joint_anchor_error_m: scalar("joint_anchor_error_m")?,
            joint_angles_rad: Vec::new(),
        })
    }
}

impl World for PyWorld<'_> {
    fn sense(&self) -> std::result::Result<Sensed, SimError> {
        self.sensed().map_err(|e| self.fail("sense", e))
    }

    fn set_equilibrium(&mut self, x_eq: &[Vector2<f64>]) -> std::result::Result<(), SimError> {
        let flat: Vec<f64> = x_eq.iter().flat_map(|p| [p.x, p.y]).collect();
        let arr = PyArray1::from_vec(self.obj.py(), flat);
        self.obj
            .call_method1("set_equilibrium", (arr,))
            .map(|_| ())
            .map_err(|e| self.fail("set_equilibrium", e))
    }

    fn advance(&mut self, duration_s: f64) -> std::result::Result<Interval, SimError> {
        let n = self.pad_links.len();
        let read = || -> PyResult<Interval> {
            let out = self.obj.call_method1("advance", (duration_s,))?;
            self.obj.py().check_signals()?;
            let mut interval = Interval::empty(n);
            if let Ok(d) = out.cast::<PyDict>() {
                for (key, target) in [
                    ("peak_normal_force_n", &mut interval.peak_normal_force_n),
                    ("min_normal_force_n", &mut interval.min_normal_force_n),
                ] {
                    if let Some(v) = d.get_item(key)? {
                        *target = real_vector(self.obj.py(), key, &v, Some(n))?.iter().copied().collect();
                    }
                }
            }
            Ok(interval)
        };
        read().map_err(|e| self.fail("advance", e))
    }

    fn pad_links(&self) -> Vec<usize> {
        self.pad_links.clone()
    }

    fn link_lengths_m(&self) -> Vec<f64> {
        self.link_lengths_m.clone()
    }

    fn set_loads(&mut self, loads: LimbLoads) -> std::result::Result<(), SimError> {
        if !self.obj.hasattr("set_loads").unwrap_or(false) {
            return if loads == LimbLoads::default() {
                Ok(())
            } else {
                Err(SimError::Config {
                    field: "faults".into(),
                    reason: "this world has no set_loads() for a push or a knee moment".into(),
                })
            };
        }
        let push = loads.push.map(|(link, d, f)| (link, d, f.to_vec()));
        self.obj
            .call_method1("set_loads", (push, loads.knee_torque_nm))
            .map(|_| ())
            .map_err(|e| self.fail("set_loads", e))
    }

    fn add_platform_block(
        &mut self,
        x_m: f64,
        width_m: f64,
        height_m: f64,
    ) -> std::result::Result<(), SimError> {
        if !self.obj.hasattr("add_platform_block").unwrap_or(false) {
            return Err(SimError::Config {
                field: "faults.block".into(),
                reason: "this world has no add_platform_block()".into(),
            });
        }
        self.obj
            .call_method1("add_platform_block", (x_m, width_m, height_m))
            .map(|_| ())
            .map_err(|e| self.fail("add_platform_block", e))
    }

    fn obstacle_force_n(&self) -> f64 {
        if !self.obj.hasattr("obstacle_force_n").unwrap_or(false) {
            return 0.0;
        }
        match self.obj.call_method0("obstacle_force_n").and_then(|v| v.extract::<f64>()) {
            Ok(v) => v,
            Err(e) => {
                self.fail("obstacle_force_n", e);
                0.0
            }
        }
    }

    fn gravity_moments_nm(&self) -> Vec<[f64; 2]> {
        if !self.obj.hasattr("gravity_moments_nm").unwrap_or(false) {
            return Vec::new();
        }
        match self.obj.call_method0("gravity_moments_nm").and_then(|v| v.extract::<Vec<[f64; 2]>>()) {
            Ok(v) => v,
            Err(e) => {
                self.fail("gravity_moments_nm", e);
                Vec::new()
            }
        }
    }
}

/// Run one trial (place, settle, lift, hold, return: the protocol of
/// `run_trial`) in `world`, a Python object with the methods of
/// `limb_sim::World` (see the module doc and the stub), built with the
/// trial's limb near its start pose. `config`, `preset` and `limb` as in
/// `run_trial`; the trial's `world` settings are not read. `limb="leg3d"`:
/// the 3D trial over a 3D world (the methods of `limb_sim3d::World`:
/// `crate::world3d`), its result a `SpatialTrialResult`. Runs with the
/// GIL held (the world is Python); Ctrl-C interrupts it between ticks.
#[pyfunction]
#[pyo3(signature = (world, config=None, preset=None, limb=None))]
pub fn run_trial_in<'py>(
    py: Python<'py>,
    world: &Bound<'py, PyAny>,
    config: Option<&Bound<'py, PyAny>>,
    preset: Option<&str>,
    limb: Option<&Bound<'py, PyAny>>,
) -> Result<Bound<'py, PyAny>> {
    if let Some(l) = limb
        && l.is_instance_of::<pyo3::types::PyString>()
        && l.extract::<String>()? == "leg3d"
    {
        let r = crate::world3d::run_spatial_in(py, world, config, preset)?;
        return Ok(Bound::new(py, r)?.into_any());
    }
    let cfg = trial_config(py, config, preset, limb)?;
    let mut w = PyWorld::new(world.clone())?;
    let out = limb_sim::run_trial_in(&cfg, &mut w);
    if let Some(e) = w.error.borrow_mut().take() {
        return Err(e.into());
    }
    Ok(Bound::new(py, PyTrialResult::from(out?))?.into_any())
}

/// Run a study (a dict or TOML path, as `evaluate`) in another world,
/// resumable through `out/trials.jsonl`, with records of the same shape as
/// `evaluate`'s: `world` is called with each trial's config dict and
/// returns the world object the trial runs in (e.g.
/// `limb_mpc.mujoco_world.MujocoWorld`). One trial at a time (the worlds are
/// Python); a folder holds one world's records. Each record carries the
/// world's fingerprint: `world_fingerprint`, else the factory's
/// `fingerprint` attribute (`MujocoWorld.fingerprint`: its source and the
/// engine's version), else the factory's qualified name; a record of
/// another fingerprint runs again. Returns the records run by this call.
/// Ctrl-C stops between ticks; finished records stay.
#[pyfunction]
#[pyo3(signature = (study, out, world, preset=None, world_fingerprint=None))]
pub fn evaluate_in<'py>(
    py: Python<'py>,
    study: &Bound<'py, PyAny>,
    out: &str,
    world: &Bound<'py, PyAny>,
    preset: Option<&str>,
    world_fingerprint: Option<String>,
) -> Result<Bound<'py, PyAny>> {
    if !world.is_callable() {
        return Err(pyo3::exceptions::PyTypeError::new_err(
            "`world` must be a callable: config dict -> world object",
        )
        .into());
    }
    let fingerprint = match world_fingerprint {
        Some(f) => f,
        None => match world.getattr("fingerprint").and_then(|f| f.extract::<String>()) {
            Ok(f) => f,
            Err(_) => format!(
                "python:{}",
                world.getattr("__qualname__").map_or("world".to_string(), |n| n.to_string())
            ),
        },
    };
    let s = crate::evaluation::study_file(py, study, preset)?;
    let trials = s.trials();
    let jsonl = std::path::Path::new(out).join("trials.jsonl");
    let factory = world.clone().unbind();
    let run = |cfg: &limb_sim::TrialConfig, stop: &std::sync::atomic::AtomicBool| {
        Python::attach(|py| -> std::result::Result<limb_sim::TrialResult, SimError> {
            let fail = |e: PyErr| SimError::Simulation(format!("the world could not be built: {e}"));
            let dict = crate::convert::to_py(py, cfg).map_err(fail)?;
            let obj = factory.bind(py).call1((dict,)).map_err(fail)?;
            let mut w = PyWorld::new(obj).map_err(fail)?;
            limb_sim::run_trial_in_until(cfg, &mut w, Some(stop))
        })
    };
    let records = crate::convert::interruptible(py, |stop| {
        limb_sim::study::run_missing_with(&trials, &jsonl, 1, |_| {}, stop, &fingerprint, run)
    })?;
    Ok(crate::convert::to_py(py, &records?)?)
}
