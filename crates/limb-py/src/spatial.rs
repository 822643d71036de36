//! `SpatialSupervisor`: the 3D controller, its lift-and-return task and the
//! 3D safety checks (`limb_mpc::spatial::SpatialSupervisor`), one tick at a
//! time, built from a `SpatialTrialConfig` as the 3D trial builds it
//! (`limb_sim3d::SpatialRig`).

use std::sync::Mutex;

use limb_mpc::spatial::{SpatialMeasurement, SpatialSupervisor, patch_forces, pending_settling_m};
use limb_sim3d::{SpatialRig, SpatialTrialConfig, holding_equilibrium};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{guard, lock, real_vector, to_py, vec_out};
use crate::errors::Result;

/// The supervised 3D controller of the spatial leg on two pads: the way to
/// run it on a robot. See `limb_mpc::spatial::SpatialSupervisor` (Rust).
#[pyclass(name = "SpatialSupervisor", module = "limb_mpc._core", frozen)]
pub struct PySpatialSupervisor {
    inner: Mutex<SpatialSupervisor>,
    cfg: SpatialTrialConfig,
    pads: usize,
    dofs: usize,
}

#[pymethods]
impl PySpatialSupervisor {
    /// `SpatialSupervisor(config=None, x_eq=None)`: the lift of `config` (a
    /// `SpatialTrialConfig` dict or TOML path, as `run_trial(limb="leg3d")`
    /// takes: `q_start_rad`, `q_goal_rad`, `hold_s`, `qp`, `follower`,
    /// `safety`, `patch_half_width_m`, the effectors' stiffness in
    /// `world.effector`; unknown keys raise ConfigError), the effectors'
    /// equilibrium positions at `x_eq` (stacked 3 per pad, m) when it
    /// begins; None: those that hold the model at the start with normal
    /// forces alone.
    #[new]
    #[pyo3(signature = (config=None, x_eq=None))]
    fn new(
        py: Python<'_>,
        config: Option<&Bound<'_, PyAny>>,
        x_eq: Option<&Bound<'_, PyAny>>,
    ) -> Result<Self> {
        let doc = crate::sim::config_doc(py, config)?;
        let cfg: SpatialTrialConfig = limb_sim::parse::from_value(doc)?;
        let rig = SpatialRig::of(&cfg)?;
        let pads = rig.effectors.num_effectors();
        let x_eq = match x_eq.filter(|x| !x.is_none()) {
            Some(x) => real_vector(py, "x_eq", x, Some(3 * pads))?,
            None => {
                let start = limb_model::Vector::from_column_slice(&cfg.q_start_rad);
                holding_equilibrium(
                    &limb_model::SpatialModel::leg(),
                    &start,
                    cfg.world.effector.stiffness_n_per_m,
                )?
            }
        };
        let inner = rig.supervisor(&cfg, x_eq)?;
        Ok(Self { inner: Mutex::new(inner), dofs: rig.patches.num_dofs(), cfg, pads })
    }

