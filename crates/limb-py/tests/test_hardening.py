"""Hostile but fair input: no abort, no PanicException, objects
usable from any thread, errors of the right class naming the field, numpy
input accepted, Ctrl-C honoured in long calls."""

import os
import signal
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import limb_mpc
from limb_mpc import ConfigError, LimbError, _core

Q0 = np.array([0.2, -0.1])


def run_isolated(code: str) -> subprocess.CompletedProcess:
    """Run `code` in a fresh interpreter: an abort there cannot take the
    test run with it."""
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)


def test_huge_sizes_are_refused_before_any_allocation():
    code = """
import limb_mpc
cases = [
    lambda: limb_mpc.WaypointFollower([0, 0], [1e10, 1e10]),
    lambda: limb_mpc.WaypointFollower([0, 0], [1e300, 1e300]),
    lambda: limb_mpc.QpSolver(10**6, 10**6),
    lambda: limb_mpc.QpSolver(0, 0),
    lambda: limb_mpc.QpSolver(-1, 3),
    lambda: limb_mpc.QpSolver(2, 2, max_iter=-5),
    lambda: limb_mpc.Simulation().step(-1),
]
for make in cases:
    try:
        make()
    except limb_mpc.ConfigError as e:
        print("ConfigError:", e)
    else:
        raise SystemExit("accepted")
"""
    r = run_isolated(code)
    assert r.returncode == 0, r.stderr + r.stdout
    assert r.stdout.count("ConfigError") == 7, r.stdout


def test_a_panic_left_in_rust_is_a_limb_error():
    with pytest.raises(LimbError, match="internal error"):
        _core._force_panic()
    # and the interpreter is fine afterwards
    assert limb_mpc.leg().num_links == 2


def test_every_class_works_from_other_threads():
    model = limb_mpc.leg()
    ctl = limb_mpc.Controller(model, limb_mpc.MpcParams.recommended())
    sim = limb_mpc.Simulation()
    env = limb_mpc.LiftEnv()
    qp = limb_mpc.QpSolver(2, 2, method="warm_active_set")
    sup = limb_mpc.Supervisor(model, Q0, [0.628, 0.385])
    follower = limb_mpc.WaypointFollower(Q0, [0.628, 0.385])
    support = model.support(Q0)
    x = model.contact_positions(Q0)

    def work(k):
        r = ctl.step(Q0, x, support["forces_n"], support["x_eq"], [0.01, 0.01])
        sim.step(10)
        env.step(np.zeros(4))
        qp.solve(np.eye(2), np.array([1.0, -1.0]), np.eye(2), np.ones(2))
        sup.tick(0.1 * k, Q0, x, support["forces_n"], support["x_eq"])
        follower.update(Q0)
        return r.status

    with ThreadPoolExecutor(4) as ex:
        statuses = list(ex.map(work, range(8)))
    # A 0.01 rad step from the supported start pose is solved, on any thread.
    assert statuses == ["solved"] * 8
    # Many threads on one simulation: the calls are serialised, none lost.
    t0 = sim.state()["t_s"]
    with ThreadPoolExecutor(4) as ex:
        list(ex.map(lambda _: sim.step(100), range(8)))
    assert abs(sim.state()["t_s"] - t0 - 0.8) < 1e-9


def test_numpy_values_are_accepted_in_configs_and_arguments():
    cfg = limb_mpc.trial_config(
        {
            "goal_rad": np.array([0.5, 0.1]),
            "hold_s": np.float32(1.0),
            "mpc": {"beta": np.array([500, 500], dtype=np.int64), "mu": np.float64(0.3)},
            "contact_distances_m": (np.float64(0.2), 0.198),
        }
    )
    assert cfg["goal_rad"] == [0.5, 0.1] and cfg["hold_s"] == 1.0 and cfg["mpc"]["beta"] == [500.0, 500.0]
    p = limb_mpc.MpcParams(mu=np.float32(0.25), beta=np.array([400.0, 600.0]))
    assert p.to_dict()["beta"] == [400.0, 600.0]
    m = limb_mpc.leg()
    # Non-contiguous arrays are copied; integer arrays converted.
    q = np.array([[0.2, 9.0], [-0.1, 9.0]])[:, 0]
    assert not q.flags["C_CONTIGUOUS"]
    assert np.allclose(m.gravity(q), m.gravity(Q0))
    assert np.allclose(m.gravity(np.array([0, 0])), m.gravity([0.0, 0.0]))
    # Pairs as arrays, lists or tuples.
    a = limb_mpc.Simulation(q0=np.array([0.2, -0.1]), contact_distances_m=[0.2, 0.198]).state()
    b = limb_mpc.Simulation(q0=(0.2, -0.1)).state()
    assert np.allclose(a["contact_m"], b["contact_m"])


