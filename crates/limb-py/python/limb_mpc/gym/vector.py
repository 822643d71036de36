"""`LegLiftVectorEnv`: N leg-lift worlds stepped in parallel in Rust (the
GIL released), as a Gymnasium vector environment with autoreset."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Optional

import gymnasium
import numpy as np

from limb_mpc._core import VecLiftEnv
from limb_mpc.gym._config import _episode_config, _real_array, _Spaces

if TYPE_CHECKING:
    from limb_mpc._core import Preset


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
        preset: Optional[Preset] = None,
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
