//! Conversions between Python and Rust: arrays, dicts and errors.

use limb_model::{Matrix, Vector};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, MutexGuard, TryLockError};

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyUntypedArrayMethods};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

pub use crate::errors::{Exc, raise};

/// A configuration error (`ConfigError`, also a `ValueError`), as a `PyErr`
/// or a binding [`crate::errors::Error`].
pub fn config_err<E: From<PyErr>, M: Into<String>>(py: Python<'_>, msg: M) -> E {
    E::from(raise(py, Exc::Config, msg.into()))
}

/// A 1-D float64 vector of length `len` (any length if `len` is None) from
/// anything numpy reads as a real numeric 1-D array: lists, tuples, arrays
/// of any real dtype, non-contiguous ones (copied). Complex, string and
/// object input is a `TypeError`; a wrong shape or length, NaN or an
/// infinity a `ConfigError` naming `what`.
pub fn vec_in(py: Python<'_>, what: &str, a: &Bound<'_, PyAny>, len: Option<usize>) -> PyResult<Vector> {
    let v = real_vector(py, what, a, len)?;
    if !v.iter().all(|x| x.is_finite()) {
        return Err(config_err(py, format!("`{what}` contains NaN or an infinity")));
    }
    Ok(v)
}

/// [`vec_in`] that keeps NaN and infinities (for sensor readings, which the
/// supervisor checks itself).
pub fn real_vector(py: Python<'_>, what: &str, a: &Bound<'_, PyAny>, len: Option<usize>) -> PyResult<Vector> {
    // The common case first, without a call into Python: a 1-D float64
    // numpy array (any strides), read in place.
    if let Ok(arr) = a.cast::<PyArray1<f64>>()
        && let Ok(ro) = arr.try_readonly()
    {
        let view = ro.as_array();
        if let Some(n) = len
            && view.len() != n
        {
            return Err(config_err(py, format!("`{what}` must have length {n}, got {}", view.len())));
        }
        return Ok(Vector::from_iterator(view.len(), view.iter().copied()));
    }
    let type_err =
        |why: String| PyTypeError::new_err(format!("`{what}` must be a 1-D array of real numbers: {why}"));
    if a.is_none()
        || a.is_instance_of::<PyString>()
        || a.is_instance_of::<PyBytes>()
        || a.is_instance_of::<PyDict>()
    {
        return Err(type_err(format!("got {}", type_name(a))));
    }
    let np = py.import("numpy")?;
    let arr = np.call_method1("asarray", (a,)).map_err(|e| type_err(e.to_string()))?;
    let kind: String = arr.getattr("dtype")?.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "f" | "i" | "u" | "b") {
        let dtype = arr.getattr("dtype")?.str()?.to_string();
        return Err(type_err(format!("dtype {dtype} (complex, text and object arrays are refused)")));
    }
    let ndim: usize = arr.getattr("ndim")?.extract()?;
    if ndim != 1 {
        return Err(config_err(py, format!("`{what}` must be 1-D, got {ndim} dimensions")));
    }
    let arr = arr.call_method1("astype", ("float64",))?;
    let arr: PyReadonlyArray1<'_, f64> = arr.extract().map_err(|e: PyErr| type_err(e.to_string()))?;
    let v = Vector::from_iterator(arr.len(), arr.as_array().iter().copied());
    if let Some(n) = len
        && v.len() != n
    {
        return Err(config_err(py, format!("`{what}` must have length {n}, got {}", v.len())));
    }
    Ok(v)
}

fn type_name(a: &Bound<'_, PyAny>) -> String {
    a.get_type().name().map_or_else(|_| "?".to_string(), |n| n.to_string())
}

/// A Python integer argument as given (numpy integers too): `None` when it
/// does not fit in an `i64`. Bools and floats are a `TypeError`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Int(pub Option<i64>);

impl<'a, 'py> FromPyObject<'a, 'py> for Int {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        let not_int = || PyTypeError::new_err(format!("expected an integer, got {}", type_name(&obj)));
        if obj.is_instance_of::<PyBool>() || obj.is_instance_of::<PyFloat>() {
            return Err(not_int());
        }
        match obj.extract::<i64>() {
            Ok(n) => Ok(Int(Some(n))),
            Err(e) if e.is_instance_of::<pyo3::exceptions::PyOverflowError>(obj.py()) => Ok(Int(None)),
            Err(_) => Err(not_int()),
        }
    }
}

