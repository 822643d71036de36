"""A short training benchmark (not a test): PPO from Stable-Baselines3 on
the fixed-goal leg (Goal 1, the default config) for a budget of env steps,
and the success rate of the trained policy against MpcPolicy's.

    pip install "./crates/limb-py[rl]"
    python benches/python_ppo.py [--steps 30000] [--episodes 10]

The setup the docs recommend: the env as registered (actions in units of
the step limit, observations normalised by the env's own scales, the
time limit of its spec), SB3's Monitor and VecNormalize for the reward
only (its scale changes by orders of magnitude at a stop). Prints one line
``PPO ...`` with the budget, the wall time and both success rates, whatever
they are.
"""

import argparse
import time

import gymnasium
import numpy as np

import limb_mpc.gym as lg

GOAL_1 = [0.628, 0.385]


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
    ap.add_argument("--steps", type=int, default=30000)
    ap.add_argument("--episodes", type=int, default=10)
    args = ap.parse_args()
    make = lambda: Monitor(gymnasium.make(lg.ENV_ID, config={"goal_rad": GOAL_1}))  # noqa: E731
    venv = VecNormalize(DummyVecEnv([make]), norm_obs=False, norm_reward=True)
    model = PPO("MlpPolicy", venv, seed=0, n_steps=1024, batch_size=64, verbose=0)
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.steps)
    wall = time.perf_counter() - t0
    env = gymnasium.make(lg.ENV_ID, config={"goal_rad": GOAL_1})
    ppo = successes(env, lambda o: model.predict(o, deterministic=True)[0], args.episodes, 100)
    mpc_env = gymnasium.make(lg.ENV_ID, config={"goal_rad": GOAL_1})
    policy = lg.MpcPolicy(mpc_env)
    mpc = successes(mpc_env, policy, args.episodes, 100)
    print(
        f"PPO (MlpPolicy, SB3's defaults but n_steps 1024; reward normalised by VecNormalize) trained for "
        f"{args.steps} env steps in {wall:.0f} s: reached Goal 1 in {ppo} of {args.episodes} evaluation episodes "
        f"(deterministic actions); MpcPolicy in {mpc} of {args.episodes}."
    )


if __name__ == "__main__":
    main()
