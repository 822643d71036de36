"""Type stubs of the compiled extension limb_mpc._core.

One file, as type checkers look for a compiled module's stub beside it
(``_core.pyi`` for ``_core``): its length is the extension's API, every
class and function with a docstring (the extension's own, filled in by
``scripts/stub_docs.py``, where none is written here); ``tests/test_stubs.py``
checks that it covers the extension and that every item has one."""

from typing import Any, Literal, Optional, Union, final, overload

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]
ArrayLike = npt.ArrayLike

#: A controller step's status (``StepResult.status``).
StepStatus = Literal["solved", "relaxed", "zero_step"]
#: How the last QP of a step ended (``StepResult.solver_status``): Clarabel's
#: status, or ``"SetupFailed"``.
QpStatus = Literal[
    "Unsolved",
    "Solved",
    "PrimalInfeasible",
    "DualInfeasible",
    "AlmostSolved",
    "AlmostPrimalInfeasible",
    "AlmostDualInfeasible",
    "MaxIterations",
    "MaxTime",
    "NumericalError",
    "InsufficientProgress",
    "CallbackTerminated",
    "SetupFailed",
]
#: How a supervised task ended (``Supervisor.outcome``).
Outcome = Literal["running", "completed", "refused", "stopped"]

@final
class LimbModel:
    """A planar serial-chain limb with its contacts (Chow & Kemp, Section III).
    Angles are absolute link angles from the horizontal, rad."""
    def __new__(cls, params: Optional[dict[str, Any]] = None, contacts: Optional[dict[str, Any]] = None) -> LimbModel: ...
    @property
    def num_links(self) -> int:
        """Number of links `m`."""
    @property
    def num_contacts(self) -> int:
        """Number of contacts `n`."""
    @property
    def params(self) -> dict[str, Any]:
        """The parameters as a dict."""
    def contact_positions(self, q: ArrayLike) -> Array:
        """Contact positions `x(q)`, stacked `(2n,)`, m."""
    def jacobian(self, q: ArrayLike) -> Array:
        """The contact Jacobian `J = dx/dq`, `(2n, m)`."""
    def gravity(self, q: ArrayLike) -> Array:
        """The gravity vector `g(q) = dV/dq`, `(m,)`, N m."""
    def linearize(
        self, q: ArrayLike, stiffness: float = 1000.0, exact: bool = False, forces: Optional[ArrayLike] = None
    ) -> tuple[Array, Array]:
        """`(dq_dxeq, df_dxeq)` (Eq. 17, 19) at `q` with isotropic stiffness
        `stiffness` N/m. `exact=True` keeps the `(dJ^T/dq) f` term, with `forces`
        (stacked `(2n,)`, N) or, if None, the normal-only support forces at `q`."""
    def equilibrium(self, x_eq: ArrayLike, q0: ArrayLike, stiffness: float = 1000.0) -> Array:
        """Solve the quasistatic equilibrium (Eq. 6) for `q` from `q0`."""
    def support(self, q: ArrayLike, stiffness: float = 1000.0) -> dict[str, Array]:
        """Normal-only support at `q`: a dict with `normal_forces_n`, `forces_n`, `x_eq` arrays."""
    def stability(
        self, q: ArrayLike, stiffness: float = 1000.0, forces: Optional[ArrayLike] = None
    ) -> dict[str, Any]:
        """Static stability at `q` held by contact forces `forces` (on the limb,
        stacked `nd`, N; default: the normal-only support): a dict with
        `min_eigenvalue_nm_per_rad` (float; negative means unstable), `mode`,
        `grad_q`, `grad_f` (arrays) and `hessian` (the exact Eq. 16 matrix)."""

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
@final
class Limb:
    """A planar limb as one description (links, joints, contacts; Rust's
    ``limb_model::LimbDescription``), from which the model and the
    controller's joint limits are derived so that they cannot disagree.

    >>> import limb_mpc
    >>> arm = limb_mpc.Limb("arm")
    >>> arm.model.num_links, [j["name"] for j in arm.joint_limits]
    (2, ['shoulder', 'elbow'])
    """
    def __new__(cls, source: Union[str, dict[str, Any]]) -> Limb:
        """``source``: ``"leg"`` or ``"arm"`` (the presets), a ``.toml`` or
        ``.json`` limb file, or a dict of the same keys. Unknown keys and
        bad values raise ConfigError naming the field."""
    @staticmethod
    def from_urdf(
        path: str, base_link: str, tip_link: str, contacts: list[dict[str, Any]], radius_m: float = 0.05
    ) -> Limb:
        """The chain between `base_link` and `tip_link` of the URDF file at
        `path`, projected onto the base link's x-z plane
        (`LimbDescription::from_urdf`), with the pads `contacts` (a list of
        `{"link", "distance_m"}`) and `radius_m` for links without a
        collision cylinder."""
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

