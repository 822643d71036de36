"""The 3D studies in the second engine: the trials `study3d` runs in the
Rapier 3D world (`limb_mpc.spatial_study`), each in MuJoCo
(`limb_mpc.mujoco_world3d`) through the same 3D trial protocol, written as
records of the same shape (`limb_mpc.spatial_record`), which `study3d`
reports beside its own:

    python examples/python/study3d_mujoco.py            # the reported studies
    python examples/python/study3d_mujoco.py --tuning   # the tuning set
    cargo run --release --example study3d -- --report-only --doc docs/results_3d.md

Records: ``out/study3d/mujoco-records.jsonl`` and
``out/study3d/mujoco-tuning.jsonl`` (``--out`` sets the folder); each line
also carries the world's fingerprint. Trials run in parallel processes
(``--processes``, default one per core).
"""

import argparse
import json
import multiprocessing
import os
import pathlib
import sys
import time

import limb_mpc

try:
    from limb_mpc import mujoco_world3d
except ImportError:  # the optional extra
    sys.exit("MuJoCo is needed: pip install './crates/limb-py[mujoco]'")


def run_one(trial: dict) -> str:
    result = mujoco_world3d.run_trial(trial["config"])
    record = limb_mpc.spatial_record(trial, result.summary)
    record["world"] = mujoco_world3d.FINGERPRINT
    return json.dumps(record)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tuning", action="store_true", help="run the 3D tuning set, not the reported studies")
    ap.add_argument("--out", default="out/study3d", help="the records' folder")
    ap.add_argument("--processes", type=int, default=os.cpu_count() or 1)
    args = ap.parse_args()
    trials = limb_mpc.spatial_study("tuning" if args.tuning else "reported")
    out = pathlib.Path(args.out) / ("mujoco-tuning.jsonl" if args.tuning else "mujoco-records.jsonl")
    out.parent.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    with multiprocessing.Pool(args.processes) as pool:
        lines = pool.map(run_one, trials, chunksize=1)
    tmp = out.with_suffix(".jsonl.tmp")
    tmp.write_text("".join(line + "\n" for line in lines))
    tmp.replace(out)
    print(f"{len(lines)} trials in MuJoCo in {time.time() - t0:.1f} s; records in {out}")


if __name__ == "__main__":
    main()