/// A count (`n`, `max_iter`, sizes): negative, huge or above `max` is a
/// `ConfigError` naming `what` (never an `OverflowError`).
pub fn count(py: Python<'_>, what: &str, v: Int, max: usize) -> PyResult<usize> {
    v.0.and_then(|n| usize::try_from(n).ok()).filter(|&n| n <= max).ok_or_else(|| {
        let given = v.0.map_or_else(|| "an integer beyond 64 bits".to_string(), |n| n.to_string());
        config_err(py, format!("`{what}` must be 0 to {max}, got {given}"))
    })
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

/// A JSON value of a Python configuration value at `path`: dicts with
/// string keys, lists and tuples, numpy arrays and scalars (of real dtypes),
/// bools, ints, floats, strings and None. NaN and infinities are a
/// `ConfigError` naming the field (JSON has no such numbers), anything else
/// (complex, sets, objects) a `TypeError`.
pub fn to_json(py: Python<'_>, v: &Bound<'_, PyAny>, path: &str) -> PyResult<serde_json::Value> {
    use serde_json::Value;
    let at = if path.is_empty() { "the configuration".to_string() } else { format!("`{path}`") };
    if v.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = v.cast::<PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(Value::String(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        if let Ok(i) = v.extract::<i64>() {
            return Ok(Value::from(i));
        }
        if let Ok(u) = v.extract::<u64>() {
            return Ok(Value::from(u));
        }
        return Err(config_err(py, format!("{at}: the integer {} is out of range", v.str()?)));
    }
    if v.is_instance_of::<PyFloat>() {
        let f: f64 = v.extract()?;
        return serde_json::Number::from_f64(f)
            .map(Value::Number)
            .ok_or_else(|| config_err(py, format!("{at}: {f} is not allowed (NaN or an infinity)")));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut out = serde_json::Map::new();
        for (k, item) in d.iter() {
            let Ok(key) = k.extract::<String>() else {
                return Err(PyTypeError::new_err(format!(
                    "{at}: keys must be strings, got {}",
                    type_name(&k)
                )));
            };
            let sub = if path.is_empty() { key.clone() } else { format!("{path}.{key}") };
            out.insert(key, to_json(py, &item, &sub)?);
        }
        return Ok(Value::Object(out));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let mut out = Vec::new();
        for (i, item) in v.try_iter()?.enumerate() {
            out.push(to_json(py, &item?, &format!("{path}[{i}]"))?);
        }
        return Ok(Value::Array(out));
    }
    // numpy arrays and scalars: by dtype kind.
    if let Ok(dtype) = v.getattr("dtype")
        && let Ok(kind) = dtype.getattr("kind").and_then(|k| k.extract::<String>())
    {
        if !matches!(kind.as_str(), "f" | "i" | "u" | "b") {
            return Err(PyTypeError::new_err(format!(
                "{at}: numpy dtype {} is refused (complex, text and object values are not numbers)",
                dtype.str()?
            )));
        }
        let plain = v.call_method0("tolist")?;
        return to_json(py, &plain, path);
    }
    Err(PyTypeError::new_err(format!(
        "{at}: expected a number, string, bool, list or dict, got {}",
        type_name(v)
    )))
}

/// A Rust configuration struct from a Python dict (through a JSON value,
/// so that unknown keys and wrong types are rejected as in Rust), or its
/// default. Errors name the field: a wrong type is a `TypeError`, a wrong
/// value or an unknown key a `ConfigError`.
pub fn from_dict<T: serde::de::DeserializeOwned + Default>(
    py: Python<'_>,
    d: Option<&Bound<'_, PyAny>>,
) -> PyResult<T> {
    let Some(d) = d else { return Ok(T::default()) };
    if d.is_none() {
        return Ok(T::default());
    }
    if !d.is_instance_of::<PyDict>() {
        return Err(PyTypeError::new_err(format!("expected a dict, got {}", type_name(d))));
    }
    from_value(to_json(py, d, "")?)
}

/// The text of the file at `path` (a configuration, study or limb file); a
/// `ConfigError` naming the path when it cannot be read.
pub fn read_text(py: Python<'_>, path: &str) -> PyResult<String> {
    std::fs::read_to_string(path).map_err(|e| config_err(py, format!("{path}: {e}")))
}

/// A Rust value from a JSON value, with the error mapping of [`from_dict`].
pub fn from_value<T: serde::de::DeserializeOwned>(v: serde_json::Value) -> PyResult<T> {
    Ok(limb_sim::parse::from_value(v).map_err(crate::errors::Error::from)?)
}

/// Lock `m` without holding the GIL while waiting (another thread may hold
/// the lock while it runs without the GIL and then need the GIL back).
pub fn lock<'a, T: Send>(py: Python<'_>, what: &str, m: &'a Mutex<T>) -> PyResult<MutexGuard<'a, T>> {
    loop {
        match m.try_lock() {
            Ok(g) => return Ok(g),
            Err(TryLockError::WouldBlock) => py.detach(|| drop(m.lock())),
            Err(TryLockError::Poisoned(_)) => {
                return Err(raise(
                    py,
                    Exc::Limb,
                    format!("{what}: an earlier call failed inside; make a new one"),
                ));
            }
        }
    }
}

/// Run `f` and turn a panic into a `LimbError` (a last line of defence:
/// every input is validated before it reaches code that could panic).
pub fn guard<T, E: Into<crate::errors::Error>>(
    py: Python<'_>,
    f: impl FnOnce() -> Result<T, E>,
) -> crate::errors::Result<T> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(r) => r.map_err(Into::into),
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown".into());
            Err(raise(py, Exc::Limb, format!("internal error (please report it): {what}")).into())
        }
    }
}

