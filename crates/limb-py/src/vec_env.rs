//! `VecLiftEnv`: N lift environments stepped in parallel in Rust (one chunk
//! per core: the calling thread's and a long-lived worker thread's each,
//! the GIL released; built in parallel with rayon), behind
//! `limb_mpc.gym.LegLiftVectorEnv`.

use std::sync::Mutex;

use limb_sim::{EnvStep, LiftEnv, TrialConfig};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rayon::prelude::*;

use crate::convert::{config_err, events_to_py, guard, kind_value, lock, to_py};
use crate::errors::Result;
use crate::vec_pool::Pool;

/// N trials one controller tick at a time, stepped in parallel.
/// `VecLiftEnv(configs, preset=None, limb=None)` builds one environment per
/// trial-config dict (as `LiftEnv`'s), in parallel with the GIL released.
/// Every environment holds the same limb (the same observation and action
/// sizes).
#[pyclass(name = "VecLiftEnv", module = "limb_mpc._core", frozen)]
pub struct PyVecLiftEnv {
    pool: Mutex<Pool>,
    preset: Option<String>,
    limb: Option<Py<PyAny>>,
    obs_len: usize,
    action_len: usize,
}

fn build_all(py: Python<'_>, cfgs: Vec<TrialConfig>) -> Result<Vec<LiftEnv>> {
    guard(py, || {
        py.detach(|| cfgs.into_par_iter().map(LiftEnv::new).collect::<std::result::Result<Vec<_>, _>>())
    })
}

impl PyVecLiftEnv {
    fn configs(&self, py: Python<'_>, configs: &Bound<'_, PyAny>) -> Result<Vec<TrialConfig>> {
        let list = configs
            .cast::<PyList>()
            .map_err(|_| PyTypeError::new_err("configs: expected a list of trial-config dicts"))?;
        let limb = self.limb.as_ref().map(|l| l.bind(py).clone());
        list.iter()
            .map(|c| crate::sim::trial_config(py, Some(&c), self.preset.as_deref(), limb.as_ref()))
            .collect()
    }

    /// `actions` as an `(N, 2n)` float64 matrix: real numeric arrays only
    /// (complex, text and object arrays are a `TypeError`), finite.
    fn actions(&self, py: Python<'_>, a: &Bound<'_, PyAny>, n: usize) -> Result<Vec<Vec<f64>>> {
        let np = py.import("numpy")?;
        let arr =
            np.call_method1("asarray", (a,)).map_err(|e| PyTypeError::new_err(format!("actions: {e}")))?;
        let kind: String = arr.getattr("dtype")?.getattr("kind")?.extract()?;
        if !matches!(kind.as_str(), "f" | "i" | "u" | "b") {
            let dtype = arr.getattr("dtype")?.str()?.to_string();
            return Err(PyTypeError::new_err(format!(
                "actions: dtype {dtype} is refused (complex, text and object arrays are not numbers)"
            ))
            .into());
        }
        let arr = arr.call_method1("astype", ("float64",))?;
        let m: PyReadonlyArray2<'_, f64> = arr.extract().map_err(|_| {
            config_err::<PyErr, _>(
                py,
                format!("actions must have shape ({n}, {}), got another shape", self.action_len),
            )
        })?;
        let view = m.as_array();
        if view.shape() != [n, self.action_len] {
            return Err(config_err(
                py,
                format!("actions must have shape ({n}, {}), got {:?}", self.action_len, view.shape()),
            ));
        }
        if !view.iter().all(|v| v.is_finite()) {
            return Err(config_err(py, "actions contain NaN or an infinity"));
        }
        Ok(view.rows().into_iter().map(|r| r.to_vec()).collect())
    }

    fn observations_of<'py>(&self, py: Python<'py>, envs: &[LiftEnv]) -> Result<Bound<'py, PyArray2<f64>>> {
        let flat: Vec<f64> = envs.iter().flat_map(|e| e.observation().to_vec()).collect();
        Ok(PyArray1::from_vec(py, flat).reshape([envs.len(), self.obs_len])?)
    }
}

#[pymethods]
impl PyVecLiftEnv {
    #[new]
    #[pyo3(signature = (configs, preset=None, limb=None))]
    fn new(
        py: Python<'_>,
        configs: &Bound<'_, PyAny>,
        preset: Option<String>,
        limb: Option<Bound<'_, PyAny>>,
    ) -> Result<Self> {
        let mut me = Self {
            pool: Mutex::new(Pool::empty()),
            preset,
            limb: limb.map(Bound::unbind),
            obs_len: 0,
            action_len: 0,
        };
        let cfgs = me.configs(py, configs)?;
        if cfgs.is_empty() {
            return Err(config_err(py, "configs: at least one environment is needed"));
        }
        let envs = build_all(py, cfgs)?;
        let (m, n) = (envs[0].num_links(), envs[0].num_effectors());
        if envs.iter().any(|e| e.num_links() != m || e.num_effectors() != n) {
            return Err(config_err(py, "configs: every environment must hold the same limb"));
        }
        me.obs_len = envs[0].observation().to_vec().len();
        me.action_len = 2 * n;
        let pool = Pool::new(envs).map_err(|e| {
            config_err::<PyErr, _>(py, format!("VecLiftEnv: cannot start a worker thread: {e}"))
        })?;
        me.pool = Mutex::new(pool);
        Ok(me)
    }

    /// Number of environments.
    #[getter]
    fn num_envs(&self, py: Python<'_>) -> Result<usize> {
        Ok(lock(py, "VecLiftEnv", &self.pool)?.envs.len())
    }

