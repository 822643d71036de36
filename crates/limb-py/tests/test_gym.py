"""The Gymnasium environment and the MPC policy (limb_mpc.gym)."""

import warnings

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

import limb_mpc  # noqa: E402
import limb_mpc.gym as lg  # noqa: E402
from gymnasium.utils.env_checker import check_env  # noqa: E402

GOAL_1 = [0.628, 0.385]


def run_episode(env, policy, seed=None, options=None, max_steps=200):
    obs, info = env.reset(seed=seed, options=options)
    trace = [obs]
    for _ in range(max_steps):
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        trace.append(obs)
        if terminated or truncated:
            break
    return np.array(trace), reward, terminated, truncated, info


def test_check_env_passes():
    env = gymnasium.make(lg.ENV_ID, render_mode="rgb_array")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # every warning of the checker is a failure
        check_env(env.unwrapped)
    env.close()


def test_spaces_and_registration():
    env = gymnasium.make(lg.ENV_ID)
    # Actions in units of the step limit (Section IV-A: 0.01 m).
    assert env.action_space.dtype == np.float32 and env.action_space.shape == (4,)
    assert np.all(env.action_space.high == 1.0) and np.all(env.action_space.low == -1.0)
    assert env.unwrapped.step_limit_m == 0.01
    assert env.observation_space.dtype == np.float32 and env.observation_space.shape == (16,)
    # The horizon and the threshold are visible to tools.
    assert env.spec.max_episode_steps == 450 and env.spec.reward_threshold == 0.0
    obs, info = env.reset(options={"goal": GOAL_1})
    assert env.observation_space.contains(obs)
    raw = env.unwrapped.raw_observation(obs)
    assert np.allclose(raw[2:4], GOAL_1)
    # Normalised: angles by pi, positions by 1 m, forces by f_discomfort.
    np.testing.assert_allclose(obs[2:4], np.array(GOAL_1) / np.pi, rtol=1e-6)
    assert np.all(np.abs(obs) < 2.0), obs
    # The leg was placed at the start pose [0.2, -0.1] within the follower's threshold.
    assert np.all(np.abs(raw[0:2] - [0.2, -0.1]) < 0.05)
    # Unnormalised on request: SI units.
    si, _ = lg.LegLiftEnv(normalize_obs=False).reset(options={"goal": GOAL_1})
    np.testing.assert_allclose(si, raw, rtol=1e-6)
    assert set(info["safety"]) >= {"friction_margin_n", "normal_margin_n", "slip_m"}


def test_same_seed_same_episode_and_seeds_differ():
    env = lg.LegLiftEnv(randomize=True)
    rng = np.random.default_rng(1)
    actions = rng.uniform(-1.0, 1.0, size=(6, 4)).astype(np.float32)

    def episode(seed):
        obs, info = env.reset(seed=seed)
        out = [obs]
        for a in actions:
            obs, r, term, trunc, _ = env.step(a)
            out.append(np.append(obs, r))
            if term or trunc:
                break
        return info["config"], out

    c1, e1 = episode(7)
    c2, e2 = episode(7)
    c3, _ = episode(8)
    assert c1 == c2
    assert len(e1) == len(e2) and all(np.array_equal(a, b) for a, b in zip(e1, e2))
    assert c1["goal_rad"] != c3["goal_rad"]
    # Randomised goals stay in the goal study's range, the knee not hyperextended.
    for seed in range(5):
        _, info = env.reset(seed=seed)
        qt, qs = info["config"]["goal_rad"]
        assert lg.GOAL_RANGE["thigh_rad"][0] <= qt <= lg.GOAL_RANGE["thigh_rad"][1]
        assert qs - qt <= -0.01
        assert 0.85 <= info["config"]["model_mass_factor"] <= 1.15


def test_mpc_policy_reaches_goal_1():
    env = gymnasium.make(lg.ENV_ID)
    policy = lg.MpcPolicy(env)
    trace, _, terminated, truncated, info = run_episode(env, policy, options={"goal": GOAL_1})
    assert terminated and not truncated
    assert info["goal_reached"] and info["violation"] is None
    assert np.all(np.abs(env.unwrapped.raw_observation(trace[-1])[0:2] - GOAL_1) <= 0.01 + 1e-6)
    # The paper's budget (Section IV-E): 1.5 x the time at 0.01 rad per tick.
    budget_ticks = 1.5 * max(abs(GOAL_1[0] - 0.2), abs(GOAL_1[1] + 0.1)) / 0.01
    assert len(trace) - 1 < budget_ticks
    # Every commanded step within the step limits.
    assert np.all(np.abs(info["applied_action_m"]) <= 0.01 + 1e-12)
    assert min(info["safety"]["normal_margin_n"]) > 0.0


def test_policy_with_model_error_and_stiffness_options():
    env = lg.LegLiftEnv()
    policy = lg.MpcPolicy(env)
    opts = {"goal": [0.471, -0.443], "stiffness": "high", "model_mass_factor": 1.15}
    _, _, terminated, _, info = run_episode(env, policy, options=opts)
    assert env.trial_config["stiffness_n_per_m"] == 2000.0
    assert env.trial_config["model_mass_factor"] == 1.15
    assert terminated and info["goal_reached"], info


