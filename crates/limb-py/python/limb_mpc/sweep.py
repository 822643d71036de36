"""Sweeps of many trials on any ``concurrent.futures.Executor``, their
records optionally kept in a study's record file (``out``): the same file,
key, lock and repair as ``evaluate``, so that a re-run runs only what is
missing and a killed sweep loses no finished trial."""

import json
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from typing import Any, Callable, Optional

from limb_mpc._core import RecordStore, record_trial, run_trial
from limb_mpc.errors import LimbError


def _failed(index: int, config: dict, e: Exception) -> dict:
    return {"id": str(index), "config": config, "summary": None, "error": f"{type(e).__name__}: {e}"}


def _run_one(index: int, config: dict, study: Optional[str]) -> dict:
    """Run one trial; a failure is recorded, not raised. With ``study``,
    the record line for the store comes back too (``line``)."""
    try:
        if study is None:
            return {"id": str(index), "config": config, "summary": run_trial(config).summary, "error": None}
        line = record_trial(config, str(index), study)
        rec = json.loads(line)
        return {"id": str(index), "config": config, "summary": rec["summary"], "error": rec["error"], "line": line}
    except (LimbError, TypeError, ValueError) as e:  # a bad config or a failed simulation
        return _failed(index, config, e)


def sweep(
    configs: list,
    executor: Optional[Executor] = None,
    on_result: Optional[Callable[[int, dict], Any]] = None,
    out: Optional[str] = None,
    study: str = "sweep",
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

    With ``out`` (a folder), each finished trial's record is appended to
    ``out/trials.jsonl`` as a study's (trial ``id`` of study ``study``,
    keyed by its whole resolved configuration, this build's fingerprint;
    ``read_records`` reads them) and synced before ``on_result`` hears of
    it; the file is locked for the sweep. A config that already has a
    current record there is not run again: its record is returned as it
    was written.
    """
    store = RecordStore(out) if out is not None else None
    own = executor is None
    ex = executor if executor is not None else ProcessPoolExecutor()
    try:
        out_records: list = [None] * len(configs)
        futures = {}
        for i, c in enumerate(configs):
            c = dict(c)
            if store is not None:
                try:
                    old = store.get(store.key(c, str(i), study))
                except (LimbError, TypeError, ValueError) as e:
                    out_records[i] = _failed(i, c, e)
                    if on_result is not None:
                        on_result(i, out_records[i])
                    continue
                if old is not None:
                    out_records[i] = {"id": str(i), "config": c, "summary": old["summary"], "error": old["error"]}
                    if on_result is not None:
                        on_result(i, out_records[i])
                    continue
            futures[ex.submit(_run_one, i, c, None if store is None else study)] = i
        for fut in as_completed(futures):
            i = futures[fut]
            rec = fut.result()
            line = rec.pop("line", None)
            if line is not None and store is not None:
                store.append(line)
            out_records[i] = rec
            if on_result is not None:
                on_result(i, rec)
        return out_records
    finally:
        if own:
            ex.shutdown()
        if store is not None:
            store.close()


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
