//! `QpSolver`: the controller's QP wrapper (Clarabel behind a warm active
//! set) on its own, for a caller's own QP of the same shape.

use std::sync::Mutex;

use limb_model::Vector;
use limb_mpc::{QpMethod, QpSolverUsed};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::control::MAX_SOLVER_ITER;
use crate::convert::{Int, config_err, count, guard, lock, vec_in, vec_out};
use crate::errors::Result;

/// Our Clarabel QP wrapper on its own: `minimise 1/2 x'Px + c'x` subject to
/// `G x <= h`, with a fixed dense pattern, set up on the first solve and
/// updated on every later one (as the controller does). With
/// `method="warm_active_set"` each solve first tries the active-set solve
/// warm-started from the previous solve's active set (certified by the KKT
/// conditions), then Clarabel, as the controller's default does.
#[pyclass(name = "QpSolver", module = "limb_mpc._core", frozen)]
pub struct PyQpSolver {
    state: Mutex<QpState>,
    n: usize,
    m: usize,
    warm_active_set: bool,
}

/// What a `QpSolver` changes as it solves.
struct QpState {
    inner: limb_mpc::solver::FixedPatternQp,
    warm: Vec<usize>,
    last_solver: QpSolverUsed,
}

fn mat_in(
    py: Python<'_>,
    what: &str,
    a: &Bound<'_, PyAny>,
    shape: (usize, usize),
) -> Result<limb_model::Matrix> {
    // Rows as 1-D vectors through the same checks as `vec_in` (types,
    // dtypes, finiteness), so that lists of lists and any real dtype work.
    let np = py.import("numpy")?;
    let arr = np
        .call_method1("asarray", (a,))
        .map_err(|e| pyo3::exceptions::PyTypeError::new_err(format!("`{what}` must be a 2-D array: {e}")))?;
    let ndim: usize = arr.getattr("ndim")?.extract()?;
    let dims: Vec<usize> = arr.getattr("shape")?.extract()?;
    if ndim != 2 || (dims[0], dims[1]) != shape {
        return Err(config_err(py, format!("`{what}` must have shape {shape:?}, got {dims:?}")));
    }
    let mut m = limb_model::Matrix::zeros(shape.0, shape.1);
    for i in 0..shape.0 {
        let row = vec_in(py, &format!("{what}[{i}]"), &arr.get_item(i)?, Some(shape.1))?;
        m.row_mut(i).copy_from(&row.transpose());
    }
    Ok(m)
}

#[pymethods]
impl PyQpSolver {
    /// A solver for `n` variables and `m` inequality rows; `method` is
    /// `"clarabel"` or `"warm_active_set"`.
    #[new]
    #[pyo3(signature = (n, m, max_iter=Int(Some(100)), method="clarabel"))]
    fn new(py: Python<'_>, n: Int, m: Int, max_iter: Int, method: &str) -> Result<Self> {
        let n = count(py, "n", n, limb_mpc::solver::MAX_QP_VARS)?;
        let m = count(py, "m", m, limb_mpc::solver::MAX_QP_ROWS)?;
        let max_iter = count(py, "max_iter", max_iter, MAX_SOLVER_ITER)? as u32;
        let method: QpMethod = serde_json::from_value(serde_json::Value::String(method.into()))
            .map_err(|e| config_err::<PyErr, _>(py, format!("`method`: {e}")))?;
        let warm_active_set = method == QpMethod::WarmActiveSet;
        let inner = limb_mpc::solver::FixedPatternQp::new(n, m, Vec::new(), max_iter)?;
        Ok(Self {
            state: Mutex::new(QpState { inner, warm: Vec::new(), last_solver: QpSolverUsed::None }),
            n,
            m,
            warm_active_set,
        })
    }

    /// Which solver produced the last solution: `"active_set"` or `"clarabel"`.
    #[getter]
    fn last_solver(&self, py: Python<'_>) -> Result<String> {
        Ok(lock(py, "QpSolver", &self.state)?.last_solver.to_string())
    }

    /// Solve; returns `(x, status, iterations)`.
    fn solve<'py>(
        &self,
        p: &Bound<'py, PyAny>,
        c: &Bound<'py, PyAny>,
        g: &Bound<'py, PyAny>,
        h: &Bound<'py, PyAny>,
    ) -> Result<Bound<'py, PyTuple>> {
        let py = p.py();
        let (n, m) = (self.n, self.m);
        let p = mat_in(py, "P", p, (n, n))?;
        let g = mat_in(py, "G", g, (m, n))?;
        let c = vec_in(py, "c", c, Some(n))?;
        let h = vec_in(py, "h", h, Some(m))?;
        let mut st = lock(py, "QpSolver", &self.state)?;
        if self.warm_active_set {
            let max = limb_mpc::controller::ACTIVE_SET_MAX_CORRECTIONS;
            if let Some(sol) = guard(py, || {
                Ok::<_, PyErr>(limb_mpc::active_set::solve(
                    limb_mpc::active_set::Qp { p: &p, c: &c, g: &g, h: &h },
                    &st.warm,
                    max,
                ))
            })? {
                st.warm = sol.active;
                st.last_solver = QpSolverUsed::ActiveSet;
                let x = vec_out(py, &sol.x).into_any();
                let status = limb_mpc::QpStatus::Solved.to_string().into_pyobject(py)?.into_any();
                let it = sol.corrections.into_pyobject(py)?.into_any();
                return Ok(PyTuple::new(py, [x, status, it])?);
            }
        }
        st.last_solver = QpSolverUsed::Clarabel;
        let out = guard(py, || st.inner.solve(&p, c.as_slice(), &g, h.as_slice()))?;
        st.warm = limb_mpc::active_set::binding_rows(&out.z);
        let x = vec_out(py, &Vector::from_vec(out.x)).into_any();
        let status = limb_mpc::QpStatus::from(out.status).to_string().into_pyobject(py)?.into_any();
        let it = out.iterations.into_pyobject(py)?.into_any();
        Ok(PyTuple::new(py, [x, status, it])?)
    }
}