/// Run `f` on another thread without the GIL while this one checks for
/// signals every 20 ms: Ctrl-C sets `stop` (which `f` must honour), waits
/// for `f` to end and raises `KeyboardInterrupt`. A panic in `f` is a
/// `LimbError`.
pub fn interruptible<T: Send>(py: Python<'_>, f: impl FnOnce(&AtomicBool) -> T + Send) -> PyResult<T> {
    let stop = AtomicBool::new(false);
    std::thread::scope(|s| {
        let handle = s.spawn(|| f(&stop));
        let mut interrupted = None;
        while !handle.is_finished() {
            py.detach(|| std::thread::sleep(std::time::Duration::from_millis(20)));
            if interrupted.is_none()
                && let Err(e) = py.check_signals()
            {
                stop.store(true, Ordering::Relaxed);
                interrupted = Some(e);
            }
        }
        let out = py.detach(|| handle.join());
        if let Some(e) = interrupted {
            return Err(e);
        }
        out.map_err(|_| raise(py, Exc::Limb, "internal error (please report it): a worker panicked".into()))
    })
}

/// A Python object (dicts, lists, numbers) from a serializable Rust value.
pub fn to_py<'py>(py: Python<'py>, v: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let json = serde_json::to_string(v).map_err(|e| raise(py, Exc::Simulation, e.to_string()))?;
    py.import("json")?.call_method1("loads", (json,))
}

/// A safety event's kind as Python sees it everywhere: `{"kind": name,
/// ...its fields}` (the kind a string, its details beside it; a sensor
/// fault's `fault` stays as serde writes it).
pub fn kind_value(kind: &limb_mpc::SafetyEventKind) -> serde_json::Map<String, serde_json::Value> {
    let mut out = serde_json::Map::new();
    out.insert("kind".into(), serde_json::Value::String(kind.name().into()));
    if let Ok(serde_json::Value::Object(tagged)) = serde_json::to_value(kind) {
        for (_, inner) in tagged {
            if let serde_json::Value::Object(fields) = inner {
                out.extend(fields);
            }
        }
    }
    out
}

/// A safety event as a flat dict: `t_s`, `kind` (its name), the kind's
/// fields and `response`.
pub fn event_value(e: &limb_mpc::SafetyEvent) -> serde_json::Value {
    let mut out = kind_value(&e.kind);
    out.insert("t_s".into(), serde_json::json!(e.t_s));
    out.insert("response".into(), serde_json::to_value(e.response).unwrap_or(serde_json::Value::Null));
    serde_json::Value::Object(out)
}

/// Events as a list of flat dicts ([`event_value`]).
pub fn events_to_py<'py>(py: Python<'py>, events: &[limb_mpc::SafetyEvent]) -> PyResult<Bound<'py, PyAny>> {
    to_py(py, &events.iter().map(event_value).collect::<Vec<_>>())
}
