"""Tests of the limb_mpc Python package (the PyO3 bindings)."""

import ast
import pathlib
import re
import threading
import time

import numpy as np
import pytest

import limb_mpc
from limb_mpc import _core

Q0 = np.array([0.2, -0.1])


def test_shapes_and_dtypes():
    m = limb_mpc.leg()
    assert m.num_links == 2 and m.num_contacts == 2
    for arr, shape in [
        (m.contact_positions(Q0), (4,)),
        (m.jacobian(Q0), (4, 2)),
        (m.gravity(Q0), (2,)),
        (m.linearize(Q0)[0], (2, 4)),
        (m.linearize(Q0)[1], (4, 4)),
        (m.support(Q0)["x_eq"], (4,)),
    ]:
        assert isinstance(arr, np.ndarray) and arr.dtype == np.float64 and arr.shape == shape
    # Lists and tuples are accepted as well as arrays.
    assert np.allclose(m.gravity([0.2, -0.1]), m.gravity(Q0))
    assert "LimbModel" in repr(m)


def central_jacobian(f, x, h):
    cols = []
    for k in range(len(x)):
        e = np.zeros_like(x)
        e[k] = h
        cols.append((f(x + e) - f(x - e)) / (2 * h))
    return np.stack(cols, axis=1)


def test_jacobian_matches_finite_differences():
    m = limb_mpc.leg()
    q = np.array([0.4, -0.3])
    fd = central_jacobian(m.contact_positions, q, 1e-6)
    # Central differences of trig functions: error ~h^2 + eps/h ~ 1e-10.
    assert np.allclose(m.jacobian(q), fd, atol=1e-8)


def test_exact_linearization_matches_finite_differences_of_the_equilibrium():
    m = limb_mpc.leg()
    s = m.support(Q0)
    dq_dxeq, df_dxeq = m.linearize(Q0, exact=True, forces=s["forces_n"])
    fd = central_jacobian(lambda x: m.equilibrium(x, Q0), s["x_eq"], 1e-6)
    assert np.linalg.norm(dq_dxeq - fd) / np.linalg.norm(fd) < 1e-5
    # The paper's form differs by tens of percent (it holds the Jacobian fixed).
    paper, _ = m.linearize(Q0)
    assert 0.05 < np.linalg.norm(paper - dq_dxeq) / np.linalg.norm(dq_dxeq) < 0.5
    assert df_dxeq.shape == (4, 4)


def test_stability_is_the_smallest_eigenvalue_of_the_exact_linearisation_matrix():
    m = limb_mpc.leg()
    goal_1 = np.array([0.628, 0.385])
    # Goal 1 on its normal support: stable at K = 1000 N/m, a saddle at 500.
    assert m.stability(goal_1, stiffness=1000.0)["min_eigenvalue_nm_per_rad"] > 0.0
    low = m.stability(goal_1, stiffness=500.0)
    assert low["min_eigenvalue_nm_per_rad"] < 0.0
    h = low["hessian"]
    assert np.isclose(np.linalg.eigvalsh(h).min(), low["min_eigenvalue_nm_per_rad"])
    assert np.allclose(h @ low["mode"], low["min_eigenvalue_nm_per_rad"] * low["mode"])
    # Its gradient in q (forces held fixed) against central differences.
    f = m.support(goal_1, stiffness=500.0)["forces_n"]
    lam = lambda q: m.stability(q, stiffness=500.0, forces=f)["min_eigenvalue_nm_per_rad"]
    fd = np.array([(lam(goal_1 + e) - lam(goal_1 - e)) / 2e-6 for e in np.eye(2) * 1e-6])
    assert np.allclose(low["grad_q"], fd, atol=1e-5)
    with pytest.raises(ValueError):
        m.stability([np.nan, 0.0])


def start_state(m):
    s = m.support(Q0)
    return Q0, m.contact_positions(Q0), s["forces_n"], s["x_eq"]


