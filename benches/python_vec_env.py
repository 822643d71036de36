"""Environment steps per second of the Gymnasium env: one env, the native
vector env (N worlds stepped in parallel in Rust) and Gymnasium's
SyncVectorEnv and AsyncVectorEnv of the same env. Run after
``pip install "./crates/limb-py[gym]"``:

    python benches/python_vec_env.py [--seconds 5]

Each runs zero actions (episodes run to their time-out, then autoreset)
for about ``--seconds`` of wall time after a warm-up; a line per variant
with its total env steps per second and its ratio to one env, and the
native vector env's overhead per step over its physics (the same worlds
stepped without the Python wrapper, ``VecLiftEnv.step`` alone).
"""

import argparse
import os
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


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=5.0)
    args = ap.parse_args()
    n = min(2, os.cpu_count() or 1)
    out = {}

    env = lg.LegLiftEnv()
    env.reset(seed=0)
    zero = np.zeros(4, dtype=np.float32)

    def single():
        _, _, term, trunc, _ = env.step(zero)
        if term or trunc:
            env.reset()

    out["one env"] = rate(single, 1, args.seconds)
    venv = lg.LegLiftVectorEnv(n)
    venv.reset(seed=0)
    zeros = np.zeros((n, 4), dtype=np.float32)
    out[f"LegLiftVectorEnv({n})"] = rate(lambda: venv.step(zeros), n, args.seconds)
    core = limb_mpc.VecLiftEnv([lg.trial_config()] * n)
    raw = np.zeros((n, 4))
    ticks = [0]

    def core_step():
        ticks[0] += 1
        if ticks[0] % 400 == 0:
            core.reset(list(range(n)), [lg.trial_config()] * n)
        core.step(raw)

    out[f"VecLiftEnv.step({n}), no wrapper"] = rate(core_step, n, args.seconds)
    for name, cls in (("SyncVectorEnv", gymnasium.vector.SyncVectorEnv), ("AsyncVectorEnv", gymnasium.vector.AsyncVectorEnv)):
        v = cls([lambda: lg.LegLiftEnv() for _ in range(n)])
        v.reset(seed=0)
        out[f"{name}({n})"] = rate(lambda: v.step(zeros), n, args.seconds)
        v.close()
    base = out["one env"]
    for k, v in out.items():
        print(f"VEC {k}: {v:.0f} env steps/s, {v / base:.2f}x one env")
    wrapper = 1.0 / out[f"LegLiftVectorEnv({n})"] - 1.0 / out[f"VecLiftEnv.step({n}), no wrapper"]
    physics = 1.0 / out[f"VecLiftEnv.step({n}), no wrapper"]
    print(f"VEC overhead of the wrapper per env step: {wrapper * 1e6:.1f} us over {physics * 1e6:.1f} us ({100 * wrapper / physics:.1f}%)")


if __name__ == "__main__":
    main()
