//! `LimbModel` and `leg()`.

use limb_model::{
    ContactSet, EquilibriumOptions, LimbModel, LimbParams, Linearization, PassiveModel, Stiffness,
};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use crate::errors::Result;
use pyo3::types::{PyDict, PyTuple};

use crate::convert::{config_err, guard, mat_out, to_py, vec_in, vec_out};

/// A planar serial-chain limb with its contacts (Chow & Kemp, Section III).
/// Angles are absolute link angles from the horizontal, rad.
#[pyclass(name = "LimbModel", module = "limb_mpc._core", frozen)]
#[derive(Debug, Clone)]
pub struct PyLimbModel {
    pub(crate) inner: LimbModel,
}

fn stiffness(model: &LimbModel, k: f64) -> Result<Stiffness> {
    Ok(Stiffness::isotropic(model.num_contacts(), k)?)
}

#[pymethods]
impl PyLimbModel {
    /// Build from a dict `{"params": {...LimbParams...}, "contacts": {...ContactSet...}}`;
    /// missing parts are the paper's leg.
    #[new]
    #[pyo3(signature = (params=None, contacts=None))]
    fn new(
        py: Python<'_>,
        params: Option<&Bound<'_, PyAny>>,
        contacts: Option<&Bound<'_, PyAny>>,
    ) -> Result<Self> {
        let p: LimbParams = match params {
            Some(d) if !d.is_none() => crate::convert::from_dict::<LimbParamsDefault>(py, Some(d))?.0,
            _ => LimbParams::leg(),
        };
        let c: ContactSet = match contacts {
            Some(d) if !d.is_none() => crate::convert::from_dict::<ContactsDefault>(py, Some(d))?.0,
            _ => ContactSet::leg(),
        };
        Ok(Self { inner: LimbModel::new(p, c)? })
    }

    /// Number of links `m`.
    #[getter]
    fn num_links(&self) -> usize {
        self.inner.num_links()
    }

    /// Number of contacts `n`.
    #[getter]
    fn num_contacts(&self) -> usize {
        self.inner.num_contacts()
    }