@final
class MpcParams:
    """The controller's parameters (Section IV-A defaults), from keyword
    arguments (`MpcParams(mu=0.2)`) or a dict (`MpcParams.from_dict(d)`).
    `MpcParams.recommended()` adds this project's measured improvements."""
    def __new__(cls, **kwargs: Any) -> MpcParams: ...
    @staticmethod
    def from_dict(d: dict[str, Any]) -> MpcParams:
        """From a dict; unknown keys raise ConfigError."""
    @staticmethod
    def recommended() -> MpcParams:
        """This project's controller settings (the `recommended` preset)."""
    @staticmethod
    def paper() -> MpcParams:
        """The paper's QP: the defaults with a zero step when the QP fails
        (the `paper` preset's controller)."""
    def for_limb(self, limb: LimbSource) -> MpcParams:
        """These parameters fitted to a limb (a `Limb`, `"leg"`, `"arm"`, a
        limb file or a dict): its joints' ranges as the joint limits, one
        `beta` per contact, its pads' smallest normal force as `f_break_n`
        (`limb_mpc::MpcParams::for_limb`)."""
    def to_dict(self) -> dict[str, Any]:
        """As a dict."""

@final
class StepResult:
    """The result of `Controller.step`."""
    @property
    def dx_eq(self) -> Array:
        """The command: change of the equilibrium positions, `(2n,)`, m
        (read-only)."""
    @property
    def x_eq(self) -> Array:
        """New equilibrium positions, `(2n,)`, m (read-only)."""
    @property
    def predicted_q(self) -> Array:
        """Predicted joint angles, rad (read-only)."""
    @property
    def predicted_f(self) -> Array:
        """Predicted contact forces, N (read-only)."""
    status: StepStatus
    """`"solved"`, `"relaxed"` or `"zero_step"`."""
    detail: str
    """Detail of a relaxed or zero step."""
    solver: Literal["active_set", "clarabel", "none"]
    """Which solver produced the command: `"active_set"`, `"clarabel"` or `"none"`."""
    solver_status: QpStatus
    """Status of the last problem solved (Clarabel's, or `"Solved"`)."""
    iterations: int
    """Interior-point iterations plus active-set corrections."""
    active: list[str]
    """Active constraints, e.g. `"friction0+"`."""
    tracking_cost: float
    """The tracking cost at the command (Eq. 7)."""
    force_cost: float
    """The force cost at the command (Eq. 8)."""
    balance_cost: float
    """The force-balance cost at the command (Eq. 9)."""

@final
class Controller:
    """The one-step MPC of Fig. 2, **unsupervised**: it checks only its own
    predictions. To run the controller on a robot use ``Supervisor``, which
    also watches the measured state (forces, contact, slip, joints, sensor
    faults, stalls) and holds or lowers the limb."""
    def __new__(
        cls,
        model: LimbModel,
        params: Optional[MpcParams] = None,
        stiffness: float = 1000.0,
        max_iter: int = 100,
        raise_on_failure: bool = False,
    ) -> Controller: ...
    def step(self, q: ArrayLike, x: ArrayLike, f: ArrayLike, x_eq: ArrayLike, dq_des: ArrayLike) -> StepResult:
        """One step: joint angles `q`, contact positions `x`, contact forces on
        the limb `f`, equilibrium positions `x_eq`, desired change `dq_des`."""
    def time_rust_steps(
        self, args: tuple[ArrayLike, ArrayLike, ArrayLike, ArrayLike, ArrayLike], n: int = 1000
    ) -> float:
        """Benchmarking helper: run the same step `n` times inside Rust (no
        Python conversions) and return the mean wall time per step, s. `args`
        is the tuple of `step`'s arguments `(q, x, f, x_eq, dq_des)`. The
        difference to timing `step` from Python is the binding's overhead."""

@final
class WaypointFollower:
    """Waypoints from `q_start` to `q_goal` and the follower of Section IV-B."""
    def __new__(cls, q_start: ArrayLike, q_goal: ArrayLike, params: Optional[dict[str, float]] = None) -> WaypointFollower: ...
    def update(self, q: ArrayLike) -> tuple[Array, int, bool]:
        """`(dq_des, active_waypoint, reached)` at joint angles `q`."""
    @property
    def waypoints(self) -> Array:
        """The waypoints, `(N, m)`."""

