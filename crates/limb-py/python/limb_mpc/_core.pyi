"""Type stubs of the compiled extension limb_mpc._core."""

from typing import Any, Literal, Optional, Union

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]
ArrayLike = npt.ArrayLike

#: A controller step's status (``StepResult.status``).
StepStatus = Literal["solved", "relaxed", "zero_step"]
#: How a supervised task ended (``Supervisor.outcome``).
Outcome = Literal["running", "completed", "refused", "stopped"]

class LimbModel:
    def __init__(self, params: Optional[dict[str, Any]] = None, contacts: Optional[dict[str, Any]] = None) -> None: ...
    @property
    def num_links(self) -> int: ...
    @property
    def num_contacts(self) -> int: ...
    @property
    def params(self) -> dict[str, Any]: ...
    def contact_positions(self, q: ArrayLike) -> Array: ...
    def jacobian(self, q: ArrayLike) -> Array: ...
    def gravity(self, q: ArrayLike) -> Array: ...
    def linearize(
        self, q: ArrayLike, stiffness: float = 1000.0, exact: bool = False, forces: Optional[ArrayLike] = None
    ) -> tuple[Array, Array]: ...
    def equilibrium(self, x_eq: ArrayLike, q0: ArrayLike, stiffness: float = 1000.0) -> Array: ...
    def support(self, q: ArrayLike, stiffness: float = 1000.0) -> dict[str, Array]: ...
    def stability(
        self, q: ArrayLike, stiffness: float = 1000.0, forces: Optional[ArrayLike] = None
    ) -> dict[str, Any]: ...

class LimbError(Exception):
    """Base class of every limb_mpc error."""

class ConfigError(LimbError, ValueError):
    """Bad input: an unknown key, a value out of range, a NaN, a wrong shape."""

class ModelError(LimbError):
    """The limb model failed: a singular linear model, an equilibrium that
    does not converge, a configuration with no normal-only support."""

class SolverError(LimbError):
    """The controller's QP could not be solved (raised only when the
    controller was built with ``raise_on_failure=True``)."""

class SimulationError(LimbError):
    """The physics world or a trial failed."""

def arm(**person: Union[float, str]) -> LimbModel:
    """An arm (upper arm, forearm with hand) of de Leva's reference male,
    or a person's from `body_mass_kg`, `height_m` and `sex`, with its two
    pads (60% along the upper arm, mid-forearm)."""
def arm_joint_limits() -> list[dict[str, Any]]:
    """The arm's shoulder (0-180 deg) and elbow (0.01 rad to 150 deg)
    limits, for `MpcParams(joint_limits=...)`."""
class Limb:
    """A planar limb as one description (links, joints, contacts; Rust's
    ``limb_model::LimbDescription``), from which the model and the
    controller's joint limits are derived so that they cannot disagree.

    >>> import limb_mpc
    >>> arm = limb_mpc.Limb("arm")
    >>> arm.model.num_links, [j["name"] for j in arm.joint_limits]
    (2, ['shoulder', 'elbow'])
    """
    def __init__(self, source: Union[str, dict[str, Any]]) -> None:
        """``source``: ``"leg"`` or ``"arm"`` (the presets), a ``.toml`` or
        ``.json`` limb file, or a dict of the same keys. Unknown keys and
        bad values raise ConfigError naming the field."""
    @property
    def name(self) -> str:
        """The description's name."""
    @property
    def model(self) -> LimbModel:
        """The model: each link's length, mass and centre of mass, the
        distal load folded into the last link, the surface radius where
        each link's first contact sits."""
    @property
    def joint_limits(self) -> list[dict[str, Any]]:
        """The controller's joint-limit rows, for
        ``MpcParams(joint_limits=...)``."""
    def to_dict(self) -> dict[str, Any]:
        """The description as a dict (what a ``.json`` limb file holds)."""

def limb(source: Union[str, dict[str, Any]]) -> Limb:
    """The same as ``Limb(source)``."""

def leg(**overrides: Union[float, str]) -> LimbModel:
    """The paper's leg, or a person's from `body_mass_kg`, `height_m` and
    `sex` ("male" or "female") through de Leva's (1996) tables; other keys
    (`thigh_length_m`, ..., `mass_factor`, `length_factor`, `passive`, `passive_scale`)
    override it."""