def test_controller_step():
    m = limb_mpc.leg()
    ctl = limb_mpc.Controller(m, limb_mpc.MpcParams())
    q, x, f, x_eq = start_state(m)
    r = ctl.step(q, x, f, x_eq, [0.01, 0.01])
    assert r.status == "solved" and r.solver_status == "Solved"
    # Active rows in the one text form the Rust logs use (ConstraintRow's Display).
    assert all(re.fullmatch(r"(joint\d|step\d\d|friction\d|normal\d)[+-]|stability", a) for a in r.active), r.active
    assert np.all(np.abs(r.dx_eq) <= 0.01 + 1e-12)
    assert np.allclose(r.x_eq, x_eq + r.dx_eq)
    assert r.predicted_q.shape == (2,) and r.iterations > 0
    # The same state gives the same step (the controller is deterministic).
    r2 = limb_mpc.Controller(m, limb_mpc.MpcParams()).step(q, x, f, x_eq, [0.01, 0.01])
    assert np.array_equal(r.dx_eq, r2.dx_eq)
    # With every limit loosened the step is the unconstrained least-squares
    # minimiser of the three cost terms, recomputed here in numpy.
    loose = limb_mpc.MpcParams(step_limit_m=1.0, mu=10.0, f_break_n=0.0, f_discomfort_n=1e4, joint_limits=[])
    r = limb_mpc.Controller(m, loose).step(q, x, f, x_eq, [0.003, 0.002])
    assert r.active == []
    Q, F = m.linearize(q)
    p = loose.to_dict()
    n = np.array([np.sin(q[0]), -np.cos(q[0]), np.sin(q[1]), -np.cos(q[1])])
    w = F[0:2].T @ n[0:2] - F[2:4].T @ n[2:4]
    d = n[0:2] @ f[0:2] - n[2:4] @ f[2:4]
    P = 2 * p["alpha"] * Q.T @ Q + 2 * p["gamma"] * np.outer(w, w)
    c = -2 * p["alpha"] * Q.T @ np.array([0.003, 0.002]) + 2 * p["gamma"] * d * w
    for i in range(2):
        Fi = F[2 * i : 2 * i + 2]
        P += 2 * p["beta"][i] * Fi.T @ Fi
        c += 2 * p["beta"][i] * Fi.T @ f[2 * i : 2 * i + 2]
    u = -np.linalg.solve(P, c)
    assert np.allclose(r.dx_eq, u, rtol=1e-5, atol=1e-9)


def test_float64_arrays_are_read_in_place_whatever_their_strides():
    # The binding reads 1-D float64 arrays without numpy calls; strided and
    # read-only ones must give the same step as contiguous ones, and a wrong
    # length is still an error naming the argument.
    m = limb_mpc.leg()
    q, x, f, x_eq = start_state(m)
    ref = limb_mpc.Controller(m, limb_mpc.MpcParams()).step(q, x, f, x_eq, [0.01, 0.01])
    strided = np.repeat(np.asarray(x, dtype=float), 2)[::2]
    assert not strided.flags.c_contiguous
    frozen = np.array(f, dtype=float)
    frozen.setflags(write=False)
    r = limb_mpc.Controller(m, limb_mpc.MpcParams()).step(q, strided, frozen, x_eq, [0.01, 0.01])
    assert np.array_equal(r.dx_eq, ref.dx_eq)
    with pytest.raises(limb_mpc.ConfigError, match="`x` must have length 4"):
        limb_mpc.Controller(m, limb_mpc.MpcParams()).step(q, strided[:3], f, x_eq, [0.01, 0.01])
    with pytest.raises(limb_mpc.ConfigError, match="`f` contains NaN"):
        limb_mpc.Controller(m, limb_mpc.MpcParams()).step(q, x, np.full(4, np.nan), x_eq, [0.01, 0.01])

def test_time_rust_steps_takes_the_steps_arguments():
    m = limb_mpc.leg()
    ctl = limb_mpc.Controller(m, limb_mpc.MpcParams())
    q, x, f, x_eq = start_state(m)
    assert ctl.time_rust_steps((q, x, f, x_eq, [0.01, 0.01]), 3) > 0.0
    with pytest.raises(limb_mpc.ConfigError, match="args"):
        ctl.time_rust_steps((q, x, f, x_eq), 3)
    with pytest.raises(limb_mpc.ConfigError, match="dq_des"):
        ctl.time_rust_steps((q, x, f, x_eq, [0.01]), 3)
    with pytest.raises(TypeError):
        ctl.time_rust_steps([q, x, f, x_eq, [0.01, 0.01]], 3)

def test_waypoint_follower():
    fol = limb_mpc.WaypointFollower([0.0, 0.0], [0.1, 0.0])
    dq, active, reached = fol.update([0.0, 0.0])
    assert dq.shape == (2,) and active == 5 and not reached
    assert fol.waypoints.shape == (10, 2)


