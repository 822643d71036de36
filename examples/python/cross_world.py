"""The paper's evaluation in two worlds, and the supervisor's tuning across
them.

    pip install './crates/limb-py[mujoco]'
    python examples/python/cross_world.py            # everything, into out/worlds
    cargo run --release --example evaluate -- --report   # docs/results.md, "Worlds"

Runs, with the default ``SafetyParams`` (each study below is one dict, run
by the same protocol in each world: ``limb_mpc.evaluate`` in Rapier,
``limb_mpc.evaluate_in`` in MuJoCo):

- ``<world>-perfect``: the goal grid, Table I's robustness study and the
  fault study, readings exact (the supervisor is told so);
- ``<world>-realistic``: the same with realistic sensing, independent each
  tick (angle noise 0.01 rad, force noise 1 N per axis, position noise
  1 mm), the supervisor told that noise (``safety.sensor_noise``);
- ``<world>-unsupervised`` and ``<world>-unsupervised-realistic``: the goal
  grid and Table I's study with the supervisor observing only
  (``safety.enforce = false``: the paper's controller, its events recorded,
  none acted on), the reference for the supervised runs' stops;
- ``<world>-tuning``: the tuning set (``examples/studies/tuning.toml``, no
  reported goal) with every check measuring but none tripping; in MuJoCo each trial's contact physics drawn at random
  (friction, softness, pad width and rotation damping, joint damping, with
  and without the foot), seeded by the trial's id;
- ``mujoco-tuning-enforced``: the MuJoCo tuning set, contact physics drawn
  as above, with the default limits enforcing: ``tune_safety`` reads its
  slip stops for the slip limit's rule (it runs Rapier's tuning sets
  itself).

Records go to ``out/worlds/<folder>/trials.jsonl`` (resumable: a rerun
runs only what is missing), and beside a drawn folder's records the ranges
its contact physics were drawn from (``contact_ranges.json``). The report
(``evaluate --report``) reads them.
"""

import argparse
import hashlib
import json
import pathlib
import random
import sys
import tomllib

import limb_mpc

try:
    from limb_mpc import mujoco_world
except ImportError:  # the optional extra
    sys.exit("MuJoCo is needed: pip install './crates/limb-py[mujoco]'")

STUDIES = pathlib.Path(__file__).resolve().parents[1] / "studies"

#: Realistic sensing: the population study's noise figures
#: (``limb_sim::SensorErrors::realistic``), without its biases and latency,
#: independent each tick.
REALISTIC_FAULTS = {"angle_noise_rad": 0.01, "force_noise_n": [1.0, 1.0], "contact_noise_m": 0.001, "seed": 1}
REALISTIC_NOISE = {"angle_rad": 0.01, "force_n": 1.0, "position_m": 0.001}

#: The ranges the MuJoCo tuning trials' contact physics are drawn from:
#: around MuJoCo's defaults and the Rapier world's pads (friction 0.5, pads
#: 0.15 m turning against 20 N m s/rad, joint damping 1 N m s/rad).
RANGES = {
    "friction": (0.4, 0.8),
    "time_constant_s": (0.002, 0.01),
    "pad_rotation_damping_nms_per_rad": (5.0, 40.0),
    "joint_damping_scale": (0.5, 2.0),
    "pad_width_scale": (0.8, 1.2),
}
#: The chance that a MuJoCo tuning trial's leg has its foot on the ankle.
FOOT_PROBABILITY = 0.5
#: The file beside a drawn folder's records that says what its contact
#: physics were drawn from (the report reads it).
CONTACT_RANGES = "contact_ranges.json"

def study(name: str, **base) -> dict:
    doc = tomllib.loads((STUDIES / f"{name}.toml").read_text())
    merged = dict(doc.get("base", {}))
    for key, value in base.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = {**merged[key], **value}
        else:
            merged[key] = value
    doc["base"] = merged
    return doc


def drawn_contact(config: dict) -> "mujoco_world.Contact":
    """Contact physics drawn for one trial, from its goal, stiffness and
    model factors (reproducible)."""
    key = repr((config["goal_rad"], config["stiffness_n_per_m"], config["model_mass_factor"], config["model_length_factor"]))
    rng = random.Random(int(hashlib.sha256(key.encode()).hexdigest()[:16], 16))
    values = {k: rng.uniform(*r) for k, r in RANGES.items()}
    return mujoco_world.Contact(foot=rng.random() < FOOT_PROBABILITY, **values)


def tuning_world(config: dict) -> "mujoco_world.MujocoWorld":
    return mujoco_world.MujocoWorld(config, drawn_contact(config))


def evaluate_drawn(study: dict, folder: pathlib.Path) -> list:
    """``study`` in MuJoCo with each trial's contact physics drawn, into
    ``folder``, with the ranges drawn from written beside the records."""
    folder.mkdir(parents=True, exist_ok=True)
    ranges = {**{k: list(r) for k, r in RANGES.items()}, "foot_probability": FOOT_PROBABILITY}
    (folder / CONTACT_RANGES).write_text(json.dumps(ranges, indent=1) + "\n")
    return limb_mpc.evaluate_in(study, str(folder), tuning_world, world_fingerprint=drawn_fingerprint())


def run(out: pathlib.Path, only: set) -> None:
    nominal = ["goals", "robustness"]
    realistic = {"faults": REALISTIC_FAULTS, "safety": {"sensor_noise": REALISTIC_NOISE}}
    observing = {"safety": {"enforce": False}}
    # The fault study's own sensor faults are its variants: exact sensing only.
    sensing = {
        "perfect": ({}, nominal + ["faults"]),
        "realistic": (realistic, nominal),
        "unsupervised": (observing, nominal),
        "unsupervised-realistic": ({**realistic, "safety": {**realistic["safety"], "enforce": False}}, nominal),
    }
    worlds = {
        "rapier": lambda s, folder: limb_mpc.evaluate(s, str(folder), threads=2),
        "mujoco": lambda s, folder: limb_mpc.evaluate_in(s, str(folder), mujoco_world.MujocoWorld),
    }
    for world, evaluate in worlds.items():
        for mode, (base, names) in sensing.items():
            folder = f"{world}-{mode}"
            if only and folder not in only:
                continue
            for name in names:
                records = evaluate(study(name, **base), out / folder)
                print(f"{folder}/{name}: ran {len(records)}", flush=True)
        folder = f"{world}-tuning"
        if only and folder not in only:
            continue
        tuning = study("tuning", safety=limb_mpc.measuring_safety_params())
        if world == "mujoco":
            records = evaluate_drawn(tuning, out / folder)
        else:
            records = evaluate(tuning, out / folder)
        print(f"{folder}/tuning: ran {len(records)}", flush=True)
    folder = "mujoco-tuning-enforced"
    if not only or folder in only:
        enforced = study("tuning")
        records = evaluate_drawn(enforced, out / folder)
        print(f"{folder}/tuning: ran {len(records)}", flush=True)


def drawn_fingerprint() -> str:
    """The MuJoCo world's fingerprint with its contact physics drawn: the
    draws are this script's, so its source is part of it."""
    digest = hashlib.sha256(pathlib.Path(__file__).read_bytes()).hexdigest()[:16]
    return f"{mujoco_world.FINGERPRINT}+drawn-{digest}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="out/worlds", type=pathlib.Path)
    parser.add_argument("--only", nargs="*", default=[], help="folders to run, e.g. mujoco-perfect")
    args = parser.parse_args()
    run(args.out, set(args.only))


if __name__ == "__main__":
    main()
