"""limb_mpc.Limb / limb(): a limb description from a preset, a file or a
dict, and what is derived from it."""

import json

import numpy as np
import pytest

import limb_mpc
import limb_mpc._core
from limb_mpc import ConfigError


def test_presets_are_the_models_own():
    arm = limb_mpc.Limb("arm")
    assert arm.name == "arm"
    assert arm.model.params == limb_mpc.arm().params
    assert arm.joint_limits == limb_mpc.arm_joint_limits()
    leg = limb_mpc.limb("leg")
    assert leg.model.params == limb_mpc.leg().params
    assert [j["name"] for j in leg.joint_limits] == ["hip", "knee"]


def test_a_file_gives_the_same_limb_and_its_controller_runs(tmp_path):
    d = limb_mpc.Limb("arm").to_dict()
    d["name"] = "my arm"
    d["links"][1]["mass_kg"] *= 1.1
    path = tmp_path / "arm.json"
    path.write_text(json.dumps(d))
    arm = limb_mpc.limb(str(path))
    assert arm.name == "my arm" and arm.to_dict() == d
    toml_path = tmp_path / "arm.toml"
    toml_path.write_text(
        'name = "toml arm"\n'
        + "".join(
            f"[[links]]\nname = \"{l['name']}\"\nlength_m = {l['length_m']}\nmass_kg = {l['mass_kg']}\n"
            f"com_m = {l['com_m']}\nradius_m = {l['radius_m']}\n"
            for l in d["links"]
        )
        + "".join(f"[[joints]]\nname = \"{j['name']}\"\nrange_rad = {j['range_rad']}\n" for j in d["joints"])
        + "".join(f"[[contacts]]\nlink = {c['link']}\ndistance_m = {c['distance_m']}\n" for c in d["contacts"])
    )
    assert limb_mpc.limb(str(toml_path)).model.params == arm.model.params
    # The derived model and joint limits make a controller that steps.
    params = limb_mpc.MpcParams.from_dict({"joint_limits": arm.joint_limits})
    c = limb_mpc.Controller(arm.model, params=params)
    q = np.array([0.3, 0.8])
    x = arm.model.contact_positions(q)
    f = arm.model.support(q, 1000.0)["forces_n"]
    r = c.step(q, x, f, x + f / 1000.0, np.array([0.01, 0.01]))
    # Eq. 11 bounds each axis of each effector's step.
    assert r.status == "solved" and np.all(np.abs(r.dx_eq) <= params.to_dict()["step_limit_m"] + 1e-12)
    # The prediction is Eq. 17's linear model of the step sent, and that
    # step tracks the request: the tracking weight (alpha = 5e8) outweighs
    # the force terms, so each joint comes within a tenth of its 0.01 rad.
    dq_dxeq, _ = arm.model.linearize(q, 1000.0)
    np.testing.assert_allclose(r.predicted_q - q, dq_dxeq @ r.dx_eq, atol=1e-12)
    assert np.all(np.abs(r.predicted_q - q - 0.01) < 0.001), r.predicted_q - q


def test_bad_input_names_the_field_or_is_a_type_error(tmp_path):
    d = limb_mpc.Limb("leg").to_dict()
    d["links"][1]["mass_kg"] = -1.0
    with pytest.raises(ConfigError, match=r"links\[1\]\.mass_kg"):
        limb_mpc.limb(d)
    d = limb_mpc.Limb("leg").to_dict()
    d["links"][0]["colour"] = "red"
    with pytest.raises(ConfigError, match="colour"):
        limb_mpc.limb(d)
    d = limb_mpc.Limb("leg").to_dict()
    d["joints"] = d["joints"][:1]
    with pytest.raises(ConfigError, match="joints"):
        limb_mpc.limb(d)
    with pytest.raises(TypeError):
        limb_mpc.limb(3)
    with pytest.raises(ConfigError, match="source"):
        limb_mpc.limb("hand")
    with pytest.raises(ConfigError):
        limb_mpc.limb(str(tmp_path / "missing.toml"))


URDF = """<?xml version="1.0"?>
<robot name="two_link">
  <link name="base"/>
  <link name="a"><inertial><origin xyz="0.15 0 0"/><mass value="2.0"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="b"><inertial><origin xyz="0.1 0 0"/><mass value="1.0"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="tip"/>
  <joint name="j0" type="revolute"><parent link="base"/><child link="a"/><origin xyz="0 0 0"/>
    <axis xyz="0 -1 0"/><limit lower="0" upper="2" effort="1" velocity="1"/></joint>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0.3 0 0"/>
    <axis xyz="0 -1 0"/><limit lower="0" upper="2.5" effort="1" velocity="1"/></joint>
  <joint name="end" type="fixed"><parent link="b"/><child link="tip"/><origin xyz="0.25 0 0"/></joint>
</robot>"""