@final
class QpSolver:
    """Our Clarabel QP wrapper on its own: `minimise 1/2 x'Px + c'x` subject to
    `G x <= h`, with a fixed dense pattern, set up on the first solve and
    updated on every later one (as the controller does). With
    `method="warm_active_set"` each solve first tries the active-set solve
    warm-started from the previous solve's active set (certified by the KKT
    conditions), then Clarabel, as the controller's default does."""
    def __new__(
        cls, n: int, m: int, max_iter: int = 100, method: Literal["clarabel", "warm_active_set"] = "clarabel"
    ) -> QpSolver: ...
    @property
    def last_solver(self) -> Literal["active_set", "clarabel", "none"]:
        """Which solver produced the last solution: `"active_set"` or `"clarabel"`."""
    def solve(self, p: Array, c: ArrayLike, g: Array, h: ArrayLike) -> tuple[Array, QpStatus, int]:
        """Solve; returns `(x, status, iterations)`."""

LimbSource = Union[str, dict[str, Any], "Limb"]

@final
class Simulation:
    """The physics world (Rapier 2D): platform, trunk, the limb (the ragdoll
    leg, or `limb`), one effector per contact.
    Usable from any thread; calls on one simulation are serialised."""
    def __new__(
        cls,
        config: Union[None, dict[str, Any], str] = None,
        q0: Optional[ArrayLike] = None,
        contact_distances_m: Optional[ArrayLike] = None,
        limb: Optional[LimbSource] = None,
    ) -> Simulation:
        """The world with the limb (`limb`: `"leg"`, `"arm"`, `"leg3"`, a
        `Limb`, a path or a dict; default the ragdoll leg) at `q0` (one angle
        per link; default the limb's trial's start pose, (0.2, -0.1) rad for
        the leg) and the effectors at `contact_distances_m` along their links
        (one per effector; default the limb's, (0.2, 0.198) m for the leg)."""
    @property
    def num_links(self) -> int:
        """Number of links `m` of the limb."""
    @property
    def num_effectors(self) -> int:
        """Number of effectors `n`."""
    def step(self, n: int = 1) -> None:
        """Advance `n` physics steps (1 ms each by default), without the GIL,
        in chunks between which Ctrl-C is honoured."""
    def set_equilibrium(self, x_eq: ArrayLike) -> None:
        """Set the equilibrium positions `[x0, y0, x1, y1, ...]` (two per
        effector), m."""
    def state(self) -> dict[str, Any]:
        """The sensed state: `t_s`, `q` (m,), `contact_m` (2n,), `force_n`
        (2n,), `x_eq` (2n,), `effector_pose` (n, 3), `trunk_displacement_m`."""

@final
class TrialResult:
    """A finished trial: `summary` (dict) and time series (arrays)."""
    @property
    def summary(self) -> dict[str, Any]:
        """The metrics (Section IV-E) as a dict."""
    @property
    def success(self) -> bool:
        """True if the trial succeeded by the paper's criteria."""
    @property
    def t_s(self) -> Array:
        """Time since the trial began, s, `(N,)`."""
    @property
    def q(self) -> Array:
        """Link angles, rad, `(N, m)`."""
    @property
    def target(self) -> Array:
        """Targets `q + dq_des`, rad, `(N, m)`."""
    @property
    def normal_force_n(self) -> Array:
        """Normal forces of the effectors on the limb, N, `(N, n)`."""
    @property
    def tangential_force_n(self) -> Array:
        """Tangential forces, N, `(N, n)`."""
    @property
    def slip_m(self) -> Array:
        """Slip along the links, m, `(N, n)`."""
    @property
    def phase(self) -> npt.NDArray[np.int64]:
        """Task phase per tick: 0 lift, 1 hold, 2 return, 3 done."""
    def write(self, directory: str) -> None:
        """Write `summary.json` and `timeseries.csv` into `directory`."""

Preset = Literal["paper", "recommended"]

