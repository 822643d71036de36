"""Sweeps of many trials on any ``concurrent.futures.Executor``."""

from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from typing import Any, Callable, Optional

from limb_mpc._core import run_trial
from limb_mpc.errors import LimbError


def _run_one(index: int, config: dict) -> dict:
    """Run one trial; a failure is recorded, not raised."""
    try:
        return {"id": str(index), "config": config, "summary": run_trial(config).summary, "error": None}
    except (LimbError, TypeError, ValueError) as e:  # a bad config or a failed simulation
        return {"id": str(index), "config": config, "summary": None, "error": f"{type(e).__name__}: {e}"}


def sweep(
    configs: list,
    executor: Optional[Executor] = None,
    on_result: Optional[Callable[[int, dict], Any]] = None,
) -> list:
    """Run the trial configs (dicts, as for ``run_trial``) and return one
    record per config, in input order: ``{"id", "config", "summary",
    "error"}`` (``id`` the config's index; ``summary`` or ``error`` None), the
    shape of a study's records (``read_records``).

    ``executor`` is any ``concurrent.futures.Executor`` (a Dask cluster's
    ``Client.get_executor()`` works too); the default is a local process
    pool. Results stream back as trials finish (``on_result(index,
    record)``); a failing trial is recorded with its error and does not stop
    the sweep.
    """
    own = executor is None
    ex = executor if executor is not None else ProcessPoolExecutor()
    try:
        futures = {ex.submit(_run_one, i, dict(c)): i for i, c in enumerate(configs)}
        out: list = [None] * len(configs)
        for fut in as_completed(futures):
            i = futures[fut]
            out[i] = fut.result()
            if on_result is not None:
                on_result(i, out[i])
        return out
    finally:
        if own:
            ex.shutdown()


def to_dataframe(records: list):
    """The records of ``sweep`` as a pandas DataFrame (needs pandas)."""
    import pandas as pd

    rows = []
    for r in records:
        row = {f"config.{k}": v for k, v in r["config"].items()}
        row.update({k: v for k, v in (r["summary"] or {}).items()})
        row["error"] = r["error"]
        rows.append(row)
    return pd.DataFrame(rows)
