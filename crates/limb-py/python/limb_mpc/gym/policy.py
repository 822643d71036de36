"""`MpcPolicy`: the paper's controller as a policy of the leg-lift
environments, one or batched."""

from __future__ import annotations

from typing import Any

import numpy as np

from limb_mpc._core import Controller, MpcParams, WaypointFollower, trial_config
from limb_mpc.gym.vector import LegLiftVectorEnv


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
