//! Conversions between Python and Rust: arrays, dicts and errors.

use limb_model::{Matrix, ModelError, Vector};
use limb_mpc::MpcError;
use limb_sim::SimError;
use numpy::{PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Raise the `limb_mpc` exception class `name` with `msg`.
pub fn raise(py: Python<'_>, name: &str, msg: String) -> PyErr {
    let class = py.import("limb_mpc.errors").and_then(|m| m.getattr(name));
    match class.and_then(|c| c.call1((msg.clone(),))) {
        Ok(exc) => PyErr::from_value(exc),
        Err(_) => pyo3::exceptions::PyRuntimeError::new_err(msg),
    }
}

/// A configuration error (`ConfigError`, also a `ValueError`).
pub fn config_err(py: Python<'_>, msg: impl Into<String>) -> PyErr {
    raise(py, "ConfigError", msg.into())
}

/// Map a model error to its exception class.
pub fn model_err(py: Python<'_>, e: ModelError) -> PyErr {
    match e {
        ModelError::InvalidParameter { .. }
        | ModelError::DimensionMismatch { .. }
        | ModelError::NonFinite { .. } => raise(py, "ConfigError", e.to_string()),
        ModelError::Singular { .. } | ModelError::NotConverged { .. } | ModelError::NoSupport { .. } => {
            raise(py, "ModelError", e.to_string())
        }
    }
}

/// Map a controller error to its exception class.
pub fn mpc_err(py: Python<'_>, e: MpcError) -> PyErr {
    match e {
        MpcError::InvalidParameter { .. } | MpcError::InvalidState { .. } => {
            raise(py, "ConfigError", e.to_string())
        }
        MpcError::Model(m) => model_err(py, m),
    }
}

/// Map a simulator error to its exception class.
pub fn sim_err(py: Python<'_>, e: SimError) -> PyErr {
    match e {
        SimError::Config { .. } | SimError::Parse(_) => raise(py, "ConfigError", e.to_string()),
        SimError::Model(m) => model_err(py, m),
        SimError::Controller(c) => mpc_err(py, c),
        SimError::Simulation(_) | SimError::Io(_) => raise(py, "SimulationError", e.to_string()),
    }
}

/// A 1-D float64 array of length `len` (or any length if `len` is None).
pub fn vec_in(py: Python<'_>, what: &str, a: &Bound<'_, PyAny>, len: Option<usize>) -> PyResult<Vector> {
    let arr: PyReadonlyArray1<'_, f64> = a
        .extract()
        .or_else(|_| {
            let np = py.import("numpy")?;
            np.call_method1("asarray", (a, "float64"))?.extract()
        })
        .map_err(|_| config_err(py, format!("`{what}` must be a 1-D array of floats")))?;
    let v = Vector::from_column_slice(
        arr.as_slice().map_err(|_| config_err(py, format!("`{what}` must be contiguous")))?,
    );
    if let Some(n) = len
        && v.len() != n
    {
        return Err(config_err(py, format!("`{what}` must have length {n}, got {}", v.len())));
    }
    if !v.iter().all(|x| x.is_finite()) {
        return Err(config_err(py, format!("`{what}` contains NaN or an infinity")));
    }
    Ok(v)
}

/// A 1-D numpy array from a vector.
pub fn vec_out<'py>(py: Python<'py>, v: &Vector) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v.as_slice())
}

/// A 2-D numpy array (row-major) from a matrix.
pub fn mat_out<'py>(py: Python<'py>, m: &Matrix) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let rows: Vec<Vec<f64>> = (0..m.nrows()).map(|i| m.row(i).iter().copied().collect()).collect();
    PyArray2::from_vec2(py, &rows).map_err(|e| config_err(py, e.to_string()))
}

/// A Rust configuration struct from a Python dict (through JSON, so that
/// unknown keys and wrong types are rejected as in Rust), or its default.
pub fn from_dict<T: serde::de::DeserializeOwned + Default>(
    py: Python<'_>,
    d: Option<&Bound<'_, PyAny>>,
) -> PyResult<T> {
    let Some(d) = d else { return Ok(T::default()) };
    if d.is_none() {
        return Ok(T::default());
    }
    if !d.is_instance_of::<PyDict>() {
        return Err(config_err(py, "expected a dict"));
    }
    let json: String = py.import("json")?.call_method1("dumps", (d,))?.extract()?;
    serde_json::from_str(&json).map_err(|e| config_err(py, e.to_string()))
}

/// A Python object (dicts, lists, numbers) from a serializable Rust value.
pub fn to_py<'py>(py: Python<'py>, v: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let json = serde_json::to_string(v).map_err(|e| raise(py, "SimulationError", e.to_string()))?;
    py.import("json")?.call_method1("loads", (json,))
}
