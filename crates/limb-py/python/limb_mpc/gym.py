"""A Gymnasium environment of the leg lift, and the project's MPC as a policy.

Needs the optional extra ``limb_mpc[gym]`` (Gymnasium 1.x). Importing this
module registers the environment as ``limb_mpc/LegLift-v0``::

    import gymnasium as gym
    import limb_mpc.gym  # registers limb_mpc/LegLift-v0

    env = gym.make("limb_mpc/LegLift-v0", render_mode="rgb_array")
    policy = limb_mpc.gym.MpcPolicy(env)
    obs, info = env.reset(seed=0, options={"goal": [0.628, 0.385]})
    done = False
    while not done:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        done = terminated or truncated

(``gym.make("limb_mpc.gym:limb_mpc/LegLift-v0")`` imports the module itself.)
``limb="arm"`` (or ``"leg3"``, a :class:`limb_mpc.Limb`, a limb file or a
dict) lifts that limb instead of the ragdoll leg; the spaces follow its
``m`` links and ``n`` effectors.

One step is one controller tick: 1/3 s of simulated time at 1 kHz inside
Rust. The action is the change of every effector's equilibrium position
``[dx0, dy0, dx1, dy1, ...]`` in m (``2 n`` entries), clipped to the step
limits (Eq. 11). The observation (float32, ``2 m + 6 n`` entries: 16 for the
leg) is ``q`` (link angles, rad, ``m``), the goal (rad, ``m``), the contact
positions (m, ``2 n``), the equilibrium positions (m, ``2 n``) and the
contact forces on the limb (N, ``2 n``). The reward is minus the paper's
cost (Eq. 7-9) on the measured state, divided by alpha:
``-(|q_goal - q|^2 + sum_i beta_i |f_i|^2 / alpha + gamma sum_{i<j} (fn_i - fn_j)^2 / alpha)``;
``info`` carries its terms and the safety terms (friction-cone margin,
normal-force margin, slip) so that a user can shape a reward of their own.

An episode ends (``terminated``) when every joint is within 0.01 rad of the
goal or one of the supervisor's safety checks trips on the measured state
(``limb_mpc::SafetyMonitor``: contact lost, slip, force above its limit,
force rate, joint limit, instability, sensor faults; ``info["violation"]``
says which, ``info["events"]`` lists them as dicts), and is truncated after
the trial's ``timeout_s``.
"""

from __future__ import annotations

import math
from typing import Any, Optional

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as e:  # pragma: no cover - exercised only without the extra
    raise ImportError("limb_mpc.gym needs Gymnasium: pip install 'limb_mpc[gym]'") from e

from limb_mpc._core import (
    Controller,
    LiftEnv,
    MpcParams,
    WaypointFollower,
    observation_layout,
    stiffness_presets,
    study_ranges,
    trial_config,
)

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