    /// One tick at time `t_s` with the measured joint coordinates `q` (hip
    /// flexion, abduction, rotation, knee; rad), each pad's force on the
    /// limb `pad_forces_n` (stacked 3 per pad, N: an F/T sensor's
    /// resultant), where across each pad's face it acts
    /// `pressure_offsets_m` (one per pad, m from the face's centre line;
    /// None: the centre), the pads' face centres `pads_m` (stacked 3 per
    /// pad, m), for the settling prediction (`predict_settling`) the
    /// effectors' equilibrium positions now `x_eq` (None: the last
    /// command), and where along each face its force acts
    /// `pressure_along_m` (one per pad, m from the face's centre along the
    /// link; None: not measured, which widens the external-moment check's
    /// band by half of each face). Returns a dict: `command` (`"move"`, `"hold"`,
    /// `"retreat"`, `"done"`), `x_eq` (the equilibrium positions to
    /// command), `mode` and `events` (flat dicts: `t_s`, `kind`, its
    /// fields, `response`).
    #[pyo3(signature = (t_s, q, pad_forces_n, pads_m, pressure_offsets_m=None, x_eq=None, pressure_along_m=None))]
    #[allow(clippy::too_many_arguments)]
    fn tick<'py>(
        &self,
        py: Python<'py>,
        t_s: f64,
        q: &Bound<'py, PyAny>,
        pad_forces_n: &Bound<'py, PyAny>,
        pads_m: &Bound<'py, PyAny>,
        pressure_offsets_m: Option<&Bound<'py, PyAny>>,
        x_eq: Option<&Bound<'py, PyAny>>,
        pressure_along_m: Option<&Bound<'py, PyAny>>,
    ) -> Result<Bound<'py, PyDict>> {
        let nd = 3 * self.pads;
        let q = real_vector(py, "q", q, Some(self.dofs))?;
        let pad_forces = real_vector(py, "pad_forces_n", pad_forces_n, Some(nd))?;
        let pads = real_vector(py, "pads_m", pads_m, Some(nd))?;
        let offsets = match pressure_offsets_m.filter(|o| !o.is_none()) {
            Some(o) => real_vector(py, "pressure_offsets_m", o, Some(self.pads))?.as_slice().to_vec(),
            None => vec![0.0; self.pads],
        };
        let x_eq = x_eq.filter(|x| !x.is_none()).map(|x| real_vector(py, "x_eq", x, Some(nd))).transpose()?;
        let along = pressure_along_m
            .filter(|a| !a.is_none())
            .map(|a| real_vector(py, "pressure_along_m", a, Some(self.pads)))
            .transpose()?;
        let forces = patch_forces(&pad_forces, &offsets, self.cfg.patch_half_width_m)?;
        let tick = {
            let mut sup = lock(py, "SpatialSupervisor", &self.inner)?;
            let pending = match (self.cfg.predict_settling, x_eq) {
                (false, _) => None,
                (true, Some(x)) => Some(x),
                (true, None) => Some(sup.commanded().clone()),
            }
            .map(|x| pending_settling_m(&x, &pads, &pad_forces, self.cfg.world.effector.stiffness_n_per_m));
            let m = SpatialMeasurement {
                t_s,
                q: &q,
                forces_n: &forces,
                pads_m: &pads,
                pending_m: pending.as_ref(),
                pressure_along_m: along.as_ref().map(|a| a.as_slice()),
            };
            // A tick takes tens of microseconds: it runs with the GIL held.
            guard(py, || sup.tick(m))?
        };
        let d = crate::supervisor::command_dict(py, &tick.command, tick.mode, &tick.events)?;
        Ok(d)
    }

    /// Every event so far (list of dicts).
    #[getter]
    fn events<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyAny>> {
        let sup = lock(py, "SpatialSupervisor", &self.inner)?;
        Ok(crate::convert::events_to_py(py, sup.events())?)
    }

    /// `"running"`, `"completed"`, `"refused"` (before the first command:
    /// `limb_mpc::spatial::first_unreachable`) or `"stopped"`.
    #[getter]
    fn outcome<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyAny>> {
        let sup = lock(py, "SpatialSupervisor", &self.inner)?;
        Ok(to_py(py, sup.outcome())?)
    }

    /// What the checks read on the last sane tick (a dict: `mismatch_rad`,
    /// `slip_m`, `force_rate_n_per_s`, `friction_ratio`,
    /// `stability_nm_per_rad`, `external_moment_ratio`; None where not
    /// read).
    #[getter]
    fn readings<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyAny>> {
        let sup = lock(py, "SpatialSupervisor", &self.inner)?;
        Ok(to_py(py, sup.readings())?)
    }

    /// The equilibrium positions last commanded (stacked 3 per pad, m).
    #[getter]
    fn x_eq<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyAny>> {
        let sup = lock(py, "SpatialSupervisor", &self.inner)?;
        Ok(vec_out(py, sup.commanded()).into_any())
    }

    /// Its `SpatialTrialConfig` as a dict, every default filled in.
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> Result<Bound<'py, PyAny>> {
        Ok(to_py(py, &self.cfg)?)
    }

    fn __repr__(&self) -> String {
        format!("SpatialSupervisor(pads={}, joints={})", self.pads, self.dofs)
    }
}

/// The spatial leg as the 3D world builds it (`limb_model::SpatialModel::leg()`
/// and the 3D world's geometry), for another engine to build the same
/// limb from: `links` (each `length_m`, `mass_kg`, `com_m`, `radius_m` and
/// its proximal joint's `axes`, in order, each in the frame the previous
/// ones turned), `contacts` (each `link`, `point_m` and outward `normal`
/// in its link's frame), `gravity_mps2` (a vector), `ranges_rad` (each
/// joint coordinate's), `slab_thickness_m` (the flat underside a pad
/// presses). With `q` (4 joint coordinates, rad): also `contact_m`, the
/// contacts' world positions there (stacked 3n, m).
#[pyfunction]
#[pyo3(signature = (q=None))]
pub fn spatial_leg<'py>(py: Python<'py>, q: Option<&Bound<'py, PyAny>>) -> Result<Bound<'py, PyAny>> {
    let model = limb_model::SpatialModel::leg();
    let planar = limb_model::LimbParams::leg();
    let links: Vec<serde_json::Value> = model
        .links()
        .iter()
        .zip(&planar.links)
        .map(|(l, p)| {
            serde_json::json!({
                "length_m": l.length_m, "mass_kg": l.mass_kg, "com_m": l.com_m,
                "radius_m": p.radius_m, "axes": l.axes,
            })
        })
        .collect();
    let contacts: Vec<serde_json::Value> = model
        .contacts()
        .iter()
        .map(|c| serde_json::json!({"link": c.link, "point_m": c.point_m, "normal": c.normal}))
        .collect();
    let mut doc = serde_json::json!({
        "links": links,
        "contacts": contacts,
        "gravity_mps2": [0.0, -planar.gravity_mps2, 0.0],
        "ranges_rad": limb_model::spatial::LEG3D_RANGES_RAD,
        "slab_thickness_m": limb_sim3d::SLAB_THICKNESS_M,
    });
    if let Some(q) = q {
        let q = real_vector(py, "q", q, Some(model.num_dofs()))?;
        let x = model.contact_positions(&q)?;
        doc["contact_m"] = serde_json::json!(x.as_slice());
    }
    Ok(to_py(py, &doc)?)
}