    /// The parameters as a dict.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyAny>> {
        Ok(to_py(py, self.inner.params())?)
    }

    /// Contact positions `x(q)`, stacked `(2n,)`, m.
    fn contact_positions<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> Result<Bound<'py, PyArray1<f64>>> {
        let q = vec_in(py, "q", q, Some(self.inner.num_links()))?;
        Ok(vec_out(py, &self.inner.contact_positions(&q)?))
    }

    /// The contact Jacobian `J = dx/dq`, `(2n, m)`.
    fn jacobian<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> Result<Bound<'py, PyArray2<f64>>> {
        let q = vec_in(py, "q", q, Some(self.inner.num_links()))?;
        Ok(mat_out(py, &self.inner.contact_jacobian(&q)?)?)
    }

    /// The gravity vector `g(q) = dV/dq`, `(m,)`, N m.
    fn gravity<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> Result<Bound<'py, PyArray1<f64>>> {
        let q = vec_in(py, "q", q, Some(self.inner.num_links()))?;
        Ok(vec_out(py, &self.inner.gravity(&q)?))
    }

    /// `(dq_dxeq, df_dxeq)` (Eq. 17, 19) at `q` with isotropic stiffness
    /// `stiffness` N/m. `exact=True` keeps the `(dJ^T/dq) f` term, with `forces`
    /// (stacked `(2n,)`, N) or, if None, the normal-only support forces at `q`.
    #[pyo3(signature = (q, stiffness=1000.0, exact=false, forces=None))]
    fn linearize<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        stiffness: f64,
        exact: bool,
        forces: Option<&Bound<'py, PyAny>>,
    ) -> Result<Bound<'py, PyTuple>> {
        let qv = vec_in(py, "q", q, Some(self.inner.num_links()))?;
        let k = self::stiffness(&self.inner, stiffness)?;
        // The paper's form does not use the forces.
        let f = if exact {
            self.forces_or_support(py, forces, &qv, &k)?
        } else {
            limb_model::Vector::zeros(2 * self.inner.num_contacts())
        };
        let form = if exact { Linearization::Exact } else { Linearization::ConstantJacobian };
        let lin = guard(py, || self.inner.linearize(&qv, &k, &f, form))?;
        Ok(PyTuple::new(py, [mat_out(py, &lin.dq_dxeq)?.into_any(), mat_out(py, &lin.df_dxeq)?.into_any()])?)
    }

    /// Solve the quasistatic equilibrium (Eq. 6) for `q` from `q0`.
    #[pyo3(signature = (x_eq, q0, stiffness=1000.0))]
    fn equilibrium<'py>(
        &self,
        py: Python<'py>,
        x_eq: &Bound<'py, PyAny>,
        q0: &Bound<'py, PyAny>,
        stiffness: f64,
    ) -> Result<Bound<'py, PyArray1<f64>>> {
        let x = vec_in(py, "x_eq", x_eq, Some(2 * self.inner.num_contacts()))?;
        let q0 = vec_in(py, "q0", q0, Some(self.inner.num_links()))?;
        let k = self::stiffness(&self.inner, stiffness)?;
        let sol = guard(py, || self.inner.equilibrium(&x, &k, &q0, &EquilibriumOptions::default()))?;
        Ok(vec_out(py, &sol.q))
    }

    /// Normal-only support at `q`: a dict with `normal_forces_n`, `forces_n`, `x_eq` arrays.
    #[pyo3(signature = (q, stiffness=1000.0))]
    fn support<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        stiffness: f64,
    ) -> Result<Bound<'py, PyDict>> {
        let qv = vec_in(py, "q", q, Some(self.inner.num_links()))?;
        let k = self::stiffness(&self.inner, stiffness)?;
        let s = guard(py, || self.inner.support(&qv, &k))?;
        let d = PyDict::new(py);
        d.set_item("normal_forces_n", vec_out(py, &s.normal_forces_n))?;
        d.set_item("forces_n", vec_out(py, &s.forces_n))?;
        d.set_item("x_eq", vec_out(py, &s.x_eq))?;
        Ok(d)
    }

    /// Static stability at `q` held by contact forces `forces` (on the limb,
    /// stacked `nd`, N; default: the normal-only support): a dict with
    /// `min_eigenvalue_nm_per_rad` (float; negative means unstable), `mode`,
    /// `grad_q`, `grad_f` (arrays) and `hessian` (the exact Eq. 16 matrix).
    #[pyo3(signature = (q, stiffness=1000.0, forces=None))]
    fn stability<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        stiffness: f64,
        forces: Option<&Bound<'py, PyAny>>,
    ) -> Result<Bound<'py, PyDict>> {
        let qv = vec_in(py, "q", q, Some(self.inner.num_links()))?;
        let k = self::stiffness(&self.inner, stiffness)?;
        let f = self.forces_or_support(py, forces, &qv, &k)?;
        let s = guard(py, || self.inner.stability(&qv, &k, &f))?;
        let d = PyDict::new(py);
        d.set_item("min_eigenvalue_nm_per_rad", s.min_eigenvalue_nm_per_rad)?;
        d.set_item("mode", vec_out(py, &s.mode))?;
        d.set_item("grad_q", vec_out(py, &s.grad_q))?;
        d.set_item("grad_f", vec_out(py, &s.grad_f))?;
        d.set_item("hessian", mat_out(py, &s.hessian)?)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        let p = self.inner.params();
        let links: Vec<String> =
            p.links.iter().map(|l| format!("({:.3} m, {:.2} kg)", l.length_m, l.mass_kg)).collect();
        format!("LimbModel(links=[{}], contacts={})", links.join(", "), self.inner.num_contacts())
    }
}

impl PyLimbModel {
    /// The `forces` argument (stacked `(2n,)`, N) or, when it is None, the
    /// normal-only support forces at `q`.
    fn forces_or_support(
        &self,
        py: Python<'_>,
        forces: Option<&Bound<'_, PyAny>>,
        q: &limb_model::Vector,
        k: &Stiffness,
    ) -> Result<limb_model::Vector> {
        match forces {
            Some(f) if !f.is_none() => Ok(vec_in(py, "forces", f, Some(2 * self.inner.num_contacts()))?),
            _ => Ok(guard(py, || self.inner.support(q, k))?.forces_n),
        }
    }
}

/// `LimbParams` with the leg as its default (for dict conversion).
#[derive(serde::Deserialize)]
#[serde(transparent)]
struct LimbParamsDefault(LimbParams);
impl Default for LimbParamsDefault {
    fn default() -> Self {
        Self(LimbParams::leg())
    }
}

#[derive(serde::Deserialize)]
#[serde(transparent)]
struct ContactsDefault(ContactSet);
impl Default for ContactsDefault {
    fn default() -> Self {
        Self(ContactSet::leg())
    }
}

