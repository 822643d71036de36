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
(``--processes``, default one per core); each finished trial's record is
appended at once to the ``.partial`` file beside the records
(`limb_mpc.append_spatial_record`, as Rapier's ``study3d`` does), from
which a run stopped part way resumes: the trials recorded there by this
build of the 3D code in this world are not run again
(`limb_mpc.finished_spatial_records`). The records file is written whole,
in the study's order, at the end (`limb_mpc.write_spatial_records`).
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


def run_one(trial: dict) -> dict:
    result = mujoco_world3d.run_trial(trial["config"])
    record = limb_mpc.spatial_record(trial, result.summary)
    record["world"] = mujoco_world3d.FINGERPRINT
    return record


def key(trial: dict) -> str:
    """A trial's identity across runs: the trial itself, in canonical
    form."""
    return json.dumps(trial, sort_keys=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tuning", action="store_true", help="run the 3D tuning set, not the reported studies")
    ap.add_argument("--out", default="out/study3d", help="the records' folder")
    ap.add_argument("--processes", type=int, default=os.cpu_count() or 1)
    args = ap.parse_args()
    trials = limb_mpc.spatial_study("tuning" if args.tuning else "reported")
    out = pathlib.Path(args.out) / ("mujoco-tuning.jsonl" if args.tuning else "mujoco-records.jsonl")
    out.parent.mkdir(parents=True, exist_ok=True)
    # This build's records of this world, from a run stopped part way.
    done = {
        key(r["trial"]): r
        for r in limb_mpc.finished_spatial_records(str(out))
        if r.get("world") == mujoco_world3d.FINGERPRINT
    }
    todo = [t for t in trials if key(t) not in done]
    t0 = time.time()
    with multiprocessing.Pool(args.processes) as pool:
        for record in pool.imap_unordered(run_one, todo, chunksize=1):
            limb_mpc.append_spatial_record(str(out), record)
            done[key(record["trial"])] = record
    limb_mpc.write_spatial_records(str(out), [done[key(t)] for t in trials])
    print(
        f"{len(todo)} trials in MuJoCo in {time.time() - t0:.1f} s ({len(trials) - len(todo)} resumed); records in {out}"
    )


if __name__ == "__main__":
    main()
