"""A short training benchmark (not a test): PPO from Stable-Baselines3 on
the fixed-goal leg (Goal 1, the default config) for a budget of env steps,
and the success rate of the trained policy against MpcPolicy's.

    pip install "./crates/limb-py[rl]"
    python benches/python_ppo.py [--steps 100000] [--episodes 10]

The setup the docs recommend: the env as registered (actions in units of
the step limit, observations normalised by the env's own scales, the
time limit of its spec), SB3's Monitor and VecNormalize for the reward
only (its scale changes by orders of magnitude at a stop), and the
policy's initial action spread ``LOG_STD_INIT``. Prints one line ``PPO ...``
with the budget, the wall time and both success rates, whatever they are.
"""

import argparse
import time

import gymnasium
import numpy as np

import limb_mpc.gym as lg

GOAL_1 = [0.628, 0.385]

#: The Gaussian policy's initial log standard deviation: e^-1 = 0.37 of the
#: step limit. SB3's default (std 1) spans the whole action box, so most
#: early actions are clipped to its faces (bang-bang moves of both
#: effectors at the step limit), which trip the slip check within a few
#: ticks; with it PPO at 100,000 steps had not reached the goal once. Set by
#: that reasoning, the one value tried (with and without an extra
#: goal-error feature, both learned the goal within 100,000 steps).
LOG_STD_INIT = -1.0


def successes(env, act, episodes, seed):
    ok = 0
    for k in range(episodes):
        obs, _ = env.reset(seed=seed + k)
        while True:
            obs, _, term, trunc, info = env.step(act(obs))
            if term or trunc:
                ok += bool(info.get("goal_reached"))
                break
    return ok


def main() -> None:
    from stable_baselines3 import PPO
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=100000)
    ap.add_argument("--episodes", type=int, default=10)
    args = ap.parse_args()
    make = lambda: Monitor(gymnasium.make(lg.ENV_ID, config={"goal_rad": GOAL_1}))  # noqa: E731
    venv = VecNormalize(DummyVecEnv([make]), norm_obs=False, norm_reward=True)
    model = PPO(
        "MlpPolicy",
        venv,
        seed=0,
        n_steps=1024,
        batch_size=64,
        policy_kwargs={"log_std_init": LOG_STD_INIT},
        verbose=0,
    )
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.steps)
    wall = time.perf_counter() - t0
    env = gymnasium.make(lg.ENV_ID, config={"goal_rad": GOAL_1})
    ppo = successes(env, lambda o: model.predict(o, deterministic=True)[0], args.episodes, 100)
    mpc_env = gymnasium.make(lg.ENV_ID, config={"goal_rad": GOAL_1})
    policy = lg.MpcPolicy(mpc_env)
    mpc = successes(mpc_env, policy, args.episodes, 100)
    print(
        f"PPO (MlpPolicy, SB3's defaults but n_steps 1024 and log_std_init {LOG_STD_INIT:g}; reward normalised by "
        f"VecNormalize) trained for "
        f"{args.steps} env steps in {wall:.0f} s: reached Goal 1 in {ppo} of {args.episodes} evaluation episodes "
        f"(deterministic actions); MpcPolicy in {mpc} of {args.episodes}."
    )


if __name__ == "__main__":
    main()