@final
class SpatialSupervisor:
    """The supervised 3D controller of the spatial leg on two pads, one tick
    at a time (``limb_mpc::spatial::SpatialSupervisor`` in Rust): the 3D
    checks, the stall and time-out rules and the solver's failures, each
    event answered as ``Supervisor`` answers it (a hold, then the effectors
    lowered back along their commanded path at the step limit)."""
    def __new__(
        cls,
        config: Union[None, dict[str, Any], str] = None,
        x_eq: Optional[ArrayLike] = None,
    ) -> SpatialSupervisor:
        """`config` a `SpatialTrialConfig` dict or TOML path, as
        `run_trial(limb="leg3d")` takes (unknown keys raise ConfigError;
        ``angle_filter_gain`` turns on the angle observer, whose gain for
        noisy sensors the 3D tuning set chose,
        ``limb_sim3d::spec::ANGLE_FILTER_GAIN``; ``safety.sensor_noise``
        tells the checks the sensors' spread); `x_eq` the effectors'
        equilibrium positions at the start (stacked 3 per pad, m), by
        default those that hold the model at the start. A task whose start
        or goal the leg cannot rest at is refused here (``outcome``
        ``"refused"``, the reason on the first tick's events)."""
        ...
    def tick(
        self,
        t_s: float,
        q: ArrayLike,
        pad_forces_n: ArrayLike,
        pads_m: ArrayLike,
        pressure_offsets_m: Optional[ArrayLike] = None,
        x_eq: Optional[ArrayLike] = None,
        pressure_along_m: Optional[ArrayLike] = None,
    ) -> dict[str, Any]:
        """One tick: the joint coordinates `q` (hip flexion, abduction,
        rotation, knee; rad), each pad's force on the limb (stacked 3 per
        pad, N), the pads' face centres (m), where across each face the
        force acts (m from its centre line; None: the centre), the
        effectors' equilibrium now for the settling prediction (None: the
        last command) and where along each face the force acts (m from its
        centre along the link, as an F/T sensor gives it; None: not
        measured, which widens the external-moment check's band by half of
        each face). Returns ``command`` ("move", "hold", "retreat",
        "done"), ``x_eq`` (the equilibrium positions to command), ``mode``
        and ``events`` (flat dicts: ``t_s``, ``kind``, its fields,
        ``response``). A reading that cannot be true (a non-finite value, a
        channel frozen or jumping, a clock that does not advance) is a
        ``sensor`` event, as in the plane: the effectors hold until the
        sensors read sanely again; an array of the wrong size raises
        ``LimbError`` naming it."""
        ...
    @property
    def events(self) -> list[dict[str, Any]]:
        """Every event so far."""
    @property
    def outcome(self) -> str:
        """``"running"``, ``"completed"``, ``"refused"`` (before the first
        command: a start or goal the leg cannot rest at, stably; the start
        over the model's stated mass uncertainty) or ``"stopped"``."""
    @property
    def readings(self) -> dict[str, Any]:
        """What the checks read on the last sane tick: ``mismatch_rad``,
        ``slip_m``, ``force_rate_n_per_s``, ``friction_ratio``,
        ``stability_nm_per_rad``, ``external_moment_ratio`` (None where not
        read)."""
    @property
    def x_eq(self) -> Array:
        """The equilibrium positions last commanded (stacked 3 per pad, m)."""
    @property
    def config(self) -> dict[str, Any]:
        """Its ``SpatialTrialConfig`` as a dict, every default filled in."""

@final
class SpatialTrialResult:
    """A finished 3D trial (`run_trial(limb="leg3d")`): its `summary`."""
    @property
    def summary(self) -> dict[str, Any]:
        """What the trial measured (`limb_sim3d::SpatialTrialSummary`) as a dict:
        ``reached``, ``completed``, ``lift_s``, ``goal_error_rad``,
        ``max_normal_force_n``, ``max_slip_m``, ``safety_stop``, ``refused``, ...."""
    @property
    def success(self) -> bool:
        """True if the lift reached its goal and the trial completed without a
        safety stop."""

@overload
def run_trial(  # type: ignore[overload-overlap]  # "leg3d" is also a LimbSource string
    config: Union[None, dict[str, Any], str] = None,
    preset: None = None,
    *,
    limb: Literal["leg3d"],
) -> SpatialTrialResult:
    """The spatial leg in the 3D world (Rapier 3D): `config` a
    `SpatialTrialConfig` dict or TOML path (``q_goal_rad``: hip flexion,
    abduction, rotation, knee; ``world``, ``qp``, ``safety``, ...); no
    `preset`."""
