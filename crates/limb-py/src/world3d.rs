//! `run_trial_in(world, limb="leg3d")`: the 3D trial protocol of
//! `limb_sim3d` over a 3D world written in Python (another engine, a
//! robot's driver): any object with the methods of `limb_sim3d::World`,
//! called with the GIL held.
//!
//! The object's protocol (the `.pyi` stub repeats it for Python readers),
//! for the spatial leg on `n` pads:
//! - `sense() -> dict`: `t_s`, `q` (4,), `forces_n` (3n,) (the pads' forces
//!   on the limb), `contact_m` (3n,) (the pads' face centres), `x_eq`
//!   (3n,); optional `pressure_offsets_m` (n,) (the centre of pressure
//!   across each face; absent: on the centre line) and `pressure_along_m`
//!   (n,) (along each face; absent: not measured);
//! - `set_equilibrium(x_eq)`: a float64 array (3n,);
//! - `advance(duration_s) -> dict`: `normal_force_n` and `slip_m`, each
//!   (steps, n): every physics step's compressive normal force of each pad
//!   and its slip on the limb, what the trial's metrics read; optional `q`
//!   (steps, 4), every step's joint coordinates (a joint's excursion past
//!   its range between ticks);
//! - optional `time_s()` (else `sense()["t_s"]`) and `joint_angles()`
//!   (else `sense()["q"]`).

use std::cell::RefCell;

use limb_model::Vector;
use limb_sim3d::{Sim3dError, SpatialInterval, SpatialSensed, World};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::real_vector;

/// A Python object seen as a `limb_sim3d::World`. The first Python error is
/// kept and raised again once the trial has ended, so that a world's own
/// exception reaches its caller as itself.
pub(crate) struct PySpatialWorld<'py> {
    obj: Bound<'py, PyAny>,
    pads: usize,
    joints: usize,
    /// The last time and joint angles sensed: what `time_s` and
    /// `joint_angles` return when the world's own call fails.
    last: RefCell<(f64, Vector)>,
    pub(crate) error: RefCell<Option<PyErr>>,
}

impl<'py> PySpatialWorld<'py> {
    pub(crate) fn new(obj: Bound<'py, PyAny>, joints: usize, pads: usize) -> PyResult<Self> {
        for method in ["sense", "set_equilibrium", "advance"] {
            let callable = obj.getattr(method).map(|m| m.is_callable()).unwrap_or(false);
            if !callable {
                return Err(pyo3::exceptions::PyTypeError::new_err(format!(
                    "`world.{method}` must be a method (a 3D world has sense, set_equilibrium, advance: see run_trial_in)"
                )));
            }
        }
        let last = RefCell::new((0.0, Vector::zeros(joints)));
        Ok(Self { obj, pads, joints, last, error: RefCell::new(None) })
    }

    /// Keep the first Python error; a `Sim3dError` names the method.
    fn fail(&self, method: &str, e: PyErr) -> Sim3dError {
        let text = format!("the world's {method}() failed: {e}");
        self.error.borrow_mut().get_or_insert(e);
        Sim3dError::Simulation(text)
    }

    fn vector(&self, d: &Bound<'py, PyDict>, key: &str, len: usize) -> PyResult<Vector> {
        let v = d
            .get_item(key)?
            .ok_or_else(|| pyo3::exceptions::PyKeyError::new_err(format!("sense() needs `{key}`")))?;
        real_vector(d.py(), key, &v, Some(len))
    }

    fn optional(&self, d: &Bound<'py, PyDict>, key: &str) -> PyResult<Vec<f64>> {
        match d.get_item(key)? {
            Some(v) if !v.is_none() => {
                Ok(real_vector(d.py(), key, &v, Some(self.pads))?.iter().copied().collect())
            }
            _ => Ok(Vec::new()),
        }
    }

    fn sensed(&self) -> PyResult<SpatialSensed> {
        let d = self.obj.call_method0("sense")?;
        let d = d.cast::<PyDict>().map_err(|_| {
            pyo3::exceptions::PyTypeError::new_err("sense() must return a dict of the sensed state")
        })?;
        let t_s: f64 = d
            .get_item("t_s")?
            .ok_or_else(|| pyo3::exceptions::PyKeyError::new_err("sense() needs `t_s`"))?
            .extract()?;
        let n3 = 3 * self.pads;
        let q = self.vector(d, "q", self.joints)?;
        let mut offsets = self.optional(d, "pressure_offsets_m")?;
        if offsets.is_empty() {
            offsets = vec![0.0; self.pads];
        }
        let sensed = SpatialSensed {
            t_s,
            q: q.clone(),
            forces_n: self.vector(d, "forces_n", n3)?,
            pressure_offsets_m: offsets,
            pressure_along_m: self.optional(d, "pressure_along_m")?,
            contact_m: self.vector(d, "contact_m", n3)?,
            x_eq: self.vector(d, "x_eq", n3)?,
        };
        *self.last.borrow_mut() = (t_s, q);
        Ok(sensed)
    }

    /// `advance`'s per-step table `key`, (steps, pads), finite.
    fn table(&self, d: &Bound<'py, PyDict>, key: &str) -> PyResult<Vec<Vec<f64>>> {
        self.steps_table(d, key, self.pads)
    }

