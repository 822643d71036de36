"""Property-based fuzzing of the public API: random shapes,
dtypes and values thrown at every public function and class; only
LimbError, TypeError and ValueError may come out. Run in its own
interpreter by test_fuzz.py, so that an abort (a Rust panic that escaped,
an allocation failure) is seen as the process dying rather than killing the
test run. Prints "ok N" when every target held."""

import sys

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import limb_mpc
from limb_mpc import LimbError

ALLOWED = (LimbError, TypeError, ValueError)

DTYPES = [np.float64, np.float32, np.int64, np.int8, np.uint8, np.bool_, np.complex128]


def arrays():
    return st.sampled_from(DTYPES).flatmap(
        lambda dt: hnp.arrays(dt, hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=5))
    )


scalars = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(-10, 10),
    st.integers(-(2**70), 2**70),
    st.integers(-3, 20),
    st.complex_numbers(max_magnitude=10),
    st.booleans(),
    st.none(),
    st.text(max_size=4),
)

vectors = st.one_of(
    arrays(),
    st.lists(st.floats(-3, 3), min_size=0, max_size=6),
    st.lists(scalars, max_size=5),
    st.tuples(st.floats(-1, 1), st.floats(-1, 1)),
    scalars,
)

CONFIG_KEYS = [
    "goal_rad", "start_rad", "stiffness_n_per_m", "damping_ns_per_m", "model_mass_factor",
    "model_length_factor", "hold_s", "settle_s", "control_rate_hz", "timeout_s",
    "contact_distances_m", "mpc", "follower", "world", "safety", "faults", "alpha", "beta",
    "mu", "step_limit_m", "q_step_rad", "ragdoll", "colour",
]

values = st.recursive(
    st.one_of(scalars, vectors),
    lambda inner: st.dictionaries(st.sampled_from(CONFIG_KEYS), inner, max_size=3),
    max_leaves=6,
)
configs = st.one_of(st.none(), st.dictionaries(st.sampled_from(CONFIG_KEYS), values, max_size=4), scalars)

MODEL = limb_mpc.leg()
Q0 = np.array([0.2, -0.1])
SUPPORT = MODEL.support(Q0)
X = MODEL.contact_positions(Q0)


def call(f, *a, **kw):
    try:
        f(*a, **kw)
    except ALLOWED:
        pass


SETTINGS = settings(
    max_examples=int(sys.argv[1]) if len(sys.argv) > 1 else 150,
    deadline=None,
    suppress_health_check=list(HealthCheck),
    database=None,
    derandomize=True,
)


@SETTINGS
@given(vectors, scalars, st.booleans(), vectors)
def model_methods(q, k, exact, forces):
    for name in ["contact_positions", "jacobian", "gravity"]:
        call(getattr(MODEL, name), q)
    call(MODEL.linearize, q, k, exact, forces)
    call(MODEL.equilibrium, forces, q, k)
    call(MODEL.support, q, k)
    call(MODEL.stability, q, k, forces)


@SETTINGS
@given(configs)
def leg_and_params(d):
    call(limb_mpc.leg, d)
    call(limb_mpc.MpcParams.from_dict, d)
    if isinstance(d, dict):
        call(lambda: limb_mpc.MpcParams(**d))


@SETTINGS
@given(configs, scalars, scalars, vectors, vectors, vectors, vectors, vectors)
def controller(params, k, max_iter, q, x, f, x_eq, dq):
    try:
        p = limb_mpc.MpcParams.from_dict(params) if isinstance(params, dict) else None
    except ALLOWED:
        p = None
    call(limb_mpc.Controller, MODEL, p, k, max_iter)
    ctl = limb_mpc.Controller(MODEL, p)
    call(ctl.step, q, x, f, x_eq, dq)
    call(ctl.step, Q0, X, SUPPORT["forces_n"], SUPPORT["x_eq"], dq)


@SETTINGS
@given(vectors, vectors, configs, vectors)
def follower(a, b, params, q):
    call(limb_mpc.WaypointFollower, a, b, params)
    try:
        w = limb_mpc.WaypointFollower(Q0, b)
    except ALLOWED:
        return
    call(w.update, q)


