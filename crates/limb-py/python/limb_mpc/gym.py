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
``[dx0, dy0, dx1, dy1, ...]`` (``2 n`` entries) in units of the step limit
(Eq. 11): a Box in [-1, 1], scaled by ``step_limit_m`` (0.01 m) inside the
environment, which also clips it to the step limits as the controller does
(the physical bound stays in the env). The observation (float32, ``2 m + 6 n``
entries: 16 for the leg) is ``q`` (link angles, ``m``), the goal (``m``), the
contact positions (``2 n``), the equilibrium positions (``2 n``) and the
contact forces on the limb (``2 n``); with ``normalize_obs=True`` (the
default) each field is divided by the scale the environment knows
(``obs_scale``: angles by pi rad, positions by 1 m, forces by the
controller's ``f_discomfort``, 150 N), so every entry is of order one; with
``False`` it is in SI units (rad, m, N).

The reward is minus the paper's cost (Eq. 7-9) on the measured state,
divided by alpha, ``-(|q_goal - q|^2 + sum_i beta_i |f_i|^2 / alpha + gamma
sum_{i<j} (fn_i - fn_j)^2 / alpha)``, and on the step that ends an episode:
``+10`` for reaching the goal (``limb_sim::SUCCESS_BONUS``); for a safety
stop, minus the step's cost times the ticks left to the time-out, and the
bonus again (``stop_penalty``). Ending an episode by tripping a check is
therefore never better than holding the limb where it is until the time-out,
and is ``SUCCESS_BONUS`` worse than reaching the goal from there: the
reward's optimum is the task. ``info["terms"]`` carries the terms and
``info["safety"]`` the safety terms (friction-cone margin, normal-force
margin, slip) so that a user can shape a reward of their own. The returns of
reference policies (zero action, :class:`MpcPolicy`, random) are in
docs/gym.md, computed by ``examples/python/gym_reference_returns.py``.

An episode ends (``terminated``) when every joint is within 0.01 rad of the
goal or one of the supervisor's safety checks trips on the measured state
(``limb_mpc::SafetyMonitor``: contact lost, slip, force above its limit,
force rate, joint limit, instability, sensor faults). ``info["violation"]``
is the first event's kind as a dict (``{"kind": "slip", "contact": 1,
"slip_m": ...}``, None without one) and ``info["events"]`` lists every
event of the step as flat dicts (``t_s``, ``kind``, its fields,
``response``), as the supervisor's. It is truncated after the trial's
``timeout_s`` (``spec.max_episode_steps``: 450 steps for the default
config; ``spec.reward_threshold`` 0: a return above it needs a success).

An environment pickles and deep-copies mid-episode: its state is its
configuration, its random generator and the actions since the reset, and a
copy rebuilds the world and replays them (the simulation is deterministic,
so the copy is the same state bit for bit). :class:`LegLiftVectorEnv` steps
N worlds in parallel in Rust (a ``gymnasium.vector.VectorEnv``).

