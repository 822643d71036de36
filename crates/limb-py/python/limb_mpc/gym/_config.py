"""The leg-lift environments' constants (read from the extension) and the
helpers both environments share: input checks, the episode's config, the
spaces."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Optional

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as e:  # pragma: no cover - exercised only without the extra
    raise ImportError("limb_mpc.gym needs Gymnasium: pip install 'limb_mpc[gym]'") from e

from limb_mpc._core import observation_layout, stiffness_presets, study_ranges, trial_config

if TYPE_CHECKING:
    from limb_mpc._core import Preset

ENV_ID = "limb_mpc/LegLift-v0"

#: The three effector settings of Section V-B: name -> (K in N/m, D in N s/m)
#: (read from the extension, ``limb_sim::Stiffness``).
STIFFNESS = stiffness_presets()

#: The leg's observation vector's fields: name -> slice
#: (``limb_sim::Observation::layout``; an env's own is ``env.obs_fields``).
OBS = {name: slice(start, end) for name, (start, end, _) in observation_layout().items()}

_RANGES = study_ranges()

#: The goal study's range (Fig. 4): thigh pi/20 to pi/4, shank within 0.6 rad
#: of horizontal, the knee not hyperextended (``limb_sim::paper``).
GOAL_RANGE = {k: _RANGES[k] for k in ("thigh_rad", "shank_rad", "max_knee_rad")}

#: The robustness study's model errors: modelled mass and length within 15%
#: (``limb_sim::paper::MODEL_ERROR_FRACTION``).
MODEL_ERROR = _RANGES["model_error"]

_OPTION_KEYS = ("goal", "stiffness", "model_mass_factor", "model_length_factor", "randomize")

_DEFAULT = trial_config()

#: Steps of an episode of the default config: its ``timeout_s`` at its
#: control rate (the Rust environment truncates there too).
MAX_EPISODE_STEPS = int(math.ceil(_DEFAULT["timeout_s"] * _DEFAULT["control_rate_hz"] - 1e-9))

#: The return above which the task counts as solved: a success's bonus
#: outweighs its path's cost (``limb_sim::SUCCESS_BONUS``).
REWARD_THRESHOLD = 0.0


def _real_array(value: Any, what: str) -> np.ndarray:
    """``value`` as a float64 array; complex, text and object input is a
    TypeError, as everywhere else in the package."""
    a = np.asarray(value)
    if a.dtype.kind not in "fiub":
        raise TypeError(f"{what} must be real numbers, got dtype {a.dtype} (complex, text and object arrays are refused)")
    return a.astype(np.float64)


def _obs_scale(layout: dict, f_discomfort_n: float) -> np.ndarray:
    """Each observation entry's scale: angles pi rad, positions 1 m, forces
    the controller's f_discomfort."""
    per = {"q_rad": math.pi, "goal_rad": math.pi, "contact_m": 1.0, "x_eq_m": 1.0, "force_n": f_discomfort_n}
    return np.concatenate([np.full(e - s, per[name]) for name, (s, e, _) in layout.items()])


def _stiffness(value: Any) -> tuple:
    """(K, D) from a setting name or a stiffness in N/m (critically damped
    as the paper's settings: D = 600 sqrt(K / 1000))."""
    if isinstance(value, str):
        if value not in STIFFNESS:
            raise ValueError(f"stiffness must be one of {sorted(STIFFNESS)} or a number, got {value!r}")
        return STIFFNESS[value]
    k = float(value)
    if not math.isfinite(k) or k <= 0.0:
        raise ValueError(f"stiffness must be positive and finite, got {value!r}")
    return k, 600.0 * math.sqrt(k / 1000.0)


def _episode_config(base: dict, rng: np.random.Generator, opts: dict, randomize: bool, limb: Any, num_links: int) -> dict:
    """The trial config of one episode: ``base``, with what ``randomize``
    draws from ``rng`` and the reset options ``opts`` on top."""
    unknown = sorted(set(opts) - set(_OPTION_KEYS))
    if unknown:
        raise ValueError(f"unknown reset options {unknown}; known: {list(_OPTION_KEYS)}")
    cfg = dict(base)
    if opts.get("randomize", randomize):
        drawn = _sample(rng)
        if limb is not None:
            del drawn["goal_rad"]  # the leg's goal range
        cfg.update(drawn)
    if "goal" in opts:
        goal = [float(x) for x in opts["goal"]]
        if len(goal) != num_links:
            raise ValueError(f"goal must hold one angle per link ({num_links}) in rad, got {opts['goal']!r}")
        cfg["goal_rad"] = goal
    if "stiffness" in opts:
        cfg["stiffness_n_per_m"], cfg["damping_ns_per_m"] = _stiffness(opts["stiffness"])
    for key in ("model_mass_factor", "model_length_factor"):
        if key in opts:
            cfg[key] = float(opts[key])
    return cfg


def _sample(rng: np.random.Generator) -> dict:
    """A goal of the goal study's range, a stiffness setting and a model
    error of the robustness study's, drawn from ``rng``."""
    lo, hi = GOAL_RANGE["thigh_rad"]
    while True:
        qt = float(rng.uniform(lo, hi))
        qs = float(rng.uniform(*GOAL_RANGE["shank_rad"]))
        if qs - qt <= GOAL_RANGE["max_knee_rad"]:
            break
    name = sorted(STIFFNESS)[int(rng.integers(len(STIFFNESS)))]
    k, d = STIFFNESS[name]
    return {
        "goal_rad": [qt, qs],
        "stiffness_n_per_m": k,
        "damping_ns_per_m": d,
        "model_mass_factor": float(rng.uniform(1 - MODEL_ERROR, 1 + MODEL_ERROR)),
        "model_length_factor": float(rng.uniform(1 - MODEL_ERROR, 1 + MODEL_ERROR)),
    }


class _Spaces:
    """The spaces and scales of an environment of a config and limb."""

    def __init__(self, config: dict, preset: Optional[Preset], limb: Any, normalize_obs: bool) -> None:
        full = trial_config(config, preset=preset, limb=limb)
        #: The step limit an action of 1 stands for, m (Eq. 11).
        self.step_limit_m = float(full["mpc"]["step_limit_m"])
        self.num_links, self.num_effectors = len(full["goal_rad"]), len(full["contact_distances_m"])
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2 * self.num_effectors,), dtype=np.float32)
        layout = observation_layout(self.num_links, self.num_effectors)
        self.obs_fields = {name: slice(start, end) for name, (start, end, _) in layout.items()}
        # Each field's bound from the extension (angles within a turn,
        # positions within 10 m, forces within 10 kN), in the observation's units.
        high = np.concatenate([np.full(e - s, b) for s, e, b in layout.values()])
        self.obs_scale = _obs_scale(layout, float(full["mpc"]["f_discomfort_n"])) if normalize_obs else np.ones(len(high))
        self.observation_space = spaces.Box(
            (-high / self.obs_scale).astype(np.float32), (high / self.obs_scale).astype(np.float32), dtype=np.float32
        )