@SETTINGS
@given(scalars, scalars, scalars, st.sampled_from(["clarabel", "warm_active_set", "x"]), vectors, vectors, vectors, vectors)
def qp_solver(n, m, it, method, p, c, g, h):
    call(limb_mpc.QpSolver, n, m, it, method)
    s = limb_mpc.QpSolver(2, 3, method="warm_active_set" if method == "x" else method)
    call(s.solve, p, c, g, h)
    call(s.solve, np.eye(2), c, np.ones((3, 2)), h)


@SETTINGS
@given(vectors, vectors, scalars, configs, configs, scalars, vectors, vectors, vectors, vectors, vectors)
def supervisor(q_start, goal, hold, safety, follower_p, t, q, x, f, x_eq, slip):
    call(limb_mpc.Supervisor, MODEL, q_start, goal, hold, None, 1000.0, safety, follower_p)
    sup = limb_mpc.Supervisor(MODEL, Q0, [0.4, 0.0])
    call(sup.tick, t, q, x, f, x_eq, slip)
    call(sup.tick, 0.0, Q0, X, SUPPORT["forces_n"], SUPPORT["x_eq"], slip)


@settings(SETTINGS, max_examples=max(10, SETTINGS.max_examples // 5))
@given(configs, vectors, vectors, scalars, vectors)
def simulation(cfg, q0, d, n, x_eq):
    call(limb_mpc.Simulation, cfg, q0, d)
    sim = limb_mpc.Simulation()
    if isinstance(n, int) and not isinstance(n, bool) and n > 2000:
        n = 2000
    call(sim.step, n)
    call(sim.set_equilibrium, x_eq)


@settings(SETTINGS, max_examples=max(10, SETTINGS.max_examples // 5))
@given(configs, vectors, scalars, scalars)
def trials_and_env(cfg, action, w, h):
    call(limb_mpc.trial_config, cfg)
    call(limb_mpc.study_trials, cfg)
    if isinstance(cfg, dict):
        # A valid random config runs a whole trial: keep it short.
        short = dict(cfg, hold_s=0.0, timeout_s=5.0, settle_s=0.5)
        call(limb_mpc.run_trial, short)
        call(limb_mpc.LiftEnv, short)
    env = limb_mpc.LiftEnv()
    call(env.step, action)
    if isinstance(w, int) and isinstance(h, int) and 0 <= w <= 300 and 0 <= h <= 300:
        call(env.render, w, h)


LIMB_KEYS = ["length_m", "mass_kg", "com_m", "com_across_m", "radius_m", "range_rad", "link", "distance_m", "name"]


@SETTINGS
@given(
    st.sampled_from(["links", "joints", "contacts"]),
    st.integers(0, 3),
    st.sampled_from(LIMB_KEYS),
    st.one_of(scalars, vectors),
    vectors,
    st.text(max_size=60),
)
def limb_descriptions(part, index, key, value, q, urdf_text):
    d = limb_mpc.Limb("leg").to_dict()
    items = d[part]
    if index < len(items):
        items[index][key] = value.tolist() if isinstance(value, np.ndarray) else value
    else:
        items.append({key: value.tolist() if isinstance(value, np.ndarray) else value})
    try:
        limb = limb_mpc.limb(d)
    except ALLOWED:
        limb = None
    if limb is not None:
        call(limb.model.contact_positions, q)
        call(limb.model.gravity, q)
        call(lambda: limb_mpc.Controller(limb.model, params=limb_mpc.MpcParams.from_dict({"joint_limits": limb.joint_limits})))
    import os
    import tempfile

    with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as f:
        f.write("<robot name='r'><link name='base'/>" + urdf_text)
    try:
        call(limb_mpc.Limb.from_urdf, f.name, "base", "tip", [{"link": 0, "distance_m": 0.1}])
    finally:
        os.unlink(f.name)


TARGETS = [
    model_methods,
    leg_and_params,
    controller,
    follower,
    qp_solver,
    supervisor,
    simulation,
    trials_and_env,
    limb_descriptions,
]

if __name__ == "__main__":
    for t in TARGETS:
        t()
        print("held:", t.__name__, flush=True)
    print("ok", len(TARGETS))
