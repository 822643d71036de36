"""limb_mpc: compliant repositioning of a human limb with model predictive
control (Chow & Kemp), with a Rapier 2D physics simulator.

Angles are absolute link angles from the horizontal in rad; forces in N;
positions in m. Arrays are numpy float64.

>>> import limb_mpc
>>> model = limb_mpc.leg()
>>> result = limb_mpc.run_trial({"goal_rad": [0.628, 0.385]})
>>> result.success
True

Optional parts: ``limb_mpc.mujoco_world`` (the same trials in MuJoCo;
extra ``limb_mpc[mujoco]``), ``limb_mpc.mujoco_world3d`` (the 3D trial in
MuJoCo; the same extra), ``limb_mpc.gym`` (a Gymnasium environment and the MPC as a
policy; extra ``limb_mpc[gym]``) and ``limb_mpc.sweep`` on any
``concurrent.futures`` executor, Dask's and Ray's included (extra
``limb_mpc[dask]``).
"""

from limb_mpc._core import (
    Controller,
    LiftEnv,
    Limb,
    LimbModel,
    MpcParams,
    QpSolver,
    RecordStore,
    Simulation,
    SpatialSupervisor,
    SpatialTrialResult,
    StepResult,
    Supervisor,
    TrialResult,
    VecLiftEnv,
    WaypointFollower,
    arm,
    arm_joint_limits,
    assess,
    evaluate,
    evaluate_in,
    leg,
    limb,
    read_records,
    record_trial,
    run_trial,
    run_trial_in,
    spatial_leg,
    spatial_record,
    spatial_study,
    append_spatial_record,
    finished_spatial_records,
    write_spatial_records,
    safety_params,
    measuring_safety_params,
    study_trials,
    trial_config,
)
from limb_mpc.sweep import sweep, to_dataframe
from limb_mpc.errors import (
    ConfigError,
    LimbError,
    ModelError,
    SimulationError,
    SolverError,
)

__all__ = [
    "Controller",
    "LiftEnv",
    "Limb",
    "LimbModel",
    "MpcParams",
    "QpSolver",
    "RecordStore",
    "Simulation",
    "SpatialSupervisor",
    "SpatialTrialResult",
    "StepResult",
    "Supervisor",
    "TrialResult",
    "VecLiftEnv",
    "WaypointFollower",
    "arm",
    "arm_joint_limits",
    "assess",
    "evaluate",
    "evaluate_in",
    "leg",
    "limb",
    "read_records",
    "record_trial",
    "run_trial",
    "run_trial_in",
    "spatial_leg",
    "spatial_record",
    "spatial_study",
    "append_spatial_record",
    "finished_spatial_records",
    "write_spatial_records",
    "safety_params",
    "measuring_safety_params",
    "study_trials",
    "trial_config",
    "sweep",
    "to_dataframe",
    "ConfigError",
    "LimbError",
    "ModelError",
    "SimulationError",
    "SolverError",
]