def test_wrong_types_are_type_errors_and_wrong_values_config_errors_naming_the_field():
    m = limb_mpc.leg()
    with pytest.raises(TypeError, match="complex"):
        m.gravity(np.array([0.2 + 1j, 0.1]))
    with pytest.raises(TypeError):
        m.gravity("0.2, 0.1")
    with pytest.raises(TypeError, match="complex"):
        limb_mpc.trial_config({"goal_rad": np.array([0.5 + 0j, 0.1])})
    with pytest.raises(TypeError, match="hold_s"):
        limb_mpc.trial_config({"hold_s": "long"})
    with pytest.raises(TypeError, match="mpc.beta"):
        limb_mpc.trial_config({"mpc": {"beta": [1.0, {1, 2}]}})
    with pytest.raises(ConfigError, match="mpc.alpha"):
        limb_mpc.trial_config({"mpc": {"alpha": float("nan")}})
    with pytest.raises(ConfigError, match="goal_rad"):
        limb_mpc.trial_config({"goal_rad": [0.6, 0.3, 0.1]})
    with pytest.raises(ConfigError, match="colour"):
        limb_mpc.trial_config({"colour": 1})
    with pytest.raises(ConfigError, match="length 2"):
        m.gravity([0.1, 0.2, 0.3])
    with pytest.raises(ConfigError):
        m.gravity(np.zeros((2, 2)))
    # Contact distances that run_trial would reject are rejected here too.
    with pytest.raises(ConfigError, match="contact_distances_m"):
        limb_mpc.trial_config({"contact_distances_m": [0.2, 5.0]})
    with pytest.raises(ConfigError, match="contact_distances_m"):
        limb_mpc.LiftEnv({"contact_distances_m": [0.2, 5.0]})
    # A control rate that could never end is refused, not run.
    with pytest.raises(ConfigError, match="control_rate_hz"):
        limb_mpc.run_trial({"control_rate_hz": 1e-9})
    # So is a physics step too short to reach the time-out, here and in
    # trial_config, which every Python world reads its configuration by.
    with pytest.raises(ConfigError, match="dt_s"):
        limb_mpc.run_trial({"world": {"dt_s": 1e-9}})
    with pytest.raises(ConfigError, match="dt_s"):
        limb_mpc.trial_config({"world": {"dt_s": 1e-9}})
    # Negative counts are values out of range, not OverflowError.
    with pytest.raises(ConfigError, match="max_iter"):
        limb_mpc.Controller(m, max_iter=-1)


def test_a_sweep_records_bad_configs_and_goes_on():
    from concurrent.futures import ThreadPoolExecutor as Pool

    with Pool(2) as ex:
        out = limb_mpc.sweep([{"hold_s": "long"}, {"goal_rad": np.array([0.3, -0.05]), "hold_s": 0.5}], ex)
    assert out[0]["error"].startswith("TypeError") and out[0]["summary"] is None
    # The small lift (0.3, -0.05 rad, the README's) succeeds.
    assert out[1]["error"] is None and out[1]["summary"]["success"] is True


def test_ctrl_c_interrupts_long_calls():
    def interrupt_soon():
        time.sleep(0.3)
        os.kill(os.getpid(), signal.SIGINT)

    # Python's own Ctrl-C handler, whatever the process inherited: a process
    # started in the background by a non-interactive shell ignores SIGINT,
    # and Python then installs no handler.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        # A long hold: several seconds of wall time uninterrupted.
        for call in [
            lambda: limb_mpc.run_trial({"hold_s": 3000.0, "timeout_s": 3500.0}),
            lambda: limb_mpc.Simulation().step(3_000_000),
        ]:
            threading.Thread(target=interrupt_soon).start()
            start = time.monotonic()
            with pytest.raises(KeyboardInterrupt):
                call()
            assert time.monotonic() - start < 3.0
    finally:
        signal.signal(signal.SIGINT, previous)


STUDY = {
    "name": "kill-test",
    "goals": [[0.3, -0.2], [0.25, -0.15], [0.3, -0.1]],
    "stiffness": ["medium", "high"],
    "base": {"hold_s": 0.5, "settle_s": 0.5},
}


def keys(jsonl):
    import json

    if not jsonl.exists():
        return []
    out = []
    for line in jsonl.read_text().splitlines():
        try:
            out.append(json.loads(line)["key"])
        except (ValueError, KeyError):
            pass
    return out