@overload
def run_trial(
    config: Union[None, dict[str, Any], str] = None,
    preset: Optional[Preset] = None,
    limb: Optional[LimbSource] = None,
) -> TrialResult:
    """Run one trial (place, settle, lift, hold, return). `config` (a
    `TrialConfig` dict or TOML path) is read on top of `preset` (`"paper"`:
    the paper's controller and follower, unsupervised (the supervisor
    observing only), servoed effectors; `"recommended"`, the default: ours,
    supervised) and `limb` (None: the ragdoll leg; `"arm"`, `"leg3"`, a `Limb`, a
    path or a dict: that limb's world, poses and joint limits; `"leg3d"`:
    the spatial leg in the 3D world, see the overload above). Releases the
    GIL; Ctrl-C interrupts the planar trial."""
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
def record_trial(config: dict[str, Any], id: str, study: str = "sweep", preset: Optional[str] = None) -> str:
    """Run one trial (a config dict, as for `run_trial`) as trial `id` of the
    study `study`, and return its record as a JSON line (what
    `RecordStore.append` takes): its metrics, or the error it ended in.
    A config that cannot be read raises (`TypeError`, `ConfigError`), as
    `run_trial` does; Ctrl-C interrupts it."""

@final
class RecordStore:
    """A study's record file, `trials.jsonl` in the folder `out`, open to add
    records: `RecordStore(out)`. While it is open no other run may write
    the file (a second open raises `SimulationError`); opening it sets torn and
    unreadable lines aside (to `trials.jsonl.rejected`). Use it as a
    context manager, or `close()` it."""
    def __new__(cls, out: str) -> RecordStore: ...
    def key(self, config: dict[str, Any], id: str, study: str = "sweep", preset: Optional[str] = None) -> str:
        """The record key of a config dict as trial `id` of `study` (on top of
        `preset`): the key a study's record of that trial has."""
    def get(self, key: str) -> Optional[dict[str, Any]]:
        """The current record of `key` (this build's, with metrics or a
        refusal) the file held when it was opened, as `read_records` gives
        it; None if it has none."""
    def append(self, line: str) -> None:
        """Append a record line (from `record_trial`) and hand it to the disk.
        A line that is not a record of this build is refused
        (`ConfigError`)."""
    def close(self) -> None:
        """Release the file (its lock); further calls raise."""
    def __enter__(self) -> "RecordStore": ...
    def __exit__(self, *args: Any) -> bool: ...
    @property
    def path(self) -> str:
        """The record file's path."""

def assess(record: dict[str, Any]) -> dict[str, Any]:
    """What an evaluation counts of one record (a dict of `evaluate`,
    `evaluate_in`, `read_records` or `sweep`), by the definitions every report uses
    (``limb_sim::evaluation``): ``harms`` (a list of ``"force"`` (a normal
    force above its limit + 5 N), ``"dropped"`` (both contacts lost),
    ``"slip"`` (beyond the paper's 1.5 cm), ``"joint_limit"`` (a joint
    measured past a limit)), ``outcome`` (``"reached"``, ``"refused"``,
    ``"short"``, ``"harm"`` or ``"error"``), ``reachable`` (for the true
    body; None when unknown), ``caused_by_sensing`` (for a safety stop:
    True when the same checks on the world's true signals (told those are
    exact), ``summary["events_on_true_signals"]``, raised no such event up to the
    stop, so the sensors' noise, bias or latency caused it; None for a trial
    that did not stop, or stopped by a check of the supervisor's own: stall,
    move timeout, solver failure) and ``fault`` (the fault study's verdict,
    for a trial with injected faults; else None)."""
def spatial_leg(q: Optional[ArrayLike] = None) -> dict[str, Any]:
    """The spatial leg as the 3D world builds it, for another engine to
    build the same limb from: ``links`` (each ``length_m``, ``mass_kg``,
    ``com_m``, ``radius_m`` and its proximal joint's ``axes``, in order,
    each in the frame the previous ones turned), ``contacts`` (each
    ``link``, ``point_m`` and outward ``normal`` in its link's frame),
    ``gravity_mps2``, ``ranges_rad``, ``slab_thickness_m`` (the flat
    underside a pad presses). With `q` (4 joint coordinates, rad): also
    ``contact_m``, the contacts' world positions there (stacked 3n, m)."""
def spatial_study(study: str) -> list[dict[str, Any]]:
    """The trials of a 3D study as ``study3d`` runs them (``name``,
    ``kind``, ``mass_error``, ``config``): ``"reported"`` the goal grid and
    Table I's design, and both again with realistic sensing (kind
    ``"sensing"``; a ``config``'s ``sensing`` is applied around the world by
    `run_trial_in`), ``"tuning"`` the tuning set at each candidate
    friction coefficient of the controller, at the controller's own with
    realistic sensing at each candidate observer gain, and both at each
    candidate friction recovery. Run each ``config`` in any 3D
    world and make its record with `spatial_record`."""