def test_full_trial_succeeds():
    r = limb_mpc.run_trial({"goal_rad": [0.471, -0.443]})
    assert r.success, r.summary
    s = r.summary
    assert s["max_slip_cm"] < 1.5 and s["r2"] > 0.98
    assert r.q.shape == (len(r.t_s), 2) and r.normal_force_n.dtype == np.float64
    assert np.all(r.normal_force_n < 150.0)


def test_simulation_steps():
    sim = limb_mpc.Simulation()
    st = sim.state()
    sim.set_equilibrium(st["contact_m"] + np.array([0.0, 0.08, 0.0, 0.05]))
    sim.step(200)
    st2 = sim.state()
    assert st2["t_s"] == pytest.approx(0.2)
    assert st2["force_n"].shape == (4,) and st2["effector_pose"].shape == (2, 3)
    assert st2["force_n"][1] > 0  # the thigh effector pushes the leg up


def test_exceptions():
    assert issubclass(limb_mpc.ConfigError, ValueError)
    for cls in [limb_mpc.ConfigError, limb_mpc.ModelError, limb_mpc.SolverError, limb_mpc.SimulationError]:
        assert issubclass(cls, limb_mpc.LimbError)
        # Declared once, in the extension: the classes the Rust code raises.
        assert getattr(_core, cls.__name__) is cls and getattr(limb_mpc.errors, cls.__name__) is cls
    m = limb_mpc.leg()
    with pytest.raises(limb_mpc.ConfigError):
        limb_mpc.leg(thigh_mas_kg=12.0)
    with pytest.raises(limb_mpc.ConfigError):
        limb_mpc.leg(thigh_mass_kg=-1.0)
    with pytest.raises(limb_mpc.ConfigError):
        m.gravity([0.2, float("nan")])
    with pytest.raises(ValueError):
        m.jacobian([0.2])
    with pytest.raises(limb_mpc.ConfigError):
        limb_mpc.MpcParams(alpah=1.0)
    with pytest.raises(limb_mpc.ConfigError):
        limb_mpc.MpcParams(mu=-1.0)
    with pytest.raises(limb_mpc.ConfigError):
        limb_mpc.run_trial({"goal_rad": [0.3, 0.5]})  # hyperextended knee
    with pytest.raises(limb_mpc.ConfigError):
        limb_mpc.run_trial({"stiffness_n_per_m": -5.0})
    # The leg past vertical cannot be held by pushing only.
    with pytest.raises(limb_mpc.ModelError):
        m.support([2.0, 2.5])
    # One contact at the hip of a horizontal link: the linear model is singular.
    hip = limb_mpc.LimbModel(
        {"links": [{"length_m": 0.43, "mass_kg": 12.3, "com_m": 0.215, "radius_m": 0.0}]},
        {"contacts": [{"link": 0, "distance_m": 0.0}]},
    )
    with pytest.raises(limb_mpc.ModelError):
        hip.linearize([0.0])
    with pytest.raises(limb_mpc.ConfigError):
        limb_mpc.LimbModel({"links": [], "colour": "red"})
    # One interior-point iteration cannot solve the QP (Clarabel alone: the
    # default active-set solve would certify this feasible QP without it).
    ctl = limb_mpc.Controller(m, limb_mpc.MpcParams(qp_method="clarabel"), max_iter=1, raise_on_failure=True)
    with pytest.raises(limb_mpc.SolverError):
        ctl.step(*start_state(m), [0.05, 0.05])
    # An output directory that is a file.
    with pytest.raises(limb_mpc.SimulationError):
        limb_mpc.evaluate({"name": "x", "goals": [[0.3, -0.2]]}, out=__file__)


def test_long_calls_release_the_gil():
    # While a trial runs in Rust on another thread, this thread keeps running
    # Python: it records times inside the trial's interval, which it could not
    # if the extension held the GIL (an ordering check, not a speed limit).
    span = {}

    def work():
        span["start"] = time.perf_counter()
        limb_mpc.run_trial({"goal_rad": [0.628, 0.385]})
        span["end"] = time.perf_counter()

    th = threading.Thread(target=work)
    stamps = []
    th.start()
    while th.is_alive():
        stamps.append(time.perf_counter())
        time.sleep(0.001)
    th.join()
    start, end = span["start"], span["end"]
    inside = [t for t in stamps if start + 0.1 * (end - start) < t < end - 0.1 * (end - start)]
    assert len(inside) >= 10, (len(inside), end - start)


