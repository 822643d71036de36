"""The robustness study (Table I, 18 trials) as a sweep on a Dask cluster.

    pip install "./crates/limb-py[dask,pandas]"
    python examples/python/sweep_dask.py [--workers 2] [--scheduler tcp://host:8786]

Without ``--scheduler`` it starts a local cluster of ``--workers`` processes;
with it, it connects to a running scheduler (the workers need limb_mpc
installed). ``limb_mpc.sweep`` takes any ``concurrent.futures.Executor``:
Dask's ``Client.get_executor()`` here; for Ray, an executor adapter over
Ray tasks (such as the ``RayExecutor`` proposed in ray-project/ray#30826)
plugs in the same way, though only Dask is tested in this project. Results
stream back as trials finish; a failing trial is recorded with its error and
does not stop the sweep.
"""

import argparse
import pathlib
import time

import distributed

import limb_mpc

STUDY = pathlib.Path(__file__).resolve().parents[1] / "studies" / "robustness.toml"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2, help="local worker processes")
    ap.add_argument("--scheduler", default=None, help="address of a running Dask scheduler")
    ap.add_argument("--study", default=str(STUDY), help="a study TOML file (examples/studies/)")
    args = ap.parse_args()

    trials = limb_mpc.study_trials(args.study)
    if args.scheduler:
        client = distributed.Client(args.scheduler)
    else:
        cluster = distributed.LocalCluster(n_workers=args.workers, threads_per_worker=1, dashboard_address=None)
        client = distributed.Client(cluster)
    t0 = time.perf_counter()

    def progress(i, record):
        ok = record["summary"]["success"] if record["summary"] else f"error: {record['error']}"
        print(f"  {time.perf_counter() - t0:6.1f} s  {trials[i]['id']:<28} {ok}")

    records = limb_mpc.sweep([t["config"] for t in trials], executor=client.get_executor(), on_result=progress)
    wall = time.perf_counter() - t0
    client.close()
    for label in sorted({t["goal_label"] for t in trials}):
        rows = [r for t, r in zip(trials, records) if t["goal_label"] == label and r["summary"]]
        n_ok = sum(r["summary"]["success"] for r in rows)
        print(f"{label}: {n_ok}/{sum(t['goal_label'] == label for t in trials)} succeeded")
    print(f"{len(records)} trials in {wall:.1f} s on {args.scheduler or f'{args.workers} local workers'}")
    try:
        df = limb_mpc.to_dataframe(records)
        print(df[["config.goal_rad", "success", "mean_slip_cm", "r2"]].to_string())
    except ImportError:
        pass
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