def append_spatial_record(records: str, record: dict[str, Any]) -> str:
    """Append a 3D study's record (`spatial_record`'s, its ``world`` set by
    the world that ran it) to the partial file beside the records at
    ``records`` (``<records>.partial``) as its trial finishes: one line,
    synced to the disk, so that a run stopped part way keeps it. Returns
    the partial file's path."""
def finished_spatial_records(records: str) -> list[dict[str, Any]]:
    """The records a run stopped part way left in the partial file beside
    the records at ``records`` that this build made: records of another
    build and a line a kill cut short are left out; no partial file, none."""
def write_spatial_records(path: str, records: list[dict[str, Any]]) -> None:
    """Write a finished run's 3D study ``records`` whole to ``path``, in
    their order (through a temporary file, so a reader never sees half of
    it), and remove the partial file their trials were appended to."""
def spatial_record(trial: dict[str, Any], summary: dict[str, Any]) -> dict[str, Any]:
    """A 3D study trial's record (the line ``study3d`` reads): ``trial`` one
    of `spatial_study`'s, ``summary`` what its run measured (a
    `SpatialTrialResult`'s ``summary``), ``holdable``: whether the
    world's true leg can be held at its goal, and ``build``: the build of
    the 3D code that made it (``limb_sim3d::fingerprint::FINGERPRINT``; a
    report refuses records of another build)."""
@overload
def run_trial_in(  # type: ignore[overload-overlap]  # "leg3d" is also a LimbSource string
    world: Any,
    config: Union[None, dict[str, Any], str] = None,
    preset: None = None,
    *,
    limb: Literal["leg3d"],
) -> SpatialTrialResult:
    """The 3D trial in a 3D `world` (see the overload below)."""
@overload
def run_trial_in(
    world: Any,
    config: Union[None, dict[str, Any], str] = None,
    preset: Optional[Preset] = None,
    limb: Optional[LimbSource] = None,
) -> TrialResult:
    """Run one trial (the protocol of `run_trial`: place, settle, lift,
    hold, return; the same metrics and summary) in `world`, any object
    built with the trial's limb near its start pose that has:
    ``sense() -> dict`` (``t_s``, ``q`` (m,), ``contact_m``, ``force_n``
    (the effectors' forces on the limb) and ``x_eq`` (2n,); optional
    ``pressure_center_m`` (2n,), ``effector_pose`` (n, 3),
    ``trunk_displacement_m``, ``joint_anchor_error_m``),
    ``set_equilibrium(x_eq)`` ((2n,) float64), ``advance(duration_s) ->
    dict | None`` (optional ``peak_normal_force_n`` and
    ``min_normal_force_n``, the interval's physics-rate aggregates), the
    attributes ``pad_links`` and ``link_lengths_m``, and for faults the
    optional ``set_loads(push, knee_torque_nm)``, ``add_platform_block(x_m,
    width_m, height_m)``, ``obstacle_force_n()``, ``gravity_moments_nm()``.
    A trial whose faults the world cannot apply is refused (``ConfigError``);
    an exception the world raises is raised again, as itself. The trial's
    ``world`` settings are not read. Runs with the GIL held.

    ``limb="leg3d"``: the 3D trial (`run_trial(limb="leg3d")`'s protocol
    and metrics; `config` a ``SpatialTrialConfig``, whose ``world`` gives
    the pads' stiffness the controller assumes) in a 3D `world` with, for
    the spatial leg on n pads: ``sense() -> dict`` (``t_s``, ``q`` (4,),
    ``forces_n``, ``contact_m`` and ``x_eq`` (3n,); optional
    ``pressure_offsets_m`` and ``pressure_along_m`` (n,), the centre of
    pressure across and along each face), ``set_equilibrium(x_eq)``
    ((3n,) float64), ``advance(duration_s) -> dict`` with
    ``normal_force_n`` and ``slip_m`` (steps, n): every physics step's pad
    normal forces and slip, optionally ``q`` (steps, 4): its joint
    coordinates (a joint past its range between ticks is read from them),
    and optional ``time_s()`` and
    ``joint_angles()``; the result a `SpatialTrialResult`."""
