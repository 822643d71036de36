"""A short training benchmark (not a test): PPO from Stable-Baselines3 on
the fixed-goal leg (Goal 1, the default config) for a budget of env steps,
trained from several seeds, and the success rate of the trained policies
against MpcPolicy's.

    pip install "./crates/limb-py[rl]"
    python benches/python_ppo.py [--steps 100000] [--episodes 10] [--seeds 0 1 2 3]

The setup the docs recommend: the env as registered (actions in units of
the step limit, observations normalised by the env's own scales, the
time limit of its spec), SB3's Monitor and VecNormalize for the reward
only (its scale changes by orders of magnitude at a stop), and the
policy's initial action spread ``LOG_STD_INIT``. Whether PPO learns the lift
within a budget depends on its seed (at 100,000 steps some seeds' policies
reach the goal in every evaluation episode and others in none, and which
ones changes with the machine and torch's version), so the benchmark
trains one policy per seed, each in its own process (one torch thread
each, as many at once as there are cores), and counts the evaluation
episodes of all of them. Prints one line ``PPO ...`` with the budget, the
wall time and the success rates per seed, in all and of MpcPolicy,
whatever they are.
"""

import argparse
import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor

import gymnasium
import numpy as np

import limb_mpc.gym as lg

GOAL_1 = [0.628, 0.385]

#: The Gaussian policy's initial log standard deviation: e^-1 = 0.37 of the
#: step limit. SB3's default (std 1) spans the whole action box, so most
#: early actions are clipped to its faces (bang-bang moves of both
#: effectors at the step limit), which trip the slip check within a few
#: ticks. Set by that reasoning, the one value tried.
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


def train_and_evaluate(seed: int, steps: int, episodes: int) -> tuple:
    """Train PPO from ``seed`` for ``steps`` env steps; return the seed, the
    training's wall time and the evaluation episodes that reach Goal 1."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    torch.set_num_threads(1)
    make = lambda: Monitor(gymnasium.make(lg.ENV_ID, config={"goal_rad": GOAL_1}))  # noqa: E731
    venv = VecNormalize(DummyVecEnv([make]), norm_obs=False, norm_reward=True)
    model = PPO(
        "MlpPolicy",
        venv,
        seed=seed,
        n_steps=1024,
        batch_size=64,
        policy_kwargs={"log_std_init": LOG_STD_INIT},
        verbose=0,
    )
    t0 = time.perf_counter()
    model.learn(total_timesteps=steps)
    wall = time.perf_counter() - t0
    env = gymnasium.make(lg.ENV_ID, config={"goal_rad": GOAL_1})
    return seed, wall, successes(env, lambda o: model.predict(o, deterministic=True)[0], episodes, 100)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=100000)
    ap.add_argument("--episodes", type=int, default=10)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3])
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="trainings at once")
    args = ap.parse_args()
    t0 = time.perf_counter()
    ctx = multiprocessing.get_context("spawn")
    workers = max(1, min(args.jobs, len(args.seeds)))
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        runs = list(pool.map(train_and_evaluate, args.seeds, [args.steps] * len(args.seeds), [args.episodes] * len(args.seeds)))
    wall = time.perf_counter() - t0
    mpc_env = gymnasium.make(lg.ENV_ID, config={"goal_rad": GOAL_1})
    policy = lg.MpcPolicy(mpc_env)
    mpc = successes(mpc_env, policy, args.episodes, 100)
    total = sum(ok for _, _, ok in runs)
    per_seed = ", ".join(f"seed {seed}: {ok} of {args.episodes}" for seed, _, ok in runs)
    print(
        f"PPO (MlpPolicy, SB3's defaults but n_steps 1024 and log_std_init {LOG_STD_INIT:g}; reward normalised by "
        f"VecNormalize) trained for {args.steps} env steps from each of {len(runs)} seeds "
        f"({max(w for _, w, _ in runs):.0f} s for the longest training, {wall:.0f} s in all on {workers} "
        f"processes): reached Goal 1 in {total} of {len(runs) * args.episodes} evaluation episodes ({per_seed}; "
        f"deterministic actions); MpcPolicy in {mpc} of {args.episodes}."
    )


if __name__ == "__main__":
    main()
