//! # limb-py
//!
//! PyO3 bindings of limb-mpc, the `limb_mpc._core` extension module. This
//! crate only converts types and errors: numpy arrays to nalgebra and back,
//! Python dicts to the Rust configuration structs (through JSON, so that
//! unknown keys are rejected exactly as in Rust), Rust errors to the
//! `limb_mpc` exception classes.
//!
//! - [`errors`]: the exception classes, declared in Rust.
//! - [`convert`]: arrays, dicts, errors to exceptions.
//! - [`model`]: `LimbModel`, `leg()` and `arm()`.
//! - [`limb`]: `Limb` and `limb()`, a limb description and what is derived from it.
//! - [`control`]: `MpcParams`, `Controller`, `StepResult`, `WaypointFollower`.
//! - [`qp`]: `QpSolver`, the controller's QP wrapper on its own.
//! - [`supervisor`]: `Supervisor`, the supervised controller.
//! - [`spatial`]: `SpatialSupervisor`, the supervised 3D controller.
//! - [`sim`]: `Simulation`, `run_trial` and their results.
//! - [`evaluation`]: `evaluate`, `read_records`, `assess`: studies and what they count.
//! - [`world`]: `run_trial_in`, the trial protocol over a world written in Python.
//! - [`world3d`]: the 3D trial protocol over a 3D world written in Python.
//! - [`env`](mod@env): `LiftEnv` (the core of `limb_mpc.gym`), `study_trials`, `trial_config`.
//! - [`vec_env`]: `VecLiftEnv`, N of them stepped in parallel (the core of `LegLiftVectorEnv`).
//! - [`vec_pool`]: the threads that step them.
//! - [`store`]: `RecordStore` and `record_trial`, a sweep's records through the studies' store.

use pyo3::prelude::*;

pub mod control;
pub mod convert;
pub mod env;
pub mod errors;
pub mod evaluation;
pub mod limb;
pub mod model;
pub mod qp;
pub mod sim;
pub mod spatial;
pub mod store;
pub mod supervisor;
pub mod vec_env;
pub mod vec_pool;
pub mod world;
pub mod world3d;

/// The extension module `limb_mpc._core`.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<model::PyLimbModel>()?;
    m.add_class::<limb::PyLimb>()?;
    m.add_function(wrap_pyfunction!(limb::limb, m)?)?;
    m.add_function(wrap_pyfunction!(model::leg, m)?)?;
    m.add_function(wrap_pyfunction!(model::arm, m)?)?;
    m.add_function(wrap_pyfunction!(model::arm_joint_limits, m)?)?;
    m.add_class::<control::PyMpcParams>()?;
    m.add_class::<control::PyController>()?;
    m.add_class::<control::PyStepResult>()?;
    m.add_class::<control::PyWaypointFollower>()?;
    m.add_class::<qp::PyQpSolver>()?;
    m.add_class::<supervisor::PySupervisor>()?;
    m.add_class::<spatial::PySpatialSupervisor>()?;
    m.add_function(wrap_pyfunction!(supervisor::safety_params, m)?)?;
    m.add_function(wrap_pyfunction!(supervisor::measuring_safety_params, m)?)?;
    m.add_class::<sim::PySimulation>()?;
    m.add_class::<sim::PyTrialResult>()?;
    m.add_class::<sim::PySpatialTrialResult>()?;
    m.add_function(wrap_pyfunction!(sim::run_trial, m)?)?;
    m.add_function(wrap_pyfunction!(evaluation::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(evaluation::read_records, m)?)?;
    m.add_function(wrap_pyfunction!(evaluation::assess, m)?)?;
    m.add_function(wrap_pyfunction!(store::record_trial, m)?)?;
    m.add_class::<store::PyRecordStore>()?;
    m.add_function(wrap_pyfunction!(world::run_trial_in, m)?)?;
    m.add_function(wrap_pyfunction!(spatial::spatial_leg, m)?)?;
    m.add_function(wrap_pyfunction!(spatial::spatial_study, m)?)?;
    m.add_function(wrap_pyfunction!(spatial::spatial_record, m)?)?;
    m.add_function(wrap_pyfunction!(spatial::append_spatial_record, m)?)?;
    m.add_function(wrap_pyfunction!(spatial::finished_spatial_records, m)?)?;
    m.add_function(wrap_pyfunction!(spatial::write_spatial_records, m)?)?;
    m.add_function(wrap_pyfunction!(world::evaluate_in, m)?)?;
    m.add_class::<env::PyLiftEnv>()?;
    m.add_class::<vec_env::PyVecLiftEnv>()?;
    m.add_function(wrap_pyfunction!(env::study_trials, m)?)?;
    m.add_function(wrap_pyfunction!(env::observation_layout, m)?)?;
    m.add_function(wrap_pyfunction!(env::stiffness_presets, m)?)?;
    m.add_function(wrap_pyfunction!(env::study_ranges, m)?)?;
    m.add_function(wrap_pyfunction!(env::trial_config, m)?)?;
    m.add_function(wrap_pyfunction!(force_panic, m)?)?;
    Ok(())
}

/// Test hook: panic inside the binding's panic guard, which must turn it
/// into a `LimbError` (the guard is the last line of defence behind the
/// input checks; nothing else reaches it on purpose).
#[pyfunction]
#[pyo3(name = "_force_panic")]
fn force_panic(py: Python<'_>) -> errors::Result<()> {
    convert::guard(py, || -> PyResult<()> { panic!("forced by limb_mpc._core._force_panic") })
}