def evaluate_in(
    study: Union[dict[str, Any], str],
    out: str,
    world: Any,
    preset: Optional[Preset] = None,
    world_fingerprint: Optional[str] = None,
) -> list[dict[str, Any]]:
    """As `evaluate`, each trial in ``world(config)``: `world` a callable
    taking a trial's config dict and returning the world it runs in (e.g.
    ``limb_mpc.mujoco_world.MujocoWorld``). Records have `evaluate`'s shape;
    a folder holds one world's records. One trial at a time. Each record
    carries the world's fingerprint (``world_fingerprint``, else the
    factory's ``fingerprint`` attribute, else its qualified name): a record
    of another fingerprint, or of another build of the library, runs again."""
def safety_params(limb: Optional[LimbSource] = None) -> dict[str, Any]:
    """The supervisor's limits (``limb_mpc::SafetyParams``) as a dict: the
    defaults, fitted to `limb` when given (its pads' smallest normal force,
    their widths, the joints' damping). Its ``sensor_noise`` is realistic
    sensing (0.01 rad, 1 N, 1 mm of noise, biases up to 1 N and 0.01 rad,
    bands of 5 sigmas): every check's noise band follows from it;
    ``model_uncertainty`` is Table I's 15%."""

def measuring_safety_params() -> dict[str, Any]:
    """The supervisor's limits while tuning them (``limb_sim::tuning::measuring``:
    every check measuring, none tripping, the sensor checks at their
    defaults) as a dict of the keys that differ from ``safety_params()``, to
    read on top of a study's own ``safety``: the runs whose readings the
    measured limits are chosen from."""

@final
class LiftEnv:
    """A trial one controller tick at a time (1/3 s of simulated time at 1 kHz
    per step). `LiftEnv(config=None, preset=None, limb=None)` takes a
    `TrialConfig` dict (on top of the limb's trial, as `run_trial`), builds
    the world and places the limb at the start pose (releasing the GIL).
    Usable from any thread; calls on one environment are serialised."""
    def __new__(
        cls,
        config: Optional[dict[str, Any]] = None,
        preset: Optional[Preset] = None,
        limb: Optional[LimbSource] = None,
    ) -> LiftEnv: ...
    def observation(self) -> Array:
        """The observation (`2 m + 6 n`, 16 for the leg): `q_rad` (m),
        `goal_rad` (m), `contact_m` (2n), `x_eq_m` (2n), `force_n` (2n)
        (`observation_layout(m, n)`)."""
    def safety(self) -> dict[str, list[float]]:
        """The safety terms of the current state (a dict of 2-lists)."""
    def step(self, action: ArrayLike) -> dict[str, Any]:
        """Apply `action` (2n,) (the change of every equilibrium position, m,
        clipped to the step limits) and advance one tick. Returns a dict:
        `observation`, `reward`, `terms`, `safety`, `applied_action_m`,
        `terminated`, `truncated`, `goal_reached`, `violation` (the first safety
        event's kind: ``{"kind": name, ...its fields}``, or None) and `events`
        (every safety event: ``{"t_s", "kind", ...fields, "response"}``)."""
    def render(self, width: int = 480, height: int = 360, goal: bool = True) -> npt.NDArray[np.uint8]:
        """An RGB picture `(height, width, 3)` uint8 of platform, leg, effectors,
        equilibrium positions (red) and, with `goal=True`, the goal pose (green)."""
    @property
    def config(self) -> dict[str, Any]:
        """The episode's `TrialConfig` as a dict."""
    @property
    def ticks(self) -> int:
        """Ticks since the reset."""
    @property
    def max_ticks(self) -> int:
        """Ticks after which the episode is truncated (`timeout_s` x control rate)."""
    @property
    def num_links(self) -> int:
        """Number of links `m` (the observation's angles)."""
    @property
    def num_effectors(self) -> int:
        """Number of effectors `n` (the action's length is `2 n`)."""
    @property
    def model(self) -> LimbModel:
        """The controller's model of the episode's limb
        (`TrialConfig::model`: the leg's or the limb's, with the episode's
        model errors)."""

