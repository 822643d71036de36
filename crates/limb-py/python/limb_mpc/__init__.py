"""limb_mpc: compliant repositioning of a human limb with model predictive
control (Chow & Kemp), with a Rapier 2D physics simulator.

Angles are absolute link angles from the horizontal in rad; forces in N;
positions in m. Arrays are numpy float64.

>>> import limb_mpc
>>> model = limb_mpc.leg()
>>> result = limb_mpc.run_trial({"goal_rad": [0.628, 0.385]})
>>> result.success
True
"""

from limb_mpc._core import (
    Controller,
    LimbModel,
    MpcParams,
    QpSolver,
    Simulation,
    StepResult,
    TrialResult,
    WaypointFollower,
    evaluate,
    leg,
    run_trial,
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
    "LimbModel",
    "MpcParams",
    "QpSolver",
    "Simulation",
    "StepResult",
    "TrialResult",
    "WaypointFollower",
    "evaluate",
    "leg",
    "run_trial",
    "sweep",
    "to_dataframe",
    "ConfigError",
    "LimbError",
    "ModelError",
    "SimulationError",
    "SolverError",
]
