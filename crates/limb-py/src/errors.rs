//! The `limb_mpc` exception classes, declared here and registered on the
//! extension module at import (so that no raise depends on finding a class
//! by name at run time). `ConfigError` is also a `ValueError`: a class of
//! two bases, built once at import with Python's `type`.

use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

pyo3::create_exception!(limb_mpc, LimbError, PyException, "Base class of every limb_mpc error.");
pyo3::create_exception!(
    limb_mpc,
    ModelError,
    LimbError,
    "The limb model failed: a singular linear model, an equilibrium that does not converge, a configuration \
     with no normal-only support."
);
pyo3::create_exception!(
    limb_mpc,
    SolverError,
    LimbError,
    "The controller's QP could not be solved (raised only when the controller was built with \
     ``raise_on_failure=True``; otherwise the step is a safe zero step with ``status == \"zero_step\"``)."
);
pyo3::create_exception!(limb_mpc, SimulationError, LimbError, "The physics world or a trial failed.");

static CONFIG_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();

/// Which exception class.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exc {
    /// `LimbError`.
    Limb,
    /// `ConfigError` (also a `ValueError`).
    Config,
    /// `ModelError`.
    Model,
    /// `SolverError`.
    Solver,
    /// `SimulationError`.
    Simulation,
}

/// `ConfigError`, built on first use (at import, by [`register`]).
fn config_error(py: Python<'_>) -> PyResult<&Bound<'_, PyType>> {
    let cls = CONFIG_ERROR.get_or_try_init(py, || -> PyResult<Py<PyType>> {
        let bases = PyTuple::new(py, [py.get_type::<LimbError>(), py.get_type::<PyValueError>()])?;
        let dict = PyDict::new(py);
        dict.set_item("__doc__", "Bad input: an unknown key, a value out of range, a NaN, a wrong shape.")?;
        dict.set_item("__module__", "limb_mpc")?;
        let t = py.get_type::<PyType>().call1(("ConfigError", bases, dict))?;
        Ok(t.cast_into::<PyType>()?.unbind())
    })?;
    Ok(cls.bind(py))
}

/// Add the classes to the module `m`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("LimbError", py.get_type::<LimbError>())?;
    m.add("ConfigError", config_error(py)?)?;
    m.add("ModelError", py.get_type::<ModelError>())?;
    m.add("SolverError", py.get_type::<SolverError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    Ok(())
}

/// The exception of class `kind` with `msg`.
pub fn raise(py: Python<'_>, kind: Exc, msg: String) -> PyErr {
    match kind {
        Exc::Limb => LimbError::new_err(msg),
        Exc::Model => ModelError::new_err(msg),
        Exc::Solver => SolverError::new_err(msg),
        Exc::Simulation => SimulationError::new_err(msg),
        // Built at import; were that to have failed the module would not
        // have loaded, so the fallback (a LimbError) is never taken.
        Exc::Config => match config_error(py) {
            Ok(cls) => PyErr::from_type(cls.clone(), msg),
            Err(_) => LimbError::new_err(msg),
        },
    }
}