def test_stubs_match_the_module():
    stub = pathlib.Path(limb_mpc.__file__).with_name("_core.pyi")
    tree = ast.parse(stub.read_text())
    stubbed = {n.name for n in tree.body if isinstance(n, (ast.ClassDef, ast.FunctionDef))}
    public = {n for n in dir(_core) if not n.startswith("_")}
    assert stubbed == public, (stubbed ^ public)
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            cls = getattr(_core, node.name)
            for item in node.body:
                name = getattr(item, "name", None) or getattr(getattr(item, "target", None), "id", None)
                if name and not name.startswith("__"):
                    assert hasattr(cls, name), f"{node.name}.{name} in the stub but not in the module"


def test_step_equals_rust():
    """The Python step equals the Rust step stored by limb-mpc's fixture test."""
    import json

    path = pathlib.Path(__file__).resolve().parents[2] / "limb-mpc/tests/fixtures/step_start.json"
    fx = json.loads(path.read_text())
    ctl = limb_mpc.Controller(limb_mpc.leg(), limb_mpc.MpcParams())
    r = ctl.step(fx["q"], fx["x"], fx["f"], fx["x_eq"], fx["dq_des"])
    assert np.allclose(r.dx_eq, fx["dx_eq"], rtol=0, atol=1e-12)
    assert np.allclose(r.predicted_q, fx["predicted_q"], rtol=0, atol=1e-12)
    assert r.iterations == fx["iterations"]


def test_qp_solver_matches_a_recorded_controller_qp():
    import json

    path = pathlib.Path(__file__).resolve().parents[3] / "benches/fixtures/qp_trials.json"
    qps = json.loads(path.read_text())[:10]
    solver = limb_mpc.QpSolver(4, len(qps[0]["h"]))
    for q in qps:
        x, status, iterations = solver.solve(np.array(q["p"]), q["c"], np.array(q["g"]), q["h"])
        assert status == "Solved" and iterations > 0
        # The controller solved the same QP in scaled variables; both to
        # Clarabel's tolerance.
        assert np.max(np.abs(x - np.array(q["solution"]))) < 1e-5
    with pytest.raises(limb_mpc.ConfigError):
        solver.solve(np.eye(3), [0, 0, 0], np.zeros((20, 3)), np.zeros(20))
    assert solver.last_solver == "clarabel"
    warm = limb_mpc.QpSolver(4, len(qps[0]["h"]), method="warm_active_set")
    assert warm.last_solver == "none"
    warm.solve(np.array(qps[0]["p"]), qps[0]["c"], np.array(qps[0]["g"]), qps[0]["h"])
    # The controller's own QP is solved by the active set, without Clarabel.
    assert warm.last_solver == "active_set"
    # The methods are MpcParams.qp_method's (one serde form).
    with pytest.raises(limb_mpc.ConfigError, match="method.*warm_active_set"):
        limb_mpc.QpSolver(2, 2, method="simplex")


def test_sweep_records_errors_and_matches_threads():
    from concurrent.futures import ThreadPoolExecutor

    cfgs = [
        {"goal_rad": [0.3, -0.2], "hold_s": 0.5, "settle_s": 0.5},
        {"goal_rad": [0.3, 0.5]},  # hyperextended: a ConfigError, recorded
        {"goal_rad": [0.25, -0.15], "hold_s": 0.5, "settle_s": 0.5},
    ]
    seen = []
    procs = limb_mpc.sweep(cfgs, on_result=lambda i, r: seen.append(i))
    assert sorted(seen) == [0, 1, 2]
    assert procs[1]["summary"] is None and procs[1]["error"].startswith("ConfigError")
    assert procs[0]["summary"]["success"] and procs[2]["summary"]["success"]
    with ThreadPoolExecutor(2) as ex:
        threads = limb_mpc.sweep(cfgs, executor=ex)
    # Deterministic trials: the same results on processes and threads.
    assert [r["summary"] for r in threads] == [r["summary"] for r in procs]
    # One record shape for sweeps and studies.
    assert [r["id"] for r in procs] == ["0", "1", "2"]
    assert all(set(r) == {"id", "config", "summary", "error"} for r in procs)


def test_study_records_have_the_sweeps_shape(tmp_path):
    study = {"name": "shape", "goals": [[0.3, -0.2]], "base": {"hold_s": 0.5, "settle_s": 0.5}}
    (rec,) = limb_mpc.evaluate(study, str(tmp_path))
    assert {"id", "config", "summary", "error"} <= set(rec) and rec["error"] is None
    assert rec["summary"]["success"] and "Ok" not in rec["summary"]
    assert limb_mpc.read_records(str(tmp_path / "trials.jsonl")) == [rec]
    # A file in the old encoding reads the same.
    import json

    line = dict(rec, summary={"Ok": rec["summary"]})
    del line["error"]
    old = tmp_path / "old.jsonl"
    old.write_text(json.dumps(line) + "\n")
    assert limb_mpc.read_records(str(old)) == [rec]


