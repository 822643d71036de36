"""Lift the simulated leg to Goal 1 from Python and plot the trial.

Install the package with its plotting extra, then run this file:

    pip install "./crates/limb-py[plot]"
    python examples/python/lift_leg.py            # writes out/python_lift_leg.png
"""

import pathlib
import sys

import limb_mpc

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:  # pragma: no cover - a message, not a failure mode
    sys.exit('matplotlib is missing: pip install "./crates/limb-py[plot]"')


def main() -> int:
    result = limb_mpc.run_trial({"goal_rad": [0.628, 0.385]})
    s = result.summary
    print(f"success {s['success']}, slip {s['mean_slip_cm']:.3f} cm, R^2 {s['r2']:.4f}, "
          f"max force {max(s['max_force_n']):.1f} N, lift {s['lift_time_s']:.1f} s")

    fig, (ax_q, ax_f) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for j, name in enumerate(["thigh", "shank"]):
        ax_q.plot(result.t_s, result.q[:, j], label=f"{name} q")
        ax_q.plot(result.t_s, result.target[:, j], "--", linewidth=0.8, label=f"{name} target")
        ax_f.plot(result.t_s, result.normal_force_n[:, j], label=f"{name} effector, normal")
    ax_f.axhline(150.0, color="red", linestyle=":", label="f_discomfort")
    ax_q.set_ylabel("angle (rad)")
    ax_f.set_ylabel("force (N)")
    ax_f.set_xlabel("time (s)")
    ax_q.legend(fontsize=8)
    ax_f.legend(fontsize=8)
    out = pathlib.Path("out/python_lift_leg.png")
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    print(f"wrote {out}")
    return 0 if result.success else 1


if __name__ == "__main__":
    sys.exit(main())
