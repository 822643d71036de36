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

import gymnasium

# The extension's names this module has always had (``limb_mpc.gym.trial_config``
# and the others stay importable from here).
from limb_mpc._core import (  # noqa: F401
    Controller,
    LiftEnv,
    MpcParams,
    VecLiftEnv,
    WaypointFollower,
    observation_layout,
    stiffness_presets,
    study_ranges,
    trial_config,
)
from limb_mpc.gym._config import (
    ENV_ID,
    GOAL_RANGE,
    MAX_EPISODE_STEPS,
    MODEL_ERROR,
    OBS,
    REWARD_THRESHOLD,
    STIFFNESS,
)
from limb_mpc.gym.env import LegLiftEnv
from limb_mpc.gym.policy import MpcPolicy
from limb_mpc.gym.vector import LegLiftVectorEnv

__all__ = [
    "ENV_ID",
    "GOAL_RANGE",
    "MAX_EPISODE_STEPS",
    "MODEL_ERROR",
    "OBS",
    "REWARD_THRESHOLD",
    "STIFFNESS",
    "LegLiftEnv",
    "LegLiftVectorEnv",
    "MpcPolicy",
    "register",
]

# The public classes live here, whichever file defines them (their reprs,
# pickles and the registry's entry points name this module).
for _cls in (LegLiftEnv, LegLiftVectorEnv, MpcPolicy):
    _cls.__module__ = __name__
del _cls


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
