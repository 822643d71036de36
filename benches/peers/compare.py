"""Solve every recorded controller QP with our binding and with peers, in
one process, and compare times and solutions.

    python -m venv .venv && . .venv/bin/activate
    pip install ./crates/limb-py -r benches/peers/requirements.txt
    cargo run --release --example record_qps      # regenerates the fixture
    python benches/peers/compare.py

Each QP is `minimise 1/2 u'Pu + c'u subject to G u <= h` (u = dx_eq in m,
4 variables, 20 rows) from a tick of the nominal Goal-1 or Goal-2 trial.
Every peer's solution must agree with the controller's to 1e-5 (m):
a disagreement fails the script (exit code 1).
"""

import json
import pathlib
import platform
import statistics
import sys
import time
import warnings

import numpy as np

import limb_mpc

FIXTURE = pathlib.Path(__file__).resolve().parents[1] / "fixtures" / "qp_trials.json"
TOL = 1e-5


def load():
    qps = json.loads(FIXTURE.read_text())
    return [
        (np.array(q["p"]), np.array(q["c"]), np.array(q["g"]), np.array(q["h"]), np.array(q["solution"]))
        for q in qps
    ]


def ours(qps, method="warm_active_set"):
    n, m = qps[0][0].shape[0], qps[0][2].shape[0]
    solver = limb_mpc.QpSolver(n, m, method=method)
    out = []
    for p, c, g, h, _ in qps:
        t = time.perf_counter()
        x, status, _ = solver.solve(p, c, g, h)
        out.append((time.perf_counter() - t, x, status == "Solved"))
    return out


def cvxpy_paper_style(qps):
    """A new cvxpy problem every tick, as the paper's Python code built an
    OpenOpt problem every tick; cvxpy's default solver."""
    import cvxpy as cp

    out = []
    for p, c, g, h, _ in qps:
        t = time.perf_counter()
        u = cp.Variable(len(c))
        prob = cp.Problem(cp.Minimize(0.5 * cp.quad_form(u, cp.psd_wrap(p)) + c @ u), [g @ u <= h])
        prob.solve()
        out.append((time.perf_counter() - t, np.asarray(u.value), prob.status == "optimal"))
    return out


def clarabel_python(qps):
    import clarabel
    from scipy import sparse

    settings = clarabel.DefaultSettings()
    settings.verbose = False
    out = []
    for p, c, g, h, _ in qps:
        t = time.perf_counter()
        solver = clarabel.DefaultSolver(
            sparse.csc_matrix(np.triu(p)), c, sparse.csc_matrix(g), h, [clarabel.NonnegativeConeT(len(h))], settings
        )
        sol = solver.solve()
        out.append((time.perf_counter() - t, np.asarray(sol.x), str(sol.status) == "Solved"))
    return out


def qpsolvers_with(name, **kw):
    def run(qps):
        from qpsolvers import solve_qp

        out = []
        for p, c, g, h, _ in qps:
            t = time.perf_counter()
            x = solve_qp(p, c, g, h, solver=name, **kw)
            out.append((time.perf_counter() - t, x, x is not None))
        return out

    return run


def main():
    warnings.filterwarnings("ignore", module="qpsolvers")
    qps = load()
    peers = [
        ("limb_mpc.QpSolver (ours: warm-started active set, Clarabel behind it; the controller's default)", ours),
        ("limb_mpc.QpSolver (ours, Clarabel alone, updated in place)", lambda q: ours(q, "clarabel")),
        ("cvxpy, new problem per tick, default solver", cvxpy_paper_style),
        ("clarabel (Python), new solver per tick", clarabel_python),
        ("qpsolvers + OSQP (eps 1e-9)", qpsolvers_with("osqp", eps_abs=1e-9, eps_rel=1e-9, max_iter=100000)),
        ("qpsolvers + DAQP", qpsolvers_with("daqp")),
    ]
    results = {}
    failed = False
    for name, run in peers:
        run(qps[:5])  # warm up imports and caches
        res = run(qps)
        times = sorted(t for t, _, _ in res)
        errs = [
            np.max(np.abs(x - ref)) if ok and x is not None else np.inf for (_, x, ok), (*_, ref) in zip(res, qps)
        ]
        worst = max(errs)
        results[name] = (statistics.median(times) * 1e6, times[int(0.99 * (len(times) - 1))] * 1e6, worst)
        if worst > TOL:
            failed = True
    base = results[peers[0][0]][0]
    print(f"{len(qps)} QPs from {FIXTURE.name}; {platform.processor() or platform.machine()}, Python {platform.python_version()}")
    print(f"| solver | median (us) | p99 (us) | median / ours | max abs diff from ours (m) |")
    print(f"| --- | --- | --- | --- | --- |")
    for name, (med, p99, worst) in results.items():
        flag = "" if worst <= TOL else " **DISAGREES**"
        print(f"| {name} | {med:.1f} | {p99:.1f} | {med / base:.2f} | {worst:.1e}{flag} |")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
