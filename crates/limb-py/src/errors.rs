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

/// The error every binding returns: an error of one of the crates or of
/// Python. `?` converts each into it; `From<Error> for PyErr` chooses the
/// exception class, here and nowhere else (the polars way).
#[derive(Debug)]
pub enum Error {
    /// The model rejected something.
    Model(limb_model::ModelError),
    /// The controller rejected something.
    Mpc(limb_mpc::MpcError),
    /// The simulator rejected something.
    Sim(limb_sim::SimError),
    /// The 3D world rejected something.
    Sim3d(limb_sim3d::Sim3dError),
    /// Clarabel could not solve a QP (`QpSolver`).
    Qp(limb_mpc::solver::QpSolveError),
    /// Already a Python exception.
    Py(PyErr),
}

/// A binding's result.
pub type Result<T> = std::result::Result<T, Error>;

impl From<limb_model::ModelError> for Error {
    fn from(e: limb_model::ModelError) -> Self {
        Error::Model(e)
    }
}

impl From<limb_mpc::MpcError> for Error {
    fn from(e: limb_mpc::MpcError) -> Self {
        Error::Mpc(e)
    }
}

impl From<limb_sim::SimError> for Error {
    fn from(e: limb_sim::SimError) -> Self {
        Error::Sim(e)
    }
}

impl From<limb_sim3d::Sim3dError> for Error {
    fn from(e: limb_sim3d::Sim3dError) -> Self {
        Error::Sim3d(e)
    }
}

impl From<limb_mpc::solver::QpSolveError> for Error {
    fn from(e: limb_mpc::solver::QpSolveError) -> Self {
        Error::Qp(e)
    }
}

impl From<PyErr> for Error {
    fn from(e: PyErr) -> Self {
        Error::Py(e)
    }
}

/// The class of a model error: bad input is a `ConfigError`, a model that
/// cannot answer a `ModelError`.
fn model_class(e: &limb_model::ModelError) -> Exc {
    use limb_model::ModelError as E;
    match e {
        E::InvalidParameter { .. } | E::DimensionMismatch { .. } | E::NonFinite { .. } => Exc::Config,
        E::Singular { .. } | E::NotConverged { .. } | E::NoSupport { .. } => Exc::Model,
    }
}

fn mpc_class(e: &limb_mpc::MpcError) -> Exc {
    use limb_mpc::MpcError as E;
    match e {
        E::InvalidParameter { .. } | E::InvalidState { .. } => Exc::Config,
        E::Model(m) => model_class(m),
    }
}

impl From<Error> for PyErr {
    fn from(e: Error) -> PyErr {
        use limb_sim::{ParseErrorKind, SimError as S};
        let (kind, msg) = match e {
            Error::Py(e) => return e,
            Error::Model(e) => (model_class(&e), e.to_string()),
            Error::Mpc(e) => (mpc_class(&e), e.to_string()),
            Error::Qp(e) => (Exc::Solver, e.to_string()),
            Error::Sim3d(e) => match &e {
                limb_sim3d::Sim3dError::Config { .. } => (Exc::Config, e.to_string()),
                limb_sim3d::Sim3dError::Model(m) => (model_class(m), e.to_string()),
                limb_sim3d::Sim3dError::Controller(c) => (mpc_class(c), e.to_string()),
                limb_sim3d::Sim3dError::Simulation(_) | limb_sim3d::Sim3dError::OtherBuild { .. } => {
                    (Exc::Simulation, e.to_string())
                }
            },
            Error::Sim(e) => match &e {
                S::Parse(p) if p.kind == ParseErrorKind::WrongType => {
                    return pyo3::exceptions::PyTypeError::new_err(e.to_string());
                }
                S::Interrupted => return pyo3::exceptions::PyKeyboardInterrupt::new_err("interrupted"),
                S::Config { .. } | S::Parse(_) => (Exc::Config, e.to_string()),
                S::Model(m) => (model_class(m), e.to_string()),
                S::Controller(c) => (mpc_class(c), e.to_string()),
                S::Simulation(_) | S::Io { .. } | S::Locked { .. } | S::Threads { .. } | S::Encode { .. } => {
                    (Exc::Simulation, e.to_string())
                }
            },
        };
        Python::attach(|py| raise(py, kind, msg))
    }
}

impl From<std::convert::Infallible> for Error {
    fn from(e: std::convert::Infallible) -> Self {
        match e {}
    }
}