/// The trials of a 3D study, as `study3d` runs them (dicts of
/// `limb_sim3d::study::SpatialStudyTrial`: `name`, `kind`, `mass_error`,
/// `config`): `"reported"` the goal grid and Table I's design, and both
/// again with realistic sensing (`limb_sim3d::study::reported`; a
/// `config`'s `sensing` is applied by `run_trial_in` around the world), `"tuning"`
/// the tuning set at each candidate friction coefficient of the
/// controller, with realistic sensing at each candidate observer gain, and
/// both at each candidate friction recovery (`limb_sim3d::tuning::runs`). Run each `config` in any
/// 3D world and make its record with `spatial_record`.
#[pyfunction]
pub fn spatial_study<'py>(py: Python<'py>, study: &str) -> Result<Bound<'py, PyAny>> {
    use limb_sim3d::study;
    let trials: Vec<study::SpatialStudyTrial> = match study {
        "reported" => study::reported(),
        "tuning" => limb_sim3d::tuning::runs(&study::paper_stiffness()),
        other => {
            return Err(crate::errors::raise(
                py,
                crate::errors::Exc::Config,
                format!("study: `reported` or `tuning`, got {other:?}"),
            )
            .into());
        }
    };
    Ok(to_py(py, &trials)?)
}

/// Append a 3D study's record (`spatial_record`'s, its `world` set by the
/// world that ran it) to the partial file beside the records at `records`
/// as its trial finishes (`limb_sim3d::records::append_record`: one line,
/// synced to the disk), so that a run stopped part way keeps it; returns
/// the partial file's path.
#[pyfunction]
pub fn append_spatial_record(py: Python<'_>, records: &str, record: &Bound<'_, PyAny>) -> Result<String> {
    let record: limb_sim3d::study::SpatialRecord =
        crate::convert::from_value(crate::convert::to_json(py, record, "record")?)?;
    let partial = limb_sim3d::records::partial_path(std::path::Path::new(records));
    limb_sim3d::records::append_record(&partial, &record)?;
    Ok(partial.display().to_string())
}

/// The records a run stopped part way left in the partial file beside the
/// records at `records` that this build made
/// (`limb_sim3d::records::finished_records`: records of another build and
/// a line a kill cut short left out; no partial file, none).
#[pyfunction]
pub fn finished_spatial_records<'py>(py: Python<'py>, records: &str) -> Result<Bound<'py, PyAny>> {
    let partial = limb_sim3d::records::partial_path(std::path::Path::new(records));
    Ok(to_py(py, &limb_sim3d::records::finished_records(&partial)?)?)
}

/// Write a finished run's 3D study `records` whole to `path`, in their
/// order (`limb_sim3d::records::write_records`: through a temporary file,
/// so a reader never sees half of it), and remove the partial file its
/// trials were appended to.
#[pyfunction]
pub fn write_spatial_records(py: Python<'_>, path: &str, records: &Bound<'_, PyAny>) -> Result<()> {
    let records: Vec<limb_sim3d::study::SpatialRecord> =
        crate::convert::from_value(crate::convert::to_json(py, records, "records")?)?;
    let path = std::path::Path::new(path);
    limb_sim3d::records::write_records(path, &records)?;
    let partial = limb_sim3d::records::partial_path(path);
    match std::fs::remove_file(&partial) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            Err(limb_sim3d::Sim3dError::Simulation(format!("{}: {e}", partial.display())).into())
        }
        _ => Ok(()),
    }
}

/// A 3D study trial's record (`limb_sim3d::study::SpatialRecord`, the
/// line `study3d` reads): `trial` one of `spatial_study`'s, `summary` what
/// its run measured (a `SpatialTrialResult`'s `summary`), whether the
/// world's true leg can be held at its goal, and the build of the 3D code
/// that made it (`limb_sim3d::fingerprint::FINGERPRINT`).
#[pyfunction]
pub fn spatial_record<'py>(
    py: Python<'py>,
    trial: &Bound<'py, PyAny>,
    summary: &Bound<'py, PyAny>,
) -> Result<Bound<'py, PyAny>> {
    let trial: limb_sim3d::study::SpatialStudyTrial =
        crate::convert::from_value(crate::convert::to_json(py, trial, "trial")?)?;
    let summary: limb_sim3d::SpatialTrialSummary =
        crate::convert::from_value(crate::convert::to_json(py, summary, "summary")?)?;
    Ok(to_py(py, &limb_sim3d::study::record(&trial, summary)?)?)
}