/// The paper's leg model, or with `body_mass_kg` and `height_m` (and `sex`,
/// `"male"` by default) a person's leg from de Leva's tables
/// (`LimbParams::leg_from_body`), with optional overrides: `thigh_length_m`,
/// `thigh_mass_kg`, `thigh_radius_m`, `shank_length_m`, `shank_mass_kg`,
/// `shank_radius_m`, `mass_factor`, `length_factor`, `passive`
/// (`"none"` or `"riener_edrich1999"`). Unknown keys raise ConfigError.
#[pyfunction]
#[pyo3(signature = (**overrides))]
pub fn leg(py: Python<'_>, overrides: Option<&Bound<'_, PyDict>>) -> Result<PyLimbModel> {
    let mut p = LimbParams::leg();
    let (mut mass, mut length) = (1.0, 1.0);
    // A person: body mass, height and sex through de Leva's tables first,
    // the other keys on top.
    if let Some(o) = overrides
        && let Some((m, h, sex)) = person(py, o)?
    {
        p = LimbParams::leg_from_body(m, h, sex)?;
    }
    if let Some(o) = overrides {
        for (k, v) in o.iter() {
            let key: String = k.extract()?;
            if matches!(key.as_str(), "body_mass_kg" | "height_m" | "sex") {
                continue;
            }
            if key == "passive" {
                let s: String = v.extract()?;
                p.passive = match s.as_str() {
                    "none" => PassiveModel::None,
                    "riener_edrich1999" => PassiveModel::RienerEdrich1999,
                    other => return Err(config_err(py, format!("unknown passive model `{other}`"))),
                };
                continue;
            }
            let x: f64 =
                v.extract().map_err(|_| config_err::<PyErr, _>(py, format!("`{key}` must be a number")))?;
            match key.as_str() {
                "thigh_length_m" => {
                    p.links[0].length_m = x;
                    p.links[0].com_m = 0.5 * x;
                }
                "thigh_mass_kg" => p.links[0].mass_kg = x,
                "thigh_radius_m" => p.links[0].radius_m = x,
                "shank_length_m" => {
                    p.links[1].length_m = x;
                    p.links[1].com_m = 0.5 * x;
                }
                "shank_mass_kg" => p.links[1].mass_kg = x,
                "shank_radius_m" => p.links[1].radius_m = x,
                "passive_scale" => p.passive_scale = x,
                "mass_factor" => mass = x,
                "length_factor" => length = x,
                other => return Err(config_err(py, format!("unknown leg parameter `{other}`"))),
            }
        }
    }
    let p = p.scaled(mass, length)?;
    Ok(PyLimbModel { inner: LimbModel::new(p, ContactSet::leg())? })
}

/// A person's `body_mass_kg`, `height_m` and optional `sex` from `o`, if
/// given (`None` when neither is); the two go together.
fn person(py: Python<'_>, o: &Bound<'_, PyDict>) -> Result<Option<(f64, f64, limb_model::Sex)>> {
    let get = |k: &str| o.get_item(k).ok().flatten();
    match (get("body_mass_kg"), get("height_m")) {
        (Some(m), Some(h)) => {
            let m: f64 =
                m.extract().map_err(|_| config_err::<PyErr, _>(py, "`body_mass_kg` must be a number"))?;
            let h: f64 =
                h.extract().map_err(|_| config_err::<PyErr, _>(py, "`height_m` must be a number"))?;
            let sex = match get("sex").map(|s| s.extract::<String>()).transpose() {
                Ok(None) => limb_model::Sex::Male,
                Ok(Some(s)) if s == "male" => limb_model::Sex::Male,
                Ok(Some(s)) if s == "female" => limb_model::Sex::Female,
                _ => return Err(config_err(py, "`sex` must be \"male\" or \"female\"")),
            };
            Ok(Some((m, h, sex)))
        }
        (None, None) if get("sex").is_none() => Ok(None),
        _ => Err(config_err(py, "`body_mass_kg` and `height_m` go together (with an optional `sex`)")),
    }
}

/// An arm (upper arm, forearm with hand; `limb_model::arm`): de Leva's
/// reference male, or a person's from `body_mass_kg`, `height_m` and `sex`,
/// with its two pads (`ContactSet::arm`). Unknown keys raise ConfigError.
/// Its joint limits for the controller are `MpcParams`' `joint_limits`
/// (`"shoulder"` and `"elbow"`: `limb_mpc.arm_joint_limits()`).
#[pyfunction]
#[pyo3(signature = (**person_keys))]
pub fn arm(py: Python<'_>, person_keys: Option<&Bound<'_, PyDict>>) -> Result<PyLimbModel> {
    let mut p = LimbParams::arm();
    if let Some(o) = person_keys {
        for (k, _) in o.iter() {
            let key: String = k.extract()?;
            if !matches!(key.as_str(), "body_mass_kg" | "height_m" | "sex") {
                return Err(config_err(py, format!("unknown arm parameter `{key}`")));
            }
        }
        if let Some((m, h, sex)) = person(py, o)? {
            p = LimbParams::arm_from_body(m, h, sex)?;
        }
    }
    let contacts = ContactSet::arm(&p);
    Ok(PyLimbModel { inner: LimbModel::new(p, contacts)? })
}

/// The arm's joint limits for `MpcParams(joint_limits=...)`: the shoulder's
/// and the elbow's (`limb_mpc::JointLimit::arm_shoulder`, `arm_elbow`), as
/// dicts.
#[pyfunction]
pub fn arm_joint_limits(py: Python<'_>) -> Result<Bound<'_, PyAny>> {
    let limits = vec![limb_mpc::JointLimit::arm_shoulder(), limb_mpc::JointLimit::arm_elbow()];
    Ok(crate::convert::to_py(py, &limits)?)
}
