"""Sweeps on a local Dask cluster (distributed.LocalCluster)."""

import pathlib

import pytest

distributed = pytest.importorskip("distributed")

import limb_mpc  # noqa: E402

ROBUSTNESS = pathlib.Path(__file__).resolve().parents[3] / "examples" / "studies" / "robustness.toml"


@pytest.fixture(scope="module")
def client():
    # Two worker processes with one thread each: the 2-core machine of CI.
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as c:
        yield c


def test_dask_sweep_matches_serial_and_records_bad_config(client):
    configs = [
        {"goal_rad": [0.628, 0.385]},
        {"goal_rad": [0.471, -0.443], "stiffness_n_per_m": 2000.0, "damping_ns_per_m": 849.0},
        {"goal_rad": [0.628, 0.385], "no_such_key": 1.0},  # a bad config
        {"goal_rad": [0.5, 0.2], "model_length_factor": 0.85},
    ]
    seen = []
    records = limb_mpc.sweep(configs, executor=client.get_executor(), on_result=lambda i, r: seen.append(i))
    assert sorted(seen) == [0, 1, 2, 3]  # streamed back, one call per trial
    assert records[2]["summary"] is None and "no_such_key" in records[2]["error"]
    for i in (0, 1, 3):
        assert records[i]["error"] is None
        serial = limb_mpc.run_trial(configs[i]).summary  # the same trial in this process
        assert records[i]["summary"] == serial


def test_robustness_study_on_dask_matches_rust_evaluate(client, tmp_path):
    # The 18 trials of Table I, by the Rust evaluation (its rayon pool) ...
    rust = {r["id"]: r for r in limb_mpc.evaluate(str(ROBUSTNESS), str(tmp_path), threads=2)}
    trials = limb_mpc.study_trials(str(ROBUSTNESS))
    assert len(trials) == len(rust) == 18
    # ... and on the Dask cluster through sweep(): the same summary, trial for trial.
    records = limb_mpc.sweep([t["config"] for t in trials], executor=client.get_executor())
    for t, r in zip(trials, records):
        assert r["error"] is None, (t["id"], r["error"])
        assert r["summary"] == rust[t["id"]]["summary"], t["id"]


POPULATION = ROBUSTNESS.with_name("population.toml")


def test_population_slice_on_dask_matches_rust_evaluate(client, tmp_path):
    # The first two bodies of the population study (a body is drawn from the
    # seed and its index alone, so these are the study's own bodies 0 and 1),
    # each at its four goals: by the Rust evaluation and on the Dask cluster.
    text = POPULATION.read_text().replace("bodies = 200", "bodies = 2")
    assert "bodies = 2\n" in text
    study = tmp_path / "population_slice.toml"
    study.write_text(text)
    full = limb_mpc.study_trials(str(POPULATION))
    trials = limb_mpc.study_trials(str(study))
    assert len(trials) == 8
    assert [t["config"] for t in trials] == [t["config"] for t in full[:8]]
    rust = {r["id"]: r for r in limb_mpc.evaluate(str(study), str(tmp_path / "out"), threads=2)}
    records = limb_mpc.sweep([t["config"] for t in trials], executor=client.get_executor())
    for t, r in zip(trials, records):
        assert r["error"] is None, (t["id"], r["error"])
        assert r["summary"] == rust[t["id"]]["summary"], t["id"]
        # The true-body reachability is part of the record.
        assert r["summary"]["true_reach"] is not None, t["id"]


def test_a_sweep_into_a_record_file_is_a_study_and_resumes(client, tmp_path):
    configs = [
        {"goal_rad": [0.628, 0.385], "timeout_s": 30.0},
        {"goal_rad": [0.628, 0.385], "no_such_key": 1.0},  # a bad config: not recorded
        {"goal_rad": [0.5, 0.2], "stiffness_n_per_m": 700.0, "damping_ns_per_m": 500.0, "timeout_s": 30.0},
    ]
    first = limb_mpc.sweep(configs, executor=client.get_executor(), out=str(tmp_path))
    on_file = limb_mpc.read_records(str(tmp_path / "trials.jsonl"))
    # One record per runnable config, in a study's shape (key, fingerprint),
    # its summary the one the sweep returned.
    assert sorted(r["id"] for r in on_file) == ["0", "2"]
    by_id = {r["id"]: r for r in on_file}
    for i in (0, 2):
        assert by_id[str(i)]["study"] == "sweep" and len(by_id[str(i)]["key"]) == 32
        assert by_id[str(i)]["summary"] == first[i]["summary"]
    assert by_id["0"]["stiffness"] == "medium" and by_id["2"]["stiffness"] is None
    assert "no_such_key" in first[1]["error"]
    # Again into the same folder: nothing runs, the records come back.
    ran = []
    second = limb_mpc.sweep(configs, executor=client.get_executor(), out=str(tmp_path), on_result=lambda i, r: ran.append(i))
    assert sorted(ran) == [0, 1, 2]
    assert [r["summary"] for r in second] == [r["summary"] for r in first]
    assert len(limb_mpc.read_records(str(tmp_path / "trials.jsonl"))) == 2
    # While a store holds the file, a sweep into it is refused.
    with limb_mpc.RecordStore(str(tmp_path)):
        with pytest.raises(limb_mpc.LimbError, match="lock"):
            limb_mpc.sweep(configs[:1], executor=client.get_executor(), out=str(tmp_path))
