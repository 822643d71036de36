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
appended at once to a ``.partial`` file beside the records, named for
this build of the extension (a hash of its binary), from which a run
stopped part way resumes (the trials already recorded there, by their
trial and world, are not run again; a partial file of another build is
removed, its trials ran other code); the records file is written whole,
in the study's order, at the end.
"""

import argparse
import hashlib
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


def build() -> str:
    """This build of the extension: a hash of its binary, which any change
    of the controller, the supervisor or the trial changes."""
    return hashlib.sha256(pathlib.Path(limb_mpc._core.__file__).read_bytes()).hexdigest()[:16]


def run_one(trial: dict) -> str:
    result = mujoco_world3d.run_trial(trial["config"])
    record = limb_mpc.spatial_record(trial, result.summary)
    record["world"] = mujoco_world3d.FINGERPRINT
    return json.dumps(record)


def run_keyed(trial: dict) -> tuple:
    return key(trial), run_one(trial)


def key(trial: dict) -> str:
    """A trial's identity across runs: the trial itself, in canonical
    form, in this world."""
    return json.dumps([trial, mujoco_world3d.FINGERPRINT], sort_keys=True)


def recorded(partial: pathlib.Path) -> dict:
    """The records a stopped run left in ``partial``, by trial; a line cut
    off by the stop is left out (its trial runs again)."""
    out = {}
    if partial.exists():
        for line in partial.read_text().splitlines():
            try:
                record = json.loads(line)
            except json.JSONDecodeError:
                continue
            if record.get("world") == mujoco_world3d.FINGERPRINT:
                out[key(record["trial"])] = line
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tuning", action="store_true", help="run the 3D tuning set, not the reported studies")
    ap.add_argument("--out", default="out/study3d", help="the records' folder")
    ap.add_argument("--processes", type=int, default=os.cpu_count() or 1)
    args = ap.parse_args()
    trials = limb_mpc.spatial_study("tuning" if args.tuning else "reported")
    out = pathlib.Path(args.out) / ("mujoco-tuning.jsonl" if args.tuning else "mujoco-records.jsonl")
    out.parent.mkdir(parents=True, exist_ok=True)
    partial = out.with_suffix(f".jsonl.{build()}.partial")
    for stale in out.parent.glob(out.name + ".*.partial"):
        if stale != partial:
            stale.unlink()
    done = recorded(partial)
    todo = [t for t in trials if key(t) not in done]
    t0 = time.time()
    with partial.open("a") as sink, multiprocessing.Pool(args.processes) as pool:
        for k, line in pool.imap_unordered(run_keyed, todo, chunksize=1):
            sink.write(line + "\n")
            sink.flush()
            done[k] = line
    lines = [done[key(t)] for t in trials]
    tmp = out.with_suffix(".jsonl.tmp")
    tmp.write_text("".join(line + "\n" for line in lines))
    tmp.replace(out)
    partial.unlink()
    print(
        f"{len(todo)} trials in MuJoCo in {time.time() - t0:.1f} s ({len(trials) - len(todo)} resumed); records in {out}"
    )


if __name__ == "__main__":
    main()
