"""One trial protocol over any world: the MuJoCo world (a second engine,
with its own ragdoll and contact model) runs the paper's Goals 1 and 2 with
no safety event and answers the heel obstacle within 1 s; a world written
in Python gets the same protocol, its own errors back, and refusals for
faults it cannot apply."""

import json
import pathlib

import numpy as np
import pytest

import limb_mpc
from limb_mpc import ConfigError

mujoco_world = pytest.importorskip("limb_mpc.mujoco_world")

STUDIES = pathlib.Path(__file__).resolve().parents[3] / "examples" / "studies"


@pytest.mark.parametrize("goal", [[0.628, 0.385], [0.471, -0.443]], ids=["goal1", "goal2"])
def test_goals_1_and_2_complete_in_mujoco_with_no_safety_event(goal):
    result = mujoco_world.run_trial({"goal_rad": goal})
    s = result.summary
    assert s["status"] == "completed", s["status"]
    assert s["events"] == [], s["events"]
    assert s["success"], s["failure"]
    # Harm criteria of the fault study, at the physics rate.
    assert max(s["peak_normal_force_n"]) < 150.0 + 5.0
    assert s["max_slip_cm"] < 1.5
    assert s["both_contacts_lost_s"] is None


def test_the_heel_obstacle_in_mujoco_is_answered_within_1_s():
    result = mujoco_world.run_trial(str(STUDIES / "heel_obstacle.toml"))
    s = result.summary
    onset = s["fault_onset_s"]
    assert onset is not None, "the block never bore the leg"
    answers = [e for e in s["events"] if e["response"] != "none"]
    assert answers, s["status"]
    assert answers[0]["t_s"] - onset <= 1.0, (onset, answers[0])
    assert max(s["peak_normal_force_n"]) < 150.0 + 5.0


def test_the_mujoco_world_follows_its_commands():
    cfg = limb_mpc.trial_config()
    world = mujoco_world.MujocoWorld(cfg)
    s0 = world.sense()
    assert s0["q"] == pytest.approx(cfg["start_rad"], abs=1e-9)
    assert world.pad_links == [0, 1]
    # Equilibria 2 cm above the faces: the springs push the pads (and the
    # leg) up, and the pads press on the leg.
    x_eq = s0["contact_m"] + np.array([0.0, 0.02, 0.0, 0.02])
    world.set_equilibrium(x_eq)
    interval = world.advance(0.5)
    s1 = world.sense()
    assert s1["t_s"] == pytest.approx(0.5, abs=1e-9)
    assert all(p >= lo for p, lo in zip(interval["peak_normal_force_n"], interval["min_normal_force_n"]))
    assert all(f > 5.0 for f in interval["peak_normal_force_n"])
    # The legs' weight rests on the pads: the sum of the forces' vertical
    # components is near the leg's weight less what the hip carries.
    fz = s1["force_n"][1] + s1["force_n"][3]
    assert 20.0 < fz < 17.25 * 9.81
    with pytest.raises(ConfigError):
        world.set_equilibrium([0.0, np.nan, 0.0, 0.0])


class _Failing:
    """A world whose sensor read fails, as a robot's driver can."""

    pad_links = [0, 1]
    link_lengths_m = [0.43, 0.41]

    def sense(self):
        raise TypeError("the driver's sensor read failed")

    def set_equilibrium(self, x_eq):
        pass

    def advance(self, duration_s):
        return None


def test_a_python_worlds_own_error_reaches_its_caller():
    with pytest.raises(TypeError, match="driver's sensor read failed"):
        limb_mpc.run_trial_in(_Failing(), {"goal_rad": [0.3, -0.05]})


class _Short(_Failing):
    """A world that reads one angle of a two-link leg."""

    def sense(self):
        zeros = np.zeros(4)
        return {"t_s": 0.0, "q": np.zeros(1), "contact_m": zeros, "force_n": zeros, "x_eq": zeros}


def test_a_world_of_the_wrong_shape_is_refused_naming_what():
    with pytest.raises(TypeError, match="pad_links"):
        limb_mpc.run_trial_in(1, {"goal_rad": [0.3, -0.05]})
    with pytest.raises(TypeError, match="link_lengths_m"):
        bad = type("Bad", (_Failing,), {"link_lengths_m": "long"})()
        limb_mpc.run_trial_in(bad, {"goal_rad": [0.3, -0.05]})
    with pytest.raises(ConfigError, match="`q` must have length 2"):
        limb_mpc.run_trial_in(_Short(), {"goal_rad": [0.3, -0.05]})
    with pytest.raises(TypeError, match="callable"):
        limb_mpc.evaluate_in({"name": "x", "goals": [[0.3, -0.05]]}, "/nonexistent", 3)