def test_a_limb_from_urdf(tmp_path):
    path = tmp_path / "two_link.urdf"
    path.write_text(URDF)
    pads = [{"link": 0, "distance_m": 0.2}, {"link": 1, "distance_m": 0.1}]
    limb = limb_mpc.Limb.from_urdf(str(path), "base", "tip", pads, radius_m=0.04)
    p = limb.model.params
    assert [l["length_m"] for l in p["links"]] == pytest.approx([0.3, 0.25])
    assert [l["mass_kg"] for l in p["links"]] == [2.0, 1.0]
    assert [j["name"] for j in limb.joint_limits] == ["j0", "j1"]
    with pytest.raises(ConfigError, match="j1"):
        bad = tmp_path / "bad.urdf"
        bad.write_text(URDF.replace('<joint name="j1" type="revolute">', '<joint name="j1" type="prismatic">'))
        limb_mpc.Limb.from_urdf(str(bad), "base", "tip", pads)


def test_the_arm_is_lifted_in_the_world_from_python():
    # run_trial(limb="arm"): the arm preset's world, poses and limits.
    r = limb_mpc.run_trial(limb="arm")
    assert r.success, r.summary["failure"]
    assert r.q.shape[1] == 2 and r.normal_force_n.shape[1] == 2
    assert r.summary["goal"] == limb_mpc.trial_config(limb="arm")["goal_rad"]
    # The arm's trial holds its description in its world.
    assert limb_mpc.trial_config(limb="arm")["world"]["limb"]["name"] == "arm"
    assert "limb" not in limb_mpc.trial_config()["world"], "the leg's world is the ragdoll's"


def test_simulation_and_env_follow_the_limbs_links_and_effectors():
    three = {
        "name": "three",
        "links": [
            {"name": n, "length_m": 0.35, "mass_kg": m, "com_m": 0.15, "radius_m": [0.05, 0.04]}
            for n, m in [("a", 5.0), ("b", 3.0), ("c", 1.5)]
        ],
        "joints": [{"name": "j", "range_rad": r} for r in ([-0.5, 1.5], [-1.0, 1.0], [-1.0, 1.0])],
        "contacts": [{"link": k, "distance_m": 0.18} for k in range(3)],
    }
    sim = limb_mpc.Simulation(limb=three)
    assert (sim.num_links, sim.num_effectors) == (3, 3)
    s = sim.state()
    assert s["q"].shape == (3,) and s["contact_m"].shape == (6,) and s["effector_pose"].shape == (3, 3)
    sim.set_equilibrium(s["x_eq"] + np.tile([0.0, 0.002], 3))
    sim.step(10)
    with pytest.raises(limb_mpc.ConfigError, match="x_eq"):
        sim.set_equilibrium([0.0, 0.0, 0.0, 0.0])
    env = limb_mpc.LiftEnv({"settle_s": 0.5}, limb=three)
    assert (env.num_links, env.num_effectors) == (3, 3)
    assert env.observation().shape == (2 * 3 + 6 * 3,)
    layout = limb_mpc._core.observation_layout(3, 3)
    assert layout["force_n"] == (18, 24, 1e4)
    out = env.step(np.zeros(6))
    assert out["applied_action_m"].shape == (6,)
    with pytest.raises(limb_mpc.ConfigError, match="action"):
        env.step(np.zeros(4))
    assert env.model.num_links == 3


def test_the_gym_env_takes_a_limb():
    gym = pytest.importorskip("limb_mpc.gym")
    env = gym.LegLiftEnv(limb="arm", config={"settle_s": 0.5})
    assert env.action_space.shape == (4,) and env.observation_space.shape == (16,)
    policy = gym.MpcPolicy(env)
    obs, _ = env.reset(seed=1)
    for _ in range(6):
        obs, _, terminated, truncated, info = env.step(policy(obs))
        assert not terminated or info["goal_reached"], info["violation"]
        if terminated or truncated:
            break
    assert env.raw_observation(obs)[env.obs_fields["q_rad"]][0] > 0.15, "the arm's shoulder rose"


def test_mpc_params_fitted_to_a_limb():
    # What TrialConfig::for_limb does, for a robot without the simulator:
    # the limb's joint limits, one beta per pad and its pads' smallest force.
    arm = limb_mpc.limb("arm")
    d = limb_mpc.MpcParams.recommended().for_limb(arm).to_dict()
    assert d["f_break_n"] == arm.to_dict()["min_normal_force_n"] < limb_mpc.MpcParams().to_dict()["f_break_n"]
    assert [j["name"] for j in d["joint_limits"]] == ["shoulder", "elbow"]
    assert d == limb_mpc.MpcParams.recommended().for_limb("arm").to_dict()
    leg = limb_mpc.MpcParams().for_limb("leg").to_dict()
    assert leg["f_break_n"] == limb_mpc.MpcParams().to_dict()["f_break_n"]
    with pytest.raises(TypeError):
        limb_mpc.MpcParams().for_limb(3)