def test_actions_are_clipped_and_bad_actions_rejected():
    env = lg.LegLiftEnv()
    env.reset()
    _, _, _, _, info = env.step(np.array([5.0, -1.0, 0.5, 0.0], dtype=np.float32))
    assert np.allclose(info["applied_action_m"], [0.01, -0.01, 0.005, 0.0], atol=1e-9)
    with pytest.raises(limb_mpc.ConfigError, match="NaN"):
        env.step(np.array([np.nan, 0, 0, 0]))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3))
    # Complex, text and object actions are refused, as every other input.
    for bad in (np.zeros(4, dtype=complex), np.array(["a"] * 4), np.array([None] * 4, dtype=object)):
        with pytest.raises(TypeError):
            env.step(bad)


def test_bad_options_and_config_are_errors():
    env = lg.LegLiftEnv()
    with pytest.raises(ValueError, match="unknown reset options"):
        env.reset(options={"goall": GOAL_1})
    with pytest.raises(ValueError, match="stiffness"):
        env.reset(options={"stiffness": "soft"})
    with pytest.raises(ValueError):
        env.reset(options={"stiffness": -5.0})
    with pytest.raises(limb_mpc.ConfigError):
        lg.LegLiftEnv(config={"no_such_key": 1})
    with pytest.raises(ValueError):
        lg.LegLiftEnv(render_mode="human")
    with pytest.raises(gymnasium.error.ResetNeeded):
        lg.LegLiftEnv().step(np.zeros(4))


def test_safety_violation_terminates():
    # Lower both effectors at the step limit: the shank sinks faster than
    # the thigh until the knee reaches its straight limit, and the episode
    # ends with that event named.
    env = lg.LegLiftEnv()
    env.reset()
    for _ in range(50):
        _, _, terminated, truncated, info = env.step(np.array([0, -1, 0, -1], dtype=np.float32))
        if terminated or truncated:
            break
    assert terminated and not info["goal_reached"]
    v = info["violation"]
    assert v["kind"] == "joint_limit" and v["limit"] == "knee" and v["upper"] is True, v
    assert info["events"][0]["kind"] == "joint_limit" and "t_s" in info["events"][0], info["events"]
    with pytest.raises(limb_mpc.SimulationError, match="reset"):
        env.step(np.zeros(4, dtype=np.float32))


def test_render_rgb_array():
    env = lg.LegLiftEnv(render_mode="rgb_array", width=320, height=240)
    env.reset(options={"goal": GOAL_1})
    img = env.render()
    assert img.shape == (240, 320, 3) and img.dtype == np.uint8
    colours = {tuple(c) for c in img.reshape(-1, 3)}
    # Leg, effectors, equilibrium markers, goal line, platform and background all drawn.
    for c in [(222, 170, 135), (40, 90, 200), (220, 40, 40), (30, 160, 60), (150, 150, 150), (250, 250, 250)]:
        assert c in colours, c
    # The picture follows the state: lifting the leg changes it.
    policy = lg.MpcPolicy(env)
    obs = env.unwrapped._observe(env.unwrapped._core.observation())
    for _ in range(10):
        obs, *_ = env.step(policy(obs))
    assert not np.array_equal(img, env.render())
    with pytest.warns(UserWarning, match="render_mode"):
        assert lg.LegLiftEnv().render() is None  # no render mode: a warning, no image


def test_presets_and_the_observation_layout_come_from_the_extension():
    from limb_mpc import _core, gym as lgym

    # Section V-B's settings, as the Rust trial has them.
    assert lgym.STIFFNESS == _core.stiffness_presets() and lgym.STIFFNESS["medium"] == (1000.0, 600.0)
    for name, (k, d) in lgym.STIFFNESS.items():
        cfg = limb_mpc.trial_config({"stiffness_n_per_m": k, "damping_ns_per_m": d})
        assert cfg["stiffness_n_per_m"] == k, name
    layout = _core.observation_layout()
    assert list(layout) == ["q_rad", "goal_rad", "contact_m", "x_eq_m", "force_n"]
    env = lgym.LegLiftEnv()
    obs, _ = env.reset(seed=0)
    assert obs.shape == (sum(e - s for s, e, _ in layout.values()),)
    np.testing.assert_allclose(env.raw_observation(obs)[lgym.OBS["goal_rad"]], [0.628, 0.385], rtol=1e-6)


def episode_return(env, policy, options, max_steps=500):
    obs, _ = env.reset(seed=0, options=options)
    total = 0.0
    for _ in range(max_steps):
        obs, r, term, trunc, info = env.step(policy(obs))
        total += r
        if term or trunc:
            return total, info
    return total, info