def test_a_world_without_fault_hooks_refuses_a_trial_that_needs_them():
    cfg = limb_mpc.trial_config({"goal_rad": [0.3, -0.05]})
    world = mujoco_world.MujocoWorld(cfg)
    # MujocoWorld has set_loads; a wrapper that hides it cannot apply a push.
    class NoLoads:
        pad_links = world.pad_links
        link_lengths_m = world.link_lengths_m
        sense = world.sense
        set_equilibrium = world.set_equilibrium
        advance = world.advance

    push = {"window": {"start_s": 1.0, "duration_s": 1.0}, "link": 1, "distance_m": 0.35, "force_n": [0.0, 50.0]}
    with pytest.raises(limb_mpc.LimbError, match="set_loads"):
        limb_mpc.run_trial_in(NoLoads(), {"goal_rad": [0.3, -0.05], "faults": {"push": push}})


def test_studies_run_in_mujoco_with_the_records_of_evaluate(tmp_path):
    study = {"name": "mujoco_smoke", "goals": [[0.3, -0.05]], "base": {"hold_s": 0.5}}
    records = limb_mpc.evaluate_in(study, str(tmp_path), mujoco_world.MujocoWorld)
    assert len(records) == 1 and records[0]["summary"]["success"], records
    # The same shape as the Rapier studies' records: read back by the same reader.
    again = limb_mpc.read_records(str(tmp_path / "trials.jsonl"))
    assert [r["id"] for r in again] == [r["id"] for r in records]
    assert json.dumps(again[0]["config"], sort_keys=True) == json.dumps(records[0]["config"], sort_keys=True)
    # Resumable: nothing left to run.
    assert limb_mpc.evaluate_in(study, str(tmp_path), mujoco_world.MujocoWorld) == []
    # Each record names the world it ran in; another world's records run again.
    assert again[0]["world"] == mujoco_world.FINGERPRINT and again[0]["fingerprint"]
    other = limb_mpc.evaluate_in(study, str(tmp_path), mujoco_world.MujocoWorld, world_fingerprint="another")
    assert len(other) == 1 and other[0]["world"] == "another"


def test_the_tuning_runs_limits_are_the_defaults_with_every_check_measuring():
    defaults, measuring = limb_mpc.safety_params(), limb_mpc.measuring_safety_params()
    assert measuring and set(measuring) <= set(defaults)
    assert all(measuring[k] != defaults[k] for k in measuring)
    # Nothing trips: no mismatch or timeout limit, no reachability test.
    assert measuring["max_mismatch_rad"] is None and measuring["reachability"] == "off"
    # They build a supervisor as a study's `safety` would.
    limb_mpc.Supervisor(limb_mpc.leg(), np.array([0.2, -0.1]), np.array([0.3, -0.05]), safety=measuring)


def test_the_supervisor_offers_the_observer_identification_and_limb_limits():
    model = limb_mpc.leg()
    q0, goal = np.array([0.2, -0.1]), np.array([0.3, -0.05])
    arm = limb_mpc.safety_params("arm")
    assert arm["contact_min_normal_n"] == 4.0
    assert limb_mpc.safety_params()["sensor_noise"] == {
        "angle_rad": 0.01,
        "force_n": 1.0,
        "position_m": 0.001,
        "force_bias_n": 1.0,
        "angle_bias_rad": 0.01,
        "sigmas": 5.0,
    }
    sup = limb_mpc.Supervisor(model, q0, goal, angle_filter_gain=0.5, identification=True)
    assert sup.identified_moments_nm is not None and len(sup.identified_moments_nm) == 2
    plain = limb_mpc.Supervisor(model, q0, goal)
    assert plain.identified_moments_nm is None
    with pytest.raises(ConfigError, match="angle_filter_gain"):
        limb_mpc.Supervisor(model, q0, goal, angle_filter_gain=1.5)
    with pytest.raises(ConfigError, match="nonsense"):
        limb_mpc.Supervisor(model, q0, goal, safety={"nonsense": 1})