@final
class VecLiftEnv:
    """N trials one controller tick at a time, stepped in parallel in Rust
    (a thread per core, the GIL released): the core of
    ``limb_mpc.gym.LegLiftVectorEnv``. ``VecLiftEnv(configs, preset=None,
    limb=None)`` builds one environment per trial-config dict (as
    `LiftEnv`'s), in parallel; every one holds the same limb."""

    def __new__(
        cls, configs: list[dict[str, Any]], preset: Optional[Preset] = None, limb: Optional[LimbSource] = None
    ) -> VecLiftEnv: ...
    @property
    def num_envs(self) -> int:
        """Number of environments."""
    def observations(self) -> Array:
        """Every environment's observation, ``(N, 2 m + 6 n)``."""
    def reset(self, indices: list[int], configs: list[dict[str, Any]]) -> Array:
        """Rebuild the environments `indices` from `configs` (one dict
        each), in parallel; returns their new observations."""
    def step(self, actions: ArrayLike, active: Optional[list[bool]] = None) -> dict[str, Any]:
        """Step every environment whose `active` entry is true (all when
        None) with its row of `actions` ``(N, 2 n)`` (m, clipped to the step
        limits), in parallel. Returns batched ``observations``, ``rewards``,
        ``terminated``, ``truncated``, ``goal_reached`` and lists of N
        ``violations``, ``events`` and ``terms`` (as `LiftEnv.step`'s); an
        inactive environment keeps its observation, reward 0, flags false.
        Complex, text and object actions are a TypeError."""
    @property
    def configs_now(self) -> list[dict[str, Any]]:
        """Every environment's `TrialConfig`, as dicts."""
    def model(self, index: int) -> LimbModel:
        """The controller's model of environment `index`'s limb."""

def observation_layout(num_links: int = 2, num_effectors: int = 2) -> dict[str, tuple[int, int, float]]:
    """The environment's observation vector for `num_links` links and
    `num_effectors` effectors (the leg's by default): field name -> (start,
    end, bound), in order (``q_rad``, ``goal_rad``, ``contact_m``,
    ``x_eq_m``, ``force_n``)."""
def stiffness_presets() -> dict[str, tuple[float, float]]:
    """The paper's effector settings: ``"low"``, ``"medium"``, ``"high"`` ->
    (K N/m, D N s/m)."""
def study_ranges() -> dict[str, Any]:
    """The ranges the paper's studies draw from (``limb_sim::paper``): the
    goal study's ``"thigh_rad"`` and ``"shank_rad"`` as ``(low, high)`` and
    ``"max_knee_rad"``, and the robustness study's ``"model_error"``."""
def study_trials(study: Union[dict[str, Any], str], preset: Optional[Preset] = None) -> list[dict[str, Any]]:
    """The trials of a study, as dicts (`study`, `id`, `preset`, `config`, ...)."""
def trial_config(
    config: Optional[dict[str, Any]] = None,
    preset: Optional[Preset] = None,
    limb: Optional[LimbSource] = None,
) -> dict[str, Any]:
    """The full `TrialConfig` of a dict on top of `preset` and `limb`
    (as `run_trial`), validated."""

@final
class Supervisor:
    """The controller, a lift-and-return task and the safety checks on the
    measured state in one per-tick call (``limb_mpc::Supervisor`` in Rust).
    The task is refused before the first command when its goal or path
    cannot be held statically; on an event the limb is held, then lowered
    back along its path at the step limit."""
    def __new__(
        cls,
        model: LimbModel,
        q_start: ArrayLike,
        goal: ArrayLike,
        hold_s: float = 5.0,
        params: Optional[MpcParams] = None,
        stiffness: float = 1000.0,
        safety: Optional[dict[str, Any]] = None,
        follower: Optional[dict[str, Any]] = None,
        limb: Optional[LimbSource] = None,
        angle_filter_gain: Optional[float] = None,
        identification: Union[None, bool, dict[str, Any]] = None,
    ) -> Supervisor:
        """`safety` is read over `safety_params(limb)` (unknown keys raise
        ConfigError); `angle_filter_gain` in (0, 1] blends the measured
        angles with the controller's prediction (the raw ones still feed
        the checks); `identification` (True or an `EstimatorParams` dict)
        learns the limb's gravity moments online."""
        ...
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
        (flat dicts: ``t_s``, ``kind`` (the event's name, e.g. ``"slip"``),
        the kind's fields (``contact``, ``slip_m``, ...) and ``response``) and
        ``readings``. NaN readings are sensor faults, not errors."""
        ...
    @property
    def events(self) -> list[dict[str, Any]]:
        """Every safety event so far, as flat dicts (as ``tick``'s)."""
        ...
    @property
    def identified_moments_nm(self) -> Optional[list[float]]:
        """The gravity moments along each link learned so far, ``G_j``, N m,
        or None without identification."""
        ...
    @property
    def outcome(self) -> Outcome:
        """``"running"``, ``"completed"``, ``"refused"`` or ``"stopped"``."""
        ...
    @property
    def done(self) -> bool:
        """True once there is nothing more to do."""
        ...