def test_the_reward_pays_for_the_task_not_for_ending_early():
    # MpcPolicy reaching Goal 1 against ending the episode by each of the
    # checks a policy can trip quickly: the knee's limit (both effectors
    # down), slip or contact loss (the effectors pulled apart), a force
    # above its limit (both pushed up hard, then held).
    env = lg.LegLiftEnv()
    mpc, info = episode_return(env, lg.MpcPolicy(env), {"goal": GOAL_1})
    assert info["goal_reached"] and mpc > lg.REWARD_THRESHOLD, mpc
    tripped = set()
    for action in ([0, -1, 0, -1], [-1, 0, 1, 0], [1, 0, -1, 0], [0, 1, 0, 1], [0, 0, 0, -1]):
        a = np.array(action, dtype=np.float32)
        ret, info = episode_return(env, lambda _obs: a, {"goal": GOAL_1})
        if info["violation"] is not None:
            tripped.add(info["violation"]["kind"])
            assert ret < mpc, (action, info["violation"], ret, mpc)
            # A stop is worse than holding still until the time-out from the same state.
            assert info["terms"]["stop_penalty"] > 0.0
    assert tripped, "no action tripped a check"
    zero, info = episode_return(env, lambda _obs: np.zeros(4, dtype=np.float32), {"goal": GOAL_1})
    assert zero < mpc


def test_deepcopy_and_pickle_mid_episode_continue_bit_for_bit():
    import copy
    import pickle

    env = lg.LegLiftEnv(randomize=True)
    env.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(4):
        env.step(rng.uniform(-1, 1, 4).astype(np.float32))
    twins = [copy.deepcopy(env), pickle.loads(pickle.dumps(env))]
    actions = rng.uniform(-1, 1, (5, 4)).astype(np.float32)
    ref = [env.step(a)[:4] for a in actions]
    for twin in twins:
        got = [twin.step(a)[:4] for a in actions]
        for (o1, r1, t1, u1), (o2, r2, t2, u2) in zip(ref, got):
            assert np.array_equal(o1, o2) and r1 == r2 and t1 == t2 and u1 == u2
    # Before any reset too.
    fresh = pickle.loads(pickle.dumps(lg.LegLiftEnv()))
    fresh.reset(seed=1)


def test_the_native_vector_env_matches_single_envs_bit_for_bit():
    n = 3
    venv = lg.LegLiftVectorEnv(n, randomize=True)
    singles = [lg.LegLiftEnv(randomize=True) for _ in range(n)]
    obs, _ = venv.reset(seed=10)
    assert venv.observation_space.shape == (n, 16) and venv.action_space.shape == (n, 4)
    ref = np.stack([e.reset(seed=10 + i)[0] for i, e in enumerate(singles)])
    assert np.array_equal(obs, ref)
    rng = np.random.default_rng(5)
    done = np.zeros(n, dtype=bool)
    for _ in range(8):
        a = rng.uniform(-1, 1, (n, 4)).astype(np.float32)
        obs, rew, term, trunc, _ = venv.step(a)
        for i, e in enumerate(singles):
            if done[i]:
                continue
            o, r, t, u, _ = e.step(a[i])
            assert np.array_equal(obs[i], o) and rew[i] == r and term[i] == t and trunc[i] == u
            done[i] = t or u
    with pytest.raises(TypeError):
        venv.step(np.zeros((n, 4), dtype=complex))
    with pytest.raises(ValueError, match="shape"):
        venv.step(np.zeros((n, 3)))


def test_mpc_policy_drives_the_vector_env_with_autoreset():
    venv = lg.LegLiftVectorEnv(2)
    policy = lg.MpcPolicy(venv)
    obs, _ = venv.reset(seed=0, options={"goal": GOAL_1})
    reached = np.zeros(2, dtype=bool)
    for _ in range(120):
        obs, _, term, trunc, info = venv.step(policy(obs))
        reached |= info["goal_reached"]
        if reached.all():
            break
    assert reached.all()
    # The next step resets the finished sub-environments (NEXT_STEP).
    episodes = venv.episodes.copy()
    obs, rew, term, trunc, _ = venv.step(policy(obs))
    assert np.all(venv.episodes >= episodes) and venv.episodes.max() > episodes.min()


def test_gymnasium_checks_the_vector_env_and_make_vec_uses_it():
    venv = gymnasium.make_vec(lg.ENV_ID, num_envs=2, vectorization_mode="vector_entry_point")
    assert isinstance(venv.unwrapped, lg.LegLiftVectorEnv)
    assert venv.unwrapped.max_episode_steps == lg.MAX_EPISODE_STEPS
    obs, _ = venv.reset(seed=0)
    assert venv.observation_space.contains(obs)
    venv.close()
    # A shorter horizon truncates every sub-environment at it.
    short = lg.LegLiftVectorEnv(2, max_episode_steps=3)
    short.reset(seed=0)
    flags = [short.step(np.zeros((2, 4), dtype=np.float32))[3] for _ in range(3)]
    assert not flags[0].any() and not flags[1].any() and flags[2].all()


def test_stable_baselines3s_checker_passes_without_warnings():
    sb3 = pytest.importorskip("stable_baselines3.common.env_checker")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3.check_env(lg.LegLiftEnv(), warn=True)