class MpcParams:
    def __init__(self, **kwargs: Any) -> None: ...
    @staticmethod
    def from_dict(d: dict[str, Any]) -> MpcParams: ...
    @staticmethod
    def recommended() -> MpcParams:
        """This project's controller settings (the `recommended` preset)."""
    @staticmethod
    def paper() -> MpcParams:
        """The paper's QP as the authors ran it: the defaults with a zero
        step when the QP fails (the `paper` preset's controller)."""
    def to_dict(self) -> dict[str, Any]: ...

class StepResult:
    @property
    def dx_eq(self) -> Array: ...
    @property
    def x_eq(self) -> Array: ...
    @property
    def predicted_q(self) -> Array: ...
    @property
    def predicted_f(self) -> Array: ...
    status: StepStatus
    detail: str
    solver: Literal["active_set", "clarabel", "none"]
    solver_status: str
    iterations: int
    active: list[str]
    tracking_cost: float
    force_cost: float
    balance_cost: float

class Controller:
    """The one-step MPC of Fig. 2, **unsupervised**: it checks only its own
    predictions. To run the controller on a robot use ``Supervisor``, which
    also watches the measured state (forces, contact, slip, joints, sensor
    faults, stalls) and holds or lowers the limb."""
    def __init__(
        self,
        model: LimbModel,
        params: Optional[MpcParams] = None,
        stiffness: float = 1000.0,
        max_iter: int = 100,
        raise_on_failure: bool = False,
    ) -> None: ...
    def step(self, q: ArrayLike, x: ArrayLike, f: ArrayLike, x_eq: ArrayLike, dq_des: ArrayLike) -> StepResult: ...
    def time_rust_steps(
        self, q: ArrayLike, x: ArrayLike, f: ArrayLike, x_eq: ArrayLike, dq_des: ArrayLike, n: int = 1000
    ) -> float: ...

class WaypointFollower:
    def __init__(self, q_start: ArrayLike, q_goal: ArrayLike, params: Optional[dict[str, float]] = None) -> None: ...
    def update(self, q: ArrayLike) -> tuple[Array, int, bool]: ...
    @property
    def waypoints(self) -> Array: ...

class QpSolver:
    def __init__(self, n: int, m: int, max_iter: int = 100, method: str = "clarabel") -> None: ...
    @property
    def last_solver(self) -> str: ...
    def solve(self, p: Array, c: ArrayLike, g: Array, h: ArrayLike) -> tuple[Array, str, int]: ...

class Simulation:
    def __init__(
        self,
        config: Union[None, dict[str, Any], str] = None,
        q0: Optional[ArrayLike] = None,
        contact_distances_m: Optional[ArrayLike] = None,
    ) -> None:
        """The world with the leg at `q0` (default the trial's start pose,
        (0.2, -0.1) rad) and the effectors at `contact_distances_m` along
        thigh and shank (default (0.2, 0.198) m)."""
    def step(self, n: int = 1) -> None: ...
    def set_equilibrium(self, x_eq: ArrayLike) -> None: ...
    def state(self) -> dict[str, Any]: ...

class TrialResult:
    @property
    def summary(self) -> dict[str, Any]: ...
    @property
    def success(self) -> bool: ...
    @property
    def t_s(self) -> Array: ...
    @property
    def q(self) -> Array: ...
    @property
    def target(self) -> Array: ...
    @property
    def normal_force_n(self) -> Array: ...
    @property
    def tangential_force_n(self) -> Array: ...
    @property
    def slip_m(self) -> Array: ...
    @property
    def phase(self) -> npt.NDArray[np.int64]:
        """Task phase per tick: 0 lift, 1 hold, 2 return, 3 done."""
    def write(self, directory: str) -> None: ...

Preset = Literal["paper", "recommended"]

