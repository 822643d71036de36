"""The leg-lift Gymnasium environment driven by the project's MPC policy.

    pip install "./crates/limb-py[gym]"
    python examples/python/gym_mpc_policy.py [--goal 0.628,0.385] [--seed N] [--frames out/gym/frames.npy]

With ``--seed`` the goal, stiffness and model error are drawn at random
(reproducibly); otherwise the episode lifts to ``--goal``. Every step prints
the joint angles, the reward and the safety margins; the rendered frames
(``render_mode="rgb_array"``) are saved as one ``(T, H, W, 3)`` uint8 array,
ready for any video writer (imageio, OpenCV, matplotlib.animation).
"""

import argparse
import pathlib

import gymnasium as gym
import numpy as np

import limb_mpc.gym  # registers limb_mpc/LegLift-v0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--goal", default="0.628,0.385", help="goal thigh,shank angles in rad")
    ap.add_argument("--seed", type=int, default=None, help="randomise goal, stiffness and model error")
    ap.add_argument("--frames", default="out/gym/frames.npy", help="where to save the rendered frames")
    args = ap.parse_args()

    env = gym.make(limb_mpc.gym.ENV_ID, render_mode="rgb_array")
    policy = limb_mpc.gym.MpcPolicy(env)
    if args.seed is None:
        options = {"goal": [float(x) for x in args.goal.split(",")]}
    else:
        options = {"randomize": True}
    obs, info = env.reset(seed=args.seed, options=options)
    cfg = info["config"]
    print(
        f"goal {cfg['goal_rad']}, K = {cfg['stiffness_n_per_m']} N/m, modelled mass x{cfg['model_mass_factor']:.3f},"
        f" length x{cfg['model_length_factor']:.3f}"
    )
    print(f"{'tick':>4} {'q_t':>7} {'q_s':>7} {'reward':>8} {'fn0':>6} {'fn1':>6} {'cone0':>6} {'cone1':>6}")
    frames = [env.render()]
    total, tick = 0.0, 0
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        tick += 1
        total += reward
        frames.append(env.render())
        s = info["safety"]
        q = env.unwrapped.raw_observation(obs)
        print(
            f"{tick:4d} {q[0]:7.3f} {q[1]:7.3f} {reward:8.4f} {s['normal_force_n'][0]:6.1f}"
            f" {s['normal_force_n'][1]:6.1f} {s['friction_margin_n'][0]:6.2f} {s['friction_margin_n'][1]:6.2f}"
        )
        if terminated or truncated:
            break
    ended = info["violation"]["kind"] if info["violation"] else "time limit"
    outcome = "goal reached" if info["goal_reached"] else f"ended: {ended}"
    print(f"{outcome} after {tick} ticks ({tick / 3:.1f} s simulated), return {total:.3f}")
    path = pathlib.Path(args.frames)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.save(path, np.stack(frames))
    print(f"wrote {len(frames)} frames to {path}")
    env.close()
    return 0 if info["goal_reached"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
