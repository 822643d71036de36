"""`LegLiftEnv`: one leg-lift world as a Gymnasium environment (the reward
and the spaces are described in :mod:`limb_mpc.gym`)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Optional

import gymnasium
import numpy as np

from limb_mpc._core import LiftEnv
from limb_mpc.gym._config import _episode_config, _real_array, _Spaces

if TYPE_CHECKING:
    from limb_mpc._core import Preset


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
        preset: Optional[Preset] = None,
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