For training, the env as registered needs no observation or action
wrapper (both are normalised); normalise the reward (Stable-Baselines3's
``VecNormalize(norm_obs=False, norm_reward=True)``: a stop's penalty is
orders of magnitude above a step's cost), and start a Gaussian policy's
spread well inside the action box (SB3: ``policy_kwargs={"log_std_init":
-1.0}``, 0.37 of the step limit): with a spread of the whole box most early
actions are clipped to its faces, and such moves trip the slip check
within a few ticks. ``benches/python_ppo.py`` trains PPO so; its outcome is
in docs/benchmarks.md.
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
    VecLiftEnv,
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

    def __init__(self, config: dict, preset: Optional[str], limb: Any, normalize_obs: bool) -> None:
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
    ``normalize_obs`` (default True) divides each observation field by its
    scale (``obs_scale``); actions are always in units of the step limit.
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
        normalize_obs: bool = True,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None")
        self.render_mode = render_mode
        self.base_config = dict(config or {})
        #: The controller preset the config is read on ("paper" or
        #: "recommended"; None: the defaults, recommended's).
        self.preset = preset
        self.randomize = bool(randomize)
        #: The limb lifted (None: the ragdoll leg; a Limb is kept as its dict).
        self.limb = limb.to_dict() if hasattr(limb, "to_dict") else limb
        self.width, self.height = int(width), int(height)
        self.normalize_obs = bool(normalize_obs)
        # Validate the config now (a ConfigError here, not at the first reset),
        # and read the step limit and the limb's sizes for the spaces.
        sp = _Spaces(self.base_config, preset, self.limb, self.normalize_obs)
        #: The step limit an action of 1 stands for, m.
        self.step_limit_m = sp.step_limit_m
        #: Links and effectors of the limb.
        self.num_links, self.num_effectors = sp.num_links, sp.num_effectors
        self.action_space = sp.action_space
        #: The observation vector's fields for this limb: name -> slice.
        self.obs_fields = sp.obs_fields
        #: Each observation entry's scale (ones without normalisation):
        #: the observation is the SI reading divided by it.
        self.obs_scale = sp.obs_scale
        self.observation_space = sp.observation_space
        self._core: Optional[LiftEnv] = None
        self._cfg: Optional[dict] = None
        self._actions: list = []
        #: Number of resets so far (a policy uses it to notice a new episode).
        self.episode = 0

    @property
    def trial_config(self) -> dict:
        """The current episode's full trial config (after options)."""
        if self._core is None:
            raise gymnasium.error.ResetNeeded("call reset() first")
        return self._core.config

    def raw_observation(self, obs: np.ndarray) -> np.ndarray:
        """An observation of this environment in SI units (rad, m, N)."""
        return np.asarray(obs, dtype=np.float64) * self.obs_scale

    def _observe(self, raw: np.ndarray) -> np.ndarray:
        return (raw / self.obs_scale).astype(np.float32)

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        """Build the world and place the leg at the start pose (about 2 s of
        simulated time, as a trial does). Returns ``(obs, info)``."""
        super().reset(seed=seed)
        cfg = _episode_config(
            self.base_config, self.np_random, dict(options or {}), self.randomize, self.limb, self.num_links
        )
        self._core = LiftEnv(cfg, preset=self.preset, limb=self.limb)
        self._cfg, self._actions = cfg, []
        self.episode += 1
        info = {"safety": self._core.safety(), "config": self._core.config}
        return self._observe(self._core.observation()), info

    def step(self, action):
        """One controller tick; returns ``(obs, reward, terminated, truncated, info)``."""
        if self._core is None:
            raise gymnasium.error.ResetNeeded("call reset() before step()")
        a = _real_array(action, "action")
        if a.shape != self.action_space.shape:
            raise ValueError(f"action must have shape {self.action_space.shape}, got {a.shape}")
        dx = np.clip(a, -1.0, 1.0) * self.step_limit_m
        r = self._core.step(dx)
        self._actions.append(dx)
        info = {
            "terms": r["terms"],
            "safety": r["safety"],
            "goal_reached": r["goal_reached"],
            "violation": r["violation"],
            "events": r["events"],
            "applied_action_m": r["applied_action_m"],
        }
        return self._observe(r["observation"]), float(r["reward"]), bool(r["terminated"]), bool(r["truncated"]), info

    def __getstate__(self) -> dict:
        # The world is rebuilt from the episode's config and its actions.
        state = dict(self.__dict__)
        state["_core"] = None
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        if self._cfg is not None:
            self._core = LiftEnv(self._cfg, preset=self.preset, limb=self.limb)
            for dx in self._actions:
                self._core.step(dx)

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


class LegLiftVectorEnv(gymnasium.vector.VectorEnv):
    """``num_envs`` lift environments stepped in parallel in Rust (one world
    per sub-environment, a thread per core, the GIL released), as a Gymnasium
    vector environment with autoreset (``AutoresetMode.NEXT_STEP``: the step
    after a sub-environment ends resets it and returns its first
    observation, with reward 0).

    The arguments are :class:`LegLiftEnv`'s. Sub-environment ``i`` is
    seeded with ``seed + i`` (or ``seed[i]`` for a list), so its episodes are
    those of a :class:`LegLiftEnv` reset with that seed: the same
    observations bit for bit, for the same actions.
    """

    metadata = {"render_modes": [], "autoreset_mode": gymnasium.vector.AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int,
        config: Optional[dict] = None,
        randomize: bool = False,
        preset: Optional[str] = None,
        limb: Any = None,
        normalize_obs: bool = True,
        max_episode_steps: Optional[int] = None,
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)):
            raise TypeError(f"num_envs must be an integer, got {type(num_envs).__name__}")
        if not 1 <= int(num_envs) <= 1024:
            raise ValueError(f"num_envs must be 1 to 1024, got {num_envs}")
        self.num_envs = int(num_envs)
        if max_episode_steps is not None and (isinstance(max_episode_steps, bool) or int(max_episode_steps) < 1):
            raise ValueError(f"max_episode_steps must be a positive integer or None, got {max_episode_steps!r}")
        #: Steps after which an episode is truncated (None: the trial's
        #: time-out only, which truncates in Rust as well).
        self.max_episode_steps = None if max_episode_steps is None else int(max_episode_steps)
        self._steps = np.zeros(self.num_envs, dtype=np.int64)
        self.base_config = dict(config or {})
        self.randomize = bool(randomize)
        self.preset = preset
        self.limb = limb.to_dict() if hasattr(limb, "to_dict") else limb
        sp = _Spaces(self.base_config, preset, self.limb, bool(normalize_obs))
        self.step_limit_m, self.obs_scale, self.obs_fields = sp.step_limit_m, sp.obs_scale, sp.obs_fields
        self.num_links, self.num_effectors = sp.num_links, sp.num_effectors
        self.single_action_space, self.single_observation_space = sp.action_space, sp.observation_space
        self.action_space = gymnasium.vector.utils.batch_space(sp.action_space, self.num_envs)
        self.observation_space = gymnasium.vector.utils.batch_space(sp.observation_space, self.num_envs)
        self._rngs = [np.random.default_rng(None) for _ in range(self.num_envs)]
        self._core: Optional[VecLiftEnv] = None
        self._ended = np.zeros(self.num_envs, dtype=bool)
        self._options: dict = {}
        #: Each sub-environment's number of resets (a policy notices a new episode by it).
        self.episodes = np.zeros(self.num_envs, dtype=np.int64)

    @property
    def trial_configs(self) -> list:
        """Every sub-environment's current trial config."""
        if self._core is None:
            raise gymnasium.error.ResetNeeded("call reset() first")
        return self._core.configs_now

    def model(self, index: int):
        """The controller's model of sub-environment ``index``'s episode."""
        if self._core is None:
            raise gymnasium.error.ResetNeeded("call reset() first")
        return self._core.model(index)

    def raw_observation(self, obs: np.ndarray) -> np.ndarray:
        """Observations in SI units (rad, m, N)."""
        return np.asarray(obs, dtype=np.float64) * self.obs_scale

    def _observe(self, raw: np.ndarray) -> np.ndarray:
        return (raw / self.obs_scale).astype(np.float32)

    def _config(self, i: int) -> dict:
        return _episode_config(self.base_config, self._rngs[i], self._options, self.randomize, self.limb, self.num_links)

    def reset(self, *, seed=None, options: Optional[dict] = None):
        """Reset every sub-environment; ``seed`` an int (sub-environment
        ``i`` gets ``seed + i``), a list of one per sub-environment, or None.
        ``options`` are :class:`LegLiftEnv`'s, for all of them."""
        if seed is not None:
            seeds = list(seed) if isinstance(seed, (list, tuple)) else [int(seed) + i for i in range(self.num_envs)]
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed must be an int or {self.num_envs} seeds, got {len(seeds)}")
            self._rngs = [gymnasium.utils.seeding.np_random(int(s))[0] for s in seeds]
        self._options = dict(options or {})
        cfgs = [self._config(i) for i in range(self.num_envs)]
        self._core = VecLiftEnv(cfgs, preset=self.preset, limb=self.limb)
        self._ended[:] = False
        self._steps[:] = 0
        self.episodes += 1
        return self._observe(self._core.observations()), {}

    def step(self, actions):
        """One controller tick of every sub-environment; returns batched
        ``(obs, rewards, terminated, truncated, info)``."""
        if self._core is None:
            raise gymnasium.error.ResetNeeded("call reset() before step()")
        a = _real_array(actions, "actions")
        if a.shape != self.action_space.shape:
            raise ValueError(f"actions must have shape {self.action_space.shape}, got {a.shape}")
        if self._ended.any():
            ended = np.flatnonzero(self._ended)
            self._core.reset(ended.tolist(), [self._config(int(i)) for i in ended])
            self.episodes[ended] += 1
            self._steps[ended] = 0
        stepped = ~self._ended
        # np.minimum/np.maximum rather than np.clip: the same values (NaN
        # kept), without np.clip's Python-level dispatch on every step.
        scaled = np.minimum(np.maximum(a, -1.0), 1.0) * self.step_limit_m
        r = self._core.step(scaled, stepped.tolist())
        self._steps += stepped
        # Every array of the core's result is new at each step: no copies.
        terminated, truncated = r["terminated"], r["truncated"]
        if self.max_episode_steps is not None:
            truncated |= stepped & ~terminated & (self._steps >= self.max_episode_steps)
        self._ended = terminated | truncated
        info = {"violation": r["violations"], "events": r["events"], "goal_reached": r["goal_reached"]}
        return self._observe(r["observations"]), r["rewards"], terminated, truncated, info

    def close_extras(self, **kwargs) -> None:
        self._core = None


