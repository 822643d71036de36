//! `Limb` and `limb()`: a limb description (`limb_model::LimbDescription`)
//! from a preset name, a TOML or JSON file, or a dict, and what is derived
//! from it (the model, the controller's joint limits).

use limb_model::LimbDescription;
use limb_mpc::JointLimit;
use pyo3::prelude::*;

use crate::errors::Result;
use pyo3::types::{PyDict, PyString};

use crate::convert::{config_err, from_value, read_text, to_json, to_py};
use crate::model::PyLimbModel;

/// A planar limb as one description: links, joints, contacts.
#[pyclass(name = "Limb", module = "limb_mpc._core", frozen)]
#[derive(Debug, Clone)]
pub struct PyLimb {
    pub(crate) inner: LimbDescription,
}

/// The description named by `source`: a `Limb`, `"leg"` or `"arm"` (the
/// presets), a path ending in `.toml` or `.json`, or a dict.
pub(crate) fn description(py: Python<'_>, source: &Bound<'_, PyAny>) -> Result<LimbDescription> {
    if let Ok(l) = source.cast::<PyLimb>() {
        return Ok(l.get().inner.clone());
    }
    let value = if source.is_instance_of::<PyString>() {
        let s: String = source.extract()?;
        match s.as_str() {
            "leg" => return Ok(LimbDescription::leg()),
            "arm" => return Ok(LimbDescription::arm()),
            path => {
                let (json, toml) = (path.ends_with(".json"), path.ends_with(".toml"));
                if !(json || toml) {
                    return Err(config_err(
                        py,
                        format!(
                            "`source` must be \"leg\", \"arm\", a .toml or .json path or a dict, got {path:?}"
                        ),
                    ));
                }
                let text = read_text(py, path)?;
                if json {
                    serde_json::from_str(&text)
                        .map_err(|e| config_err::<PyErr, _>(py, format!("{path}: {e}")))?
                } else {
                    limb_sim::parse::toml_value(&text)
                        .map_err(|e| config_err::<PyErr, _>(py, format!("{path}: {e}")))?
                }
            }
        }
    } else if source.is_instance_of::<PyDict>() {
        to_json(py, source, "")?
    } else {
        return Err(pyo3::exceptions::PyTypeError::new_err(
            "`source` must be a preset name, a .toml or .json path, or a dict",
        )
        .into());
    };
    let d: LimbDescription = from_value(value)?;
    d.validate()?;
    Ok(d)
}

#[pymethods]
impl PyLimb {
    /// A limb from `source`: `"leg"`, `"arm"`, a `.toml`/`.json` path or a dict.
    #[new]
    fn new(py: Python<'_>, source: &Bound<'_, PyAny>) -> Result<Self> {
        Ok(Self { inner: description(py, source)? })
    }

    /// The chain between `base_link` and `tip_link` of the URDF file at
    /// `path`, projected onto the base link's x-z plane
    /// (`LimbDescription::from_urdf`), with the pads `contacts` (a list of
    /// `{"link", "distance_m"}`) and `radius_m` for links without a
    /// collision cylinder.
    #[staticmethod]
    #[pyo3(signature = (path, base_link, tip_link, contacts, radius_m = 0.05))]
    fn from_urdf(
        py: Python<'_>,
        path: &str,
        base_link: &str,
        tip_link: &str,
        contacts: &Bound<'_, PyAny>,
        radius_m: f64,
    ) -> Result<Self> {
        let xml = read_text(py, path)?;
        let contacts: Vec<limb_model::Contact> = from_value(to_json(py, contacts, "contacts")?)?;
        Ok(Self { inner: LimbDescription::from_urdf(&xml, base_link, tip_link, contacts, radius_m)? })
    }

    /// The description's name.
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    /// The model derived from the description.
    #[getter]
    fn model(&self) -> Result<PyLimbModel> {
        Ok(PyLimbModel { inner: self.inner.model()? })
    }

    /// The controller's joint-limit rows (`MpcParams(joint_limits=...)`).
    #[getter]
    fn joint_limits<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyAny>> {
        Ok(to_py(py, &JointLimit::of_limb(&self.inner))?)
    }

    /// The description as a dict (what a `.json` limb file holds).
    fn to_dict<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyAny>> {
        Ok(to_py(py, &self.inner)?)
    }

    fn __repr__(&self) -> String {
        format!(
            "Limb({:?}, links={}, contacts={})",
            self.inner.name,
            self.inner.num_links(),
            self.inner.contacts.len()
        )
    }
}

/// A limb from `source`: `"leg"`, `"arm"`, a `.toml`/`.json` path or a dict
/// (the same as `Limb(source)`).
#[pyfunction]
pub fn limb(py: Python<'_>, source: &Bound<'_, PyAny>) -> Result<PyLimb> {
    PyLimb::new(py, source)
}

/// The trial a `limb=` argument starts from, with the controller preset
/// `preset`: None or `"leg"` the ragdoll leg's (the paper's world),
/// `"arm"` and `"leg3"` those presets' (`limb_sim::LimbPreset::trial`), a
/// `Limb`, a path or a dict that limb's (`TrialConfig::for_any_limb`).
pub(crate) fn limb_trial(
    py: Python<'_>,
    limb: Option<&Bound<'_, PyAny>>,
    preset: limb_mpc::Preset,
) -> Result<limb_sim::TrialConfig> {
    let Some(limb) = limb.filter(|l| !l.is_none()) else {
        return Ok(limb_sim::TrialConfig::for_preset(preset));
    };
    if limb.is_instance_of::<PyString>() {
        let name: String = limb.extract()?;
        if let Ok(p) = limb_sim::LimbPreset::from_name(&name) {
            return Ok(p.trial(preset)?);
        }
    }
    Ok(limb_sim::TrialConfig::for_any_limb(&description(py, limb)?, preset)?)
}