def run_trial(config: Union[None, dict[str, Any], str] = None, preset: Optional[Preset] = None) -> TrialResult:
    """Run one trial (place, settle, lift, hold, return). `config` (a
    `TrialConfig` dict or TOML path) is read on top of `preset` (`"paper"`:
    the authors' controller and follower; `"recommended"`, the default:
    ours). Releases the GIL; Ctrl-C interrupts it."""
def evaluate(
    study: Union[dict[str, Any], str], out: str, threads: int = 1, preset: Optional[Preset] = None
) -> list[dict[str, Any]]:
    """Run the trials of a study without a record in `out/trials.jsonl`
    (resumable; see the README for what the folder guarantees); `preset`
    overrides the study's. Returns the records run by this call, each
    ``{"id", "config", ..., "summary", "error"}`` with ``summary`` or
    ``error`` None."""
def read_records(path: str) -> list[dict[str, Any]]:
    """Every record of a study's ``trials.jsonl``, in the shape ``evaluate``
    returns (files written before it, with ``{"Ok": ...}``, read too)."""

class LiftEnv:
    def __init__(self, config: Optional[dict[str, Any]] = None, preset: Optional[Preset] = None) -> None: ...
    def observation(self) -> Array: ...
    def safety(self) -> dict[str, list[float]]: ...
    def step(self, action: ArrayLike) -> dict[str, Any]: ...
    def render(self, width: int = 480, height: int = 360, goal: bool = True) -> npt.NDArray[np.uint8]: ...
    @property
    def config(self) -> dict[str, Any]: ...
    @property
    def ticks(self) -> int: ...
    @property
    def max_ticks(self) -> int: ...

def observation_layout() -> dict[str, tuple[int, int, float]]:
    """The environment's observation vector: field name -> (start, end,
    bound), in order (``q_rad``, ``goal_rad``, ``contact_m``, ``x_eq_m``,
    ``force_n``)."""
def stiffness_presets() -> dict[str, tuple[float, float]]:
    """The paper's effector settings: ``"low"``, ``"medium"``, ``"high"`` ->
    (K N/m, D N s/m)."""
def study_trials(study: Union[dict[str, Any], str], preset: Optional[Preset] = None) -> list[dict[str, Any]]:
    """The trials of a study, as dicts (`study`, `id`, `preset`, `config`, ...)."""
def trial_config(config: Optional[dict[str, Any]] = None, preset: Optional[Preset] = None) -> dict[str, Any]:
    """The full `TrialConfig` of a dict on top of `preset`, validated."""

class Supervisor:
    """The controller, a lift-and-return task and the safety checks on the
    measured state in one per-tick call (``limb_mpc::Supervisor`` in Rust).
    The task is refused before the first command when its goal or path
    cannot be held statically; on an event the limb is held, then lowered
    back along its path at the step limit."""
    def __init__(
        self,
        model: LimbModel,
        q_start: ArrayLike,
        goal: ArrayLike,
        hold_s: float = 5.0,
        params: Optional[MpcParams] = None,
        stiffness: float = 1000.0,
        safety: Optional[dict[str, Any]] = None,
        follower: Optional[dict[str, Any]] = None,
    ) -> None: ...
    def tick(
        self,
        t_s: float,
        q: ArrayLike,
        x: ArrayLike,
        f: ArrayLike,
        x_eq: ArrayLike,
        slip_m: Optional[ArrayLike] = None,
        pressure_centers_m: Optional[ArrayLike] = None,
    ) -> dict[str, Any]:
        """One tick. ``slip_m``: each contact's measured slip along its link;
        ``pressure_centers_m``: where each contact's force acts (stacked like
        ``x``; the gravity estimator uses it). Returns ``command`` ("move", "hold", "retreat", "done"),
        ``x_eq`` (the equilibrium positions to command), ``mode``, ``events``
        (dicts with ``t_s``, ``kind``, ``response``) and ``readings``. NaN
        readings are sensor faults, not errors."""
        ...
    @property
    def events(self) -> list[dict[str, Any]]:
        """Every safety event so far."""
        ...
    @property
    def outcome(self) -> Outcome:
        """``"running"``, ``"completed"``, ``"refused"`` or ``"stopped"``."""
        ...
    @property
    def done(self) -> bool:
        """True once there is nothing more to do."""
        ...