class MpcPolicy:
    """The project's MPC controller (Section III-D) with the waypoint
    follower (Section IV-B) as a policy: ``action = policy(obs)``, on a
    :class:`LegLiftEnv` or, batched (one controller per sub-environment), on
    a :class:`LegLiftVectorEnv`.

    At the first call of each episode it builds the controller from the
    episode's trial config: the modelled limb with that episode's mass and
    length errors (the environment's ``model``, as ``run_trial``'s), its
    stiffness, its MPC and follower parameters (the ``run_trial`` defaults:
    :meth:`MpcParams.recommended`), and a waypoint follower from the
    observed pose to the goal. Its actions are in the environment's units
    (the step limit).
    """

    def __init__(self, env: Any) -> None:
        self.env = env
        base = env.unwrapped
        self._vector = isinstance(base, LegLiftVectorEnv)
        n = base.num_envs if self._vector else 1
        self._episodes = [-1] * n
        self._controllers: list = [None] * n
        self._followers: list = [None] * n
        #: The last controller step of each (sub-)environment (a :class:`limb_mpc.StepResult`).
        self.last_steps: list = [None] * n

    @property
    def last_step(self):
        """The last controller step (of sub-environment 0 in a vector env)."""
        return self.last_steps[0]

    def _build(self, i: int, q: np.ndarray, goal: np.ndarray) -> None:
        base = self.env.unwrapped
        cfg = base.trial_configs[i] if self._vector else base.trial_config
        model = base.model(i) if self._vector else base._core.model
        params = MpcParams.from_dict(cfg["mpc"])
        self._controllers[i] = Controller(model, params, stiffness=cfg["stiffness_n_per_m"])
        self._followers[i] = WaypointFollower(q, goal, cfg["follower"])

    def _act(self, i: int, episode: int, o: np.ndarray) -> np.ndarray:
        f = self.env.unwrapped.obs_fields
        q = o[f["q_rad"]]
        if self._episodes[i] != episode:
            self._build(i, q, o[f["goal_rad"]])
            self._episodes[i] = episode
        dq_des, _, _ = self._followers[i].update(q)
        step = self._controllers[i].step(q, o[f["contact_m"]], o[f["force_n"]], o[f["x_eq_m"]], dq_des)
        self.last_steps[i] = step
        return np.clip(step.dx_eq / self.env.unwrapped.step_limit_m, -1.0, 1.0)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        base = self.env.unwrapped
        raw = base.raw_observation(obs)
        if self._vector:
            return np.stack([self._act(i, int(base.episodes[i]), raw[i]) for i in range(base.num_envs)]).astype(np.float32)
        return self._act(0, base.episode, raw).astype(np.float32)


def register() -> None:
    """Register ``limb_mpc/LegLift-v0`` with Gymnasium (done on import):
    ``max_episode_steps`` the default config's time-out in steps,
    ``reward_threshold`` 0 (a success's bonus outweighs its cost), and its
    native vector environment (``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``)."""
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(
            id=ENV_ID,
            entry_point="limb_mpc.gym:LegLiftEnv",
            vector_entry_point="limb_mpc.gym:LegLiftVectorEnv",
            max_episode_steps=MAX_EPISODE_STEPS,
            reward_threshold=REWARD_THRESHOLD,
        )


register()