def test_evaluate_killed_twenty_times_loses_nothing_and_repeats_nothing(tmp_path):
    import json
    import random

    out = tmp_path / "out"
    jsonl = out / "trials.jsonl"
    code = "import json, sys, limb_mpc; limb_mpc.evaluate(json.loads(sys.argv[1]), sys.argv[2], threads=2)"
    rng = random.Random(14)
    seen = []
    for _ in range(20):
        p = subprocess.Popen([sys.executable, "-c", code, json.dumps(STUDY), str(out)])
        time.sleep(rng.uniform(0.0, 0.8))
        p.kill()
        p.wait()
        now = keys(jsonl)
        assert all(k in now for k in seen), "a finished trial was lost"
        seen = now
    limb_mpc.evaluate(STUDY, str(out), threads=2)
    final = keys(jsonl)
    ids = [t["id"] for t in limb_mpc.study_trials(STUDY)]
    assert len(final) == len(ids) == len(set(final)), (len(final), len(ids))
    # A rerun does nothing; a second concurrent run would be refused.
    assert limb_mpc.evaluate(STUDY, str(out), threads=2) == []


def test_presets_are_named_the_same_everywhere():
    paper = limb_mpc.trial_config(preset="paper")
    ours = limb_mpc.trial_config()
    assert paper["follower"]["advance"] == "one_per_tick" and paper["follower"]["integral_gain"] == 0.0
    assert paper["mpc"]["relax_on_failure"] is False and ours["mpc"]["relax_on_failure"] is True
    assert paper["mpc"] == limb_mpc.MpcParams.paper().to_dict()
    assert ours["mpc"] == limb_mpc.MpcParams.recommended().to_dict()
    # A dict's keys go on top of the preset.
    c = limb_mpc.trial_config({"follower": {"q_step_rad": 0.02}}, preset="paper")
    assert c["follower"]["q_step_rad"] == 0.02 and c["follower"]["advance"] == "one_per_tick"
    with pytest.raises(ConfigError, match="preset"):
        limb_mpc.trial_config(preset="papr")
    trials = limb_mpc.study_trials({"name": "s", "goals": [[0.3, -0.2]]}, preset="paper")
    assert trials[0]["preset"] == "paper" and trials[0]["config"]["follower"]["advance"] == "one_per_tick"


def test_a_leg_from_body_mass_height_and_sex():
    a = limb_mpc.leg(body_mass_kg=73.0, height_m=1.741)
    p = a.params
    assert abs(p["links"][0]["length_m"] - 0.422) < 1e-9 and abs(p["links"][0]["mass_kg"] - 0.1416 * 73.0) < 1e-9
    f = limb_mpc.leg(body_mass_kg=61.9, height_m=1.735, sex="female")
    assert f.params["links"][0]["length_m"] < p["links"][0]["length_m"]
    with pytest.raises(ConfigError):
        limb_mpc.leg(body_mass_kg=73.0)
    with pytest.raises(ConfigError):
        limb_mpc.leg(body_mass_kg=73.0, height_m=1.7, sex="x")


def test_leg_passive_scale_is_a_model_parameter():
    m = limb_mpc.leg(passive="riener_edrich1999", passive_scale=2.0)
    assert m.params["passive_scale"] == 2.0
    assert limb_mpc.leg().params["passive_scale"] == 1.0
    with pytest.raises(limb_mpc.LimbError, match="passive_scale"):
        limb_mpc.leg(passive_scale=-1.0)


def test_an_arm_from_de_levas_tables_and_its_joint_limits():
    a = limb_mpc.arm()
    p = a.params
    # de Leva's reference male: upper arm 0.282 m and 2.71% of 73 kg.
    assert abs(p["links"][0]["length_m"] - 0.282) < 1e-9 and abs(p["links"][0]["mass_kg"] - 0.0271 * 73.0) < 1e-9
    f = limb_mpc.arm(body_mass_kg=61.9, height_m=1.735, sex="female")
    assert f.params["links"][1]["mass_kg"] < p["links"][1]["mass_kg"]
    limits = limb_mpc.arm_joint_limits()
    assert [l["name"] for l in limits] == ["shoulder", "elbow"]
    # The limits are the controller's: a controller of the arm takes them.
    params = limb_mpc.MpcParams.from_dict({"joint_limits": limits})
    limb_mpc.Controller(a, params=params)
    with pytest.raises(ConfigError, match="thigh_length_m"):
        limb_mpc.arm(thigh_length_m=0.4)
    with pytest.raises(ConfigError):
        limb_mpc.arm(body_mass_kg=73.0)
