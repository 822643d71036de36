"""Environment steps per second of the Gymnasium env: one env, the native
vector env (N worlds stepped in parallel in Rust) and Gymnasium's
SyncVectorEnv and AsyncVectorEnv of the same env. Run after
``pip install "./crates/limb-py[gym]"``:

    python benches/python_vec_env.py [--seconds 3] [--rounds 5]

Each variant runs zero actions (episodes run to their time-out, then
reset) for ``--seconds`` of wall time per round, the variants interleaved
round by round so that all see the same machine; a line per variant with
its median over the rounds of total env steps per second and its ratio to
one env's median, and the native vector env's overhead per step over its
physics: within the same vector steps, the time ``LegLiftVectorEnv.step``
spends outside the ``VecLiftEnv.step`` and ``VecLiftEnv.reset`` it calls
(an autoreset's new world and its settling are simulation), against the
time inside them (the median over the rounds), so that the two are measured on the same
worlds at the same moments rather than as the difference of two noisy
rates. The bare ``VecLiftEnv.step`` rate is shown beside it.
"""

import argparse
import multiprocessing
import os
import statistics
import time

import gymnasium
import numpy as np

import limb_mpc
import limb_mpc.gym as lg


def rate(step, n, seconds):
    step()  # warm-up
    t0, k = time.perf_counter(), 0
    while time.perf_counter() - t0 < seconds:
        step()
        k += 1
    return k * n / (time.perf_counter() - t0)


def single_env_step():
    """One env's step with zero actions, resetting at an episode's end."""
    env = lg.LegLiftEnv()
    env.reset(seed=0)
    zero = np.zeros(4, dtype=np.float32)

    def single():
        _, _, term, trunc, _ = env.step(zero)
        if term or trunc:
            env.reset()

    return single


def _alone(seconds, q):
    """One env stepped alone in its own process (for the machine's ceiling)."""
    q.put(rate(single_env_step(), 1, seconds))


def processes(n, seconds):
    """Total env steps/s of n single envs in n processes, no communication:
    what n cores give this simulation at all."""
    q = multiprocessing.Queue()
    ps = [multiprocessing.Process(target=_alone, args=(seconds, q)) for _ in range(n)]
    for p in ps:
        p.start()
    total = sum(q.get() for _ in ps)
    for p in ps:
        p.join()
    return total


class TimedCore:
    """A vector env's core whose ``step`` and ``reset`` add the time spent in
    them to ``inside``: the simulation (a reset builds the sub-env's new
    world and settles the limb on its pads, physics like a step's); the
    rest of the wrapper's step is its overhead."""

    def __init__(self, core) -> None:
        self.core, self.inside = core, 0.0

    def step(self, *args):
        t0 = time.perf_counter()
        r = self.core.step(*args)
        self.inside += time.perf_counter() - t0
        return r

    def reset(self, *args):
        t0 = time.perf_counter()
        r = self.core.reset(*args)
        self.inside += time.perf_counter() - t0
        return r

    def __getattr__(self, name):
        return getattr(self.core, name)


def wrapper_share(venv, zeros, seconds):
    """The wrapper's time outside its core's step and reset per second
    inside them, and the time inside per env step, over ``seconds`` of
    vector steps (episodes to their time-out, then autoreset)."""
    timed = TimedCore(venv._core)
    venv._core = timed
    t0, k = time.perf_counter(), 0
    while time.perf_counter() - t0 < seconds:
        venv.step(zeros)
        k += 1
    total = time.perf_counter() - t0
    venv._core = timed.core
    return (total - timed.inside) / timed.inside, timed.inside / (k * venv.num_envs)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    n = min(2, os.cpu_count() or 1)
    single = single_env_step()
    venv = lg.LegLiftVectorEnv(n)
    venv.reset(seed=0)
    zeros = np.zeros((n, 4), dtype=np.float32)
    core = limb_mpc.VecLiftEnv([lg.trial_config()] * n)
    raw = np.zeros((n, 4))
    ticks = [0]

    def core_step():
        ticks[0] += 1
        if ticks[0] % lg.MAX_EPISODE_STEPS == 0:
            core.reset(list(range(n)), [lg.trial_config()] * n)
        core.step(raw)

    sync = gymnasium.vector.SyncVectorEnv([lambda: lg.LegLiftEnv() for _ in range(n)])
    asyn = gymnasium.vector.AsyncVectorEnv([lambda: lg.LegLiftEnv() for _ in range(n)])
    sync.reset(seed=0)
    asyn.reset(seed=0)
    variants = {
        "one env": (single, 1),
        f"LegLiftVectorEnv({n})": (lambda: venv.step(zeros), n),
        f"VecLiftEnv.step({n}), no wrapper": (core_step, n),
        f"SyncVectorEnv({n})": (lambda: sync.step(zeros), n),
        f"AsyncVectorEnv({n})": (lambda: asyn.step(zeros), n),
    }
    rates = {k: [] for k in variants}
    ceiling = f"{n} envs in {n} processes, no communication (the machine's ceiling)"
    rates[ceiling] = []
    shares, inside_per_step = [], []
    for _ in range(args.rounds):
        for k, (step, m) in variants.items():
            rates[k].append(rate(step, m, args.seconds))
        rates[ceiling].append(processes(n, args.seconds))
        share, inside = wrapper_share(venv, zeros, args.seconds)
        shares.append(share)
        inside_per_step.append(inside)
    sync.close()
    asyn.close()
    out = {k: statistics.median(v) for k, v in rates.items()}
    base = out["one env"]
    for k, v in out.items():
        print(f"VEC {k}: {v:.0f} env steps/s, {v / base:.2f}x one env (median of {args.rounds} rounds of {args.seconds:g} s)")
    share = statistics.median(shares)
    physics = statistics.median(inside_per_step)
    print(
        f"VEC overhead of the wrapper per env step: {share * physics * 1e6:.1f} us over {physics * 1e6:.1f} us "
        f"({100 * share:.1f}%; the wrapper's time outside VecLiftEnv.step and reset in the same steps, median of {args.rounds} rounds)"
    )


if __name__ == "__main__":
    main()