class LegLiftEnv(gymnasium.Env):
    """Lift the ragdoll leg to a goal with two compliant effectors.

    ``config`` is a trial-config dict (as for :func:`limb_mpc.run_trial`)
    that every episode starts from; ``randomize=True`` draws goal,
    stiffness and model error from ``self.np_random`` at each reset (so
    ``reset(seed=...)`` is reproducible). ``reset(options=...)`` can set
    ``goal`` ([q_t, q_s] rad), ``stiffness`` ("low", "medium", "high" or N/m),
    ``model_mass_factor``, ``model_length_factor`` (the controller's model
    error, used by :class:`MpcPolicy`) and ``randomize``; other keys are
    errors. ``preset`` ("paper" or "recommended", the default) is the
    controller and follower settings the config is read on; the policy uses
    the episode's. ``limb`` (None: the ragdoll leg; ``"arm"``, ``"leg3"``,
    a :class:`limb_mpc.Limb`, a limb file or a dict) is the limb lifted; a
    random goal is drawn for the leg only (another limb keeps its config's
    goal, and ``randomize`` draws its stiffness and model error).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 3}

    def __init__(
        self,
        render_mode: Optional[str] = None,
        config: Optional[dict] = None,
        randomize: bool = False,
        width: int = 480,
        height: int = 360,
        preset: Optional[str] = None,
        limb: Any = None,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None")
        self.render_mode = render_mode
        self.base_config = dict(config or {})
        #: The controller preset the config is read on ("paper" or
        #: "recommended"; None: the defaults, recommended's).
        self.preset = preset
        self.randomize = bool(randomize)
        #: The limb lifted (None: the ragdoll leg).
        self.limb = limb
        self.width, self.height = int(width), int(height)
        # Validate the config now (a ConfigError here, not at the first reset),
        # and read the step limit and the limb's sizes for the spaces.
        full = trial_config(self.base_config, preset=preset, limb=limb)
        lim = float(full["mpc"]["step_limit_m"])
        #: Links and effectors of the limb.
        self.num_links, self.num_effectors = len(full["goal_rad"]), len(full["contact_distances_m"])
        self.action_space = spaces.Box(-lim, lim, shape=(2 * self.num_effectors,), dtype=np.float32)
        layout = observation_layout(self.num_links, self.num_effectors)
        #: The observation vector's fields for this limb: name -> slice.
        self.obs_fields = {name: slice(start, end) for name, (start, end, _) in layout.items()}
        # Each field's bound from the extension (angles within a turn,
        # positions within 10 m, forces within 10 kN).
        high = np.concatenate([np.full(e - s, b) for s, e, b in layout.values()]).astype(np.float32)
        self.observation_space = spaces.Box(-high, high, dtype=np.float32)
        self._core: Optional[LiftEnv] = None
        #: Number of resets so far (a policy uses it to notice a new episode).
        self.episode = 0

    @property
    def trial_config(self) -> dict:
        """The current episode's full trial config (after options)."""
        if self._core is None:
            raise gymnasium.error.ResetNeeded("call reset() first")
        return self._core.config

    def _sample(self) -> dict:
        rng = self.np_random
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

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        """Build the world and place the leg at the start pose (about 2 s of
        simulated time, as a trial does). Returns ``(obs, info)``."""
        super().reset(seed=seed)
        opts = dict(options or {})
        unknown = sorted(set(opts) - set(_OPTION_KEYS))
        if unknown:
            raise ValueError(f"unknown reset options {unknown}; known: {list(_OPTION_KEYS)}")
        cfg = dict(self.base_config)
        if opts.get("randomize", self.randomize):
            drawn = self._sample()
            if self.limb is not None:
                del drawn["goal_rad"]  # the leg's goal range
            cfg.update(drawn)
        if "goal" in opts:
            goal = [float(x) for x in opts["goal"]]
            if len(goal) != self.num_links:
                raise ValueError(f"goal must hold one angle per link ({self.num_links}) in rad, got {opts['goal']!r}")
            cfg["goal_rad"] = goal
        if "stiffness" in opts:
            cfg["stiffness_n_per_m"], cfg["damping_ns_per_m"] = _stiffness(opts["stiffness"])
        for key in ("model_mass_factor", "model_length_factor"):
            if key in opts:
                cfg[key] = float(opts[key])
        self._core = LiftEnv(cfg, preset=self.preset, limb=self.limb)
        self.episode += 1
        info = {"safety": self._core.safety(), "config": self._core.config}
        return self._core.observation().astype(np.float32), info

    def step(self, action):
        """One controller tick; returns ``(obs, reward, terminated, truncated, info)``."""
        if self._core is None:
            raise gymnasium.error.ResetNeeded("call reset() before step()")
        r = self._core.step(np.asarray(action, dtype=np.float64))
        info = {
            "terms": r["terms"],
            "safety": r["safety"],
            "goal_reached": r["goal_reached"],
            "violation": r["violation"],
            "events": r["events"],
            "applied_action_m": r["applied_action_m"],
        }
        obs = r["observation"].astype(np.float32)
        return obs, float(r["reward"]), bool(r["terminated"]), bool(r["truncated"]), info

    def render(self):
        """With ``render_mode="rgb_array"``: an ``(height, width, 3)`` uint8
        image of platform, leg, effectors, equilibrium positions (red) and
        the goal pose (green)."""
        if self.render_mode is None:
            gymnasium.logger.warn("render() called without a render_mode; pass render_mode='rgb_array'")
            return None
        if self._core is None:
            raise gymnasium.error.ResetNeeded("call reset() before render()")
        return self._core.render(self.width, self.height, True)

    def close(self) -> None:
        """Drop the world (closing twice is allowed)."""
        self._core = None


class MpcPolicy:
    """The project's MPC controller (Section III-D) with the waypoint
    follower (Section IV-B) as a policy: ``action = policy(obs)``.

    At the first call of each episode it builds the controller from the
    episode's trial config: the modelled limb with that episode's mass and
    length errors (the environment's ``model``, as ``run_trial``'s), its
    stiffness, its MPC and follower parameters (the ``run_trial`` defaults:
    :meth:`MpcParams.recommended`), and a waypoint follower from the
    observed pose to the goal.
    """

    def __init__(self, env: gymnasium.Env) -> None:
        self.env = env
        self._episode = -1
        self._controller: Optional[Controller] = None
        self._follower: Optional[WaypointFollower] = None
        #: The last controller step (a :class:`limb_mpc.StepResult`).
        self.last_step = None

    def _build(self, obs: np.ndarray) -> None:
        base = self.env.unwrapped
        cfg = base.trial_config
        params = MpcParams.from_dict(cfg["mpc"])
        self._controller = Controller(base._core.model, params, stiffness=cfg["stiffness_n_per_m"])
        fields = base.obs_fields
        q = obs[fields["q_rad"]].astype(np.float64)
        self._follower = WaypointFollower(q, obs[fields["goal_rad"]].astype(np.float64), cfg["follower"])
        self._episode = base.episode

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs)
        if self._episode != self.env.unwrapped.episode:
            self._build(obs)
        if self._controller is None or self._follower is None:  # pragma: no cover - set by _build
            raise RuntimeError("MpcPolicy was not built")
        o = obs.astype(np.float64)
        f = self.env.unwrapped.obs_fields
        q = o[f["q_rad"]]
        dq_des, _, _ = self._follower.update(q)
        self.last_step = self._controller.step(q, o[f["contact_m"]], o[f["force_n"]], o[f["x_eq_m"]], dq_des)
        return self.last_step.dx_eq.astype(np.float32)


def register() -> None:
    """Register ``limb_mpc/LegLift-v0`` with Gymnasium (done on import)."""
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="limb_mpc.gym:LegLiftEnv")


register()