    /// Every environment's observation, `(N, 2 m + 6 n)`.
    fn observations<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyArray2<f64>>> {
        let pool = lock(py, "VecLiftEnv", &self.pool)?;
        self.observations_of(py, &pool.envs)
    }

    /// Rebuild the environments `indices` from `configs` (one dict each), in
    /// parallel; returns their new observations, `(len(indices), 2 m + 6 n)`.
    fn reset<'py>(
        &self,
        py: Python<'py>,
        indices: Vec<usize>,
        configs: &Bound<'py, PyAny>,
    ) -> Result<Bound<'py, PyArray2<f64>>> {
        let cfgs = self.configs(py, configs)?;
        if cfgs.len() != indices.len() {
            return Err(config_err(
                py,
                format!("reset: {} indices but {} configs", indices.len(), cfgs.len()),
            ));
        }
        let mut pool = lock(py, "VecLiftEnv", &self.pool)?;
        let envs = &mut pool.envs;
        if let Some(&bad) = indices.iter().find(|&&i| i >= envs.len()) {
            return Err(config_err(
                py,
                format!("reset: index {bad} out of range for {} environments", envs.len()),
            ));
        }
        let fresh = build_all(py, cfgs)?;
        if fresh
            .iter()
            .any(|e| e.num_links() != envs[0].num_links() || e.num_effectors() != envs[0].num_effectors())
        {
            return Err(config_err(py, "reset: every environment must hold the same limb"));
        }
        for (&i, e) in indices.iter().zip(fresh) {
            envs[i] = e;
        }
        let picked: Vec<f64> = indices.iter().flat_map(|&i| envs[i].observation().to_vec()).collect();
        Ok(PyArray1::from_vec(py, picked).reshape([indices.len(), self.obs_len])?)
    }

    /// Step every environment whose `active` entry is true (all when None)
    /// with its row of `actions` `(N, 2 n)` (m, clipped to the step
    /// limits), in parallel with the GIL released. Returns a dict of batched
    /// results: `observations` `(N, obs)`, `rewards`, `terminated`,
    /// `truncated`, `goal_reached` `(N,)`, `violations` and `events` (lists
    /// of N, as `LiftEnv.step`'s); an inactive environment keeps its
    /// observation, with reward 0 and every flag false.
    #[pyo3(signature = (actions, active=None))]
    fn step<'py>(
        &self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
        active: Option<Vec<bool>>,
    ) -> Result<Bound<'py, PyDict>> {
        let mut pool = lock(py, "VecLiftEnv", &self.pool)?;
        let n = pool.envs.len();
        let acts = self.actions(py, actions, n)?;
        let active = active.unwrap_or_else(|| vec![true; n]);
        if active.len() != n {
            return Err(config_err(py, format!("active must have {n} entries, got {}", active.len())));
        }
        let all: &mut Pool = &mut pool;
        let results: Vec<Option<EnvStep>> = guard(py, || py.detach(|| all.step(&acts, &active)))?;
        let d = PyDict::new(py);
        d.set_item("observations", self.observations_of(py, &pool.envs)?)?;
        let col = |f: &dyn Fn(&EnvStep) -> f64| {
            results.iter().map(|r| r.as_ref().map_or(0.0, f)).collect::<Vec<_>>()
        };
        let flag = |f: &dyn Fn(&EnvStep) -> bool| {
            results.iter().map(|r| r.as_ref().is_some_and(f)).collect::<Vec<_>>()
        };
        d.set_item("rewards", PyArray1::from_vec(py, col(&|r| r.reward)))?;
        d.set_item("terminated", PyArray1::from_vec(py, flag(&|r| r.terminated)))?;
        d.set_item("truncated", PyArray1::from_vec(py, flag(&|r| r.truncated)))?;
        d.set_item("goal_reached", PyArray1::from_vec(py, flag(&|r| r.goal_reached)))?;
        let violations: Vec<_> =
            results.iter().map(|r| r.as_ref().and_then(|r| r.violation.as_ref()).map(kind_value)).collect();
        d.set_item("violations", to_py(py, &violations)?)?;
        let events = PyList::empty(py);
        for r in &results {
            events.append(events_to_py(py, r.as_ref().map_or(&[][..], |r| r.events.as_slice()))?)?;
        }
        d.set_item("events", events)?;
        let terms = PyList::empty(py);
        for r in &results {
            terms.append(to_py(py, &r.as_ref().map(|r| r.terms))?)?;
        }
        d.set_item("terms", terms)?;
        Ok(d)
    }

    /// Every environment's `TrialConfig`, as dicts.
    #[getter]
    fn configs_now<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyAny>> {
        let pool = lock(py, "VecLiftEnv", &self.pool)?;
        let cfgs: Vec<&TrialConfig> = pool.envs.iter().map(LiftEnv::config).collect();
        Ok(to_py(py, &cfgs)?)
    }

    /// The controller's model of environment `index`'s limb (with its
    /// episode's model errors).
    fn model(&self, py: Python<'_>, index: usize) -> Result<crate::model::PyLimbModel> {
        let pool = lock(py, "VecLiftEnv", &self.pool)?;
        let e = pool
            .envs
            .get(index)
            .ok_or_else(|| config_err::<PyErr, _>(py, format!("index {index} out of range")))?;
        Ok(crate::model::PyLimbModel { inner: e.config().model()? })
    }

    fn __repr__(&self) -> String {
        match self.pool.try_lock() {
            Ok(pool) => format!("VecLiftEnv(num_envs={})", pool.envs.len()),
            Err(_) => "VecLiftEnv(busy)".to_string(),
        }
    }
}