    /// `advance`'s per-step table `key`, (steps, width), finite.
    fn steps_table(&self, d: &Bound<'py, PyDict>, key: &str, width: usize) -> PyResult<Vec<Vec<f64>>> {
        let v = d.get_item(key)?.ok_or_else(|| {
            pyo3::exceptions::PyKeyError::new_err(format!("advance() must return `{key}` (steps, {width})"))
        })?;
        let np = d.py().import("numpy")?;
        let arr = np.call_method1("asarray", (v, "float64")).map_err(|e| {
            pyo3::exceptions::PyTypeError::new_err(format!("`{key}` must be a (steps, pads) array: {e}"))
        })?;
        let rows: Vec<Vec<f64>> = match arr.getattr("ndim")?.extract::<usize>()? {
            2 => arr.call_method0("tolist")?.extract()?,
            _ => {
                return Err(pyo3::exceptions::PyTypeError::new_err(format!(
                    "`{key}` must be a (steps, pads) array"
                )));
            }
        };
        if let Some(row) = rows.iter().find(|r| r.len() != width || !r.iter().all(|x| x.is_finite())) {
            return Err(crate::errors::raise(
                d.py(),
                crate::errors::Exc::Config,
                format!("`{key}` needs {width} finite values per step, got {row:?}"),
            ));
        }
        Ok(rows)
    }
}

impl World for PySpatialWorld<'_> {
    fn sense(&self) -> Result<SpatialSensed, Sim3dError> {
        self.sensed().map_err(|e| self.fail("sense", e))
    }

    fn set_equilibrium(&mut self, x_eq: &Vector) -> Result<(), Sim3dError> {
        let arr = PyArray1::from_slice(self.obj.py(), x_eq.as_slice());
        self.obj
            .call_method1("set_equilibrium", (arr,))
            .map(|_| ())
            .map_err(|e| self.fail("set_equilibrium", e))
    }

    fn advance(&mut self, duration_s: f64) -> Result<SpatialInterval, Sim3dError> {
        let read = || -> PyResult<SpatialInterval> {
            let out = self.obj.call_method1("advance", (duration_s,))?;
            self.obj.py().check_signals()?;
            let d = out.cast::<PyDict>().map_err(|_| {
                pyo3::exceptions::PyTypeError::new_err("advance() must return a dict: normal_force_n, slip_m")
            })?;
            let (normal, slip) = (self.table(d, "normal_force_n")?, self.table(d, "slip_m")?);
            if normal.len() != slip.len() {
                return Err(crate::errors::raise(
                    d.py(),
                    crate::errors::Exc::Config,
                    format!("`normal_force_n` has {} steps, `slip_m` {}", normal.len(), slip.len()),
                ));
            }
            let joint_angles_rad = match d.get_item("q")? {
                None => Vec::new(),
                Some(_) => {
                    let q = self.steps_table(d, "q", self.joints)?;
                    if q.len() != normal.len() {
                        return Err(crate::errors::raise(
                            d.py(),
                            crate::errors::Exc::Config,
                            format!("`q` has {} steps, `normal_force_n` {}", q.len(), normal.len()),
                        ));
                    }
                    q.into_iter().flatten().collect()
                }
            };
            Ok(SpatialInterval {
                pads: self.pads,
                normal_force_n: normal.into_iter().flatten().collect(),
                slip_m: slip.into_iter().flatten().collect(),
                joint_angles_rad,
            })
        };
        read().map_err(|e| self.fail("advance", e))
    }

    fn time_s(&self) -> f64 {
        let read = || -> PyResult<f64> {
            if self.obj.hasattr("time_s")? {
                let t: f64 = self.obj.call_method0("time_s")?.extract()?;
                self.last.borrow_mut().0 = t;
                Ok(t)
            } else {
                Ok(self.sensed()?.t_s)
            }
        };
        read().unwrap_or_else(|e| {
            self.fail("time_s", e);
            self.last.borrow().0
        })
    }

    fn joint_angles(&self) -> Vector {
        let read = || -> PyResult<Vector> {
            if self.obj.hasattr("joint_angles")? {
                let v = self.obj.call_method0("joint_angles")?;
                real_vector(self.obj.py(), "joint_angles", &v, Some(self.joints))
            } else {
                Ok(self.sensed()?.q)
            }
        };
        read().unwrap_or_else(|e| {
            self.fail("joint_angles", e);
            self.last.borrow().1.clone()
        })
    }
}

/// `run_trial_in(world, config, limb="leg3d")`: the 3D trial of
/// `run_trial(limb="leg3d")` over the Python 3D world `world`, `config` a
/// `SpatialTrialConfig` (its `world` settings give the pads' stiffness the
/// controller assumes; the world itself is `world`'s).
pub(crate) fn run_spatial_in(
    py: Python<'_>,
    world: &Bound<'_, PyAny>,
    config: Option<&Bound<'_, PyAny>>,
    preset: Option<&str>,
) -> crate::errors::Result<crate::sim::PySpatialTrialResult> {
    let cfg = crate::sim::spatial_trial_config(py, config, preset)?;
    let model = limb_model::SpatialModel::leg();
    let mut w = PySpatialWorld::new(world.clone(), model.num_dofs(), model.num_contacts())?;
    let out = limb_sim3d::run_spatial_trial_in(&cfg, &mut w);
    if let Some(e) = w.error.borrow_mut().take() {
        return Err(e.into());
    }
    Ok(crate::sim::PySpatialTrialResult::from(out?))
}