def test_supervisor_lifts_on_a_quasistatic_state_and_reports_sensor_faults():
    model = limb_mpc.leg()
    q0 = np.array([0.2, -0.1])
    sup = limb_mpc.Supervisor(model, q0, [0.628, 0.385])
    s = model.support(q0, 1000.0)
    x = model.contact_positions(q0)
    out = sup.tick(0.0, q0, x, s["forces_n"], s["x_eq"])
    assert out["command"] == "move" and out["events"] == []
    step = out["x_eq"] - s["x_eq"]
    assert np.all(np.abs(step) <= 0.01 + 1e-12)
    # A NaN force reading is a sensor fault: the effectors are held still.
    f_bad = np.array(s["forces_n"], dtype=float)
    f_bad[0] = np.nan
    out2 = sup.tick(1 / 3, q0, x, f_bad, out["x_eq"])
    assert out2["command"] == "hold" and np.array_equal(out2["x_eq"], out["x_eq"])
    # Centres of pressure are optional; given, they have one point per contact.
    with pytest.raises(limb_mpc.LimbError, match="pressure_centers_m"):
        sup.tick(2 / 3, q0, x, s["forces_n"], out["x_eq"], pressure_centers_m=[0.0, 0.0])
    assert out2["events"][0]["kind"] == "sensor" and out2["events"][0]["fault"] == "non_finite"
    assert out2["events"][0]["sensor"] == "forces" and out2["events"][0]["response"] == "hold_until_sane"
    assert sup.outcome == "stopped" and len(sup.events) == 1
    with pytest.raises(limb_mpc.ConfigError, match="length"):
        sup.tick(2 / 3, q0, x[:2], s["forces_n"], s["x_eq"])
    with pytest.raises(TypeError):
        sup.tick(2 / 3, "q", x, s["forces_n"], s["x_eq"])


def test_supervisor_refuses_goal_1_at_low_stiffness():
    model = limb_mpc.leg()
    sup = limb_mpc.Supervisor(model, [0.2, -0.1], [0.628, 0.385], stiffness=500.0)
    q0 = np.array([0.2, -0.1])
    s = model.support(q0, 500.0)
    out = sup.tick(0.0, q0, model.contact_positions(q0), s["forces_n"], s["x_eq"])
    assert out["command"] == "done" and sup.outcome == "refused"
    (event,) = out["events"]
    assert event["response"] == "refuse"
    assert event["kind"] == "unreachable" and "stability" in event["reason"]
    with pytest.raises(limb_mpc.ConfigError):
        limb_mpc.Supervisor(model, [0.2, -0.1], [0.628, 0.385], safety={"no_such_key": 1})


def test_a_step_results_arrays_are_read_only_and_kept():
    ctl = limb_mpc.Controller(limb_mpc.leg(), limb_mpc.MpcParams.recommended(), stiffness=1000.0)
    q = np.array([0.3, -0.1])
    x = limb_mpc.leg().contact_positions(q)
    f = np.array([0.0, 40.0, 0.0, 20.0])
    r = ctl.step(q, x, f, x, np.array([0.01, 0.01]))
    assert r.dx_eq is r.dx_eq, "the same array each time, not a copy per access"
    with pytest.raises(ValueError):
        r.dx_eq[0] = 1.0
    assert np.allclose(r.x_eq, x + r.dx_eq)


def test_assess_says_whether_the_sensing_caused_a_stop():
    base = {"goal_rad": [0.3, -0.2], "hold_s": 0.5, "settle_s": 0.5}
    dropout = dict(base, faults={"force_dropout": {"start_s": 1.0, "duration_s": 1.0}})
    clean, dropped = limb_mpc.sweep([base, dropout])
    a = limb_mpc.assess(clean)
    assert a["outcome"] == "reached" and a["caused_by_sensing"] is None and a["harms"] == []
    assert clean["summary"]["events_on_true_signals"] == []
    # The force readings drop out: a sensor stop the true signals do not show.
    assert dropped["summary"]["status"]["safety_stop"]["event"]["sensor"]["sensor"] == "forces"
    assert limb_mpc.assess(dropped)["caused_by_sensing"] is True
    assert all(e["kind"] != "sensor" for e in dropped["summary"]["events_on_true_signals"])
