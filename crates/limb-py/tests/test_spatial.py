"""The 3D trial from Python: `run_trial(limb="leg3d")` lifts the spatial
leg in the 3D world and returns its summary; bad input raises the
package's errors naming the field."""

import json
import os

import pytest

import limb_mpc


def test_a_3d_lift_from_python_reaches_its_goal():
    r = limb_mpc.run_trial({"hold_s": 0.5, "q_goal_rad": [0.3, 0.1, 0.0, -0.25]}, limb="leg3d")
    assert isinstance(r, limb_mpc.SpatialTrialResult)
    s = r.summary
    assert r.success and s["reached"] and s["completed"], s
    assert s["goal_error_rad"] <= 0.01
    assert s["max_normal_force_n"] < 155.0 and not s["dropped"]
    assert "success=True" in repr(r)


def test_bad_3d_input_names_the_field():
    with pytest.raises(limb_mpc.ConfigError, match="holds"):
        limb_mpc.run_trial({"holds": 1.0}, limb="leg3d")
    with pytest.raises(limb_mpc.ConfigError, match="q_goal_rad"):
        limb_mpc.run_trial({"q_goal_rad": [0.1, 0.2]}, limb="leg3d")
    with pytest.raises(limb_mpc.ConfigError, match="preset"):
        limb_mpc.run_trial(None, "paper", limb="leg3d")
    with pytest.raises(TypeError):
        limb_mpc.run_trial(3, limb="leg3d")
    with pytest.raises(limb_mpc.ConfigError, match="angle_filter_gain"):
        limb_mpc.run_trial({"angle_filter_gain": 1.5}, limb="leg3d")
    with pytest.raises(limb_mpc.ConfigError, match="sensing.angle_noise_rad"):
        noisy = {"errors": {"angle_noise_rad": -1.0}, "seed": 1}
        limb_mpc.run_trial({"sensing": noisy}, limb="leg3d")


def test_the_3d_supervisor_stops_on_unloaded_pads_and_retreats_to_its_start():
    """Readings no held leg gives (pads carrying nothing, where the
    effectors' equilibrium is rather than under the leg): the supervisor
    stops on the first check they trip, holds, lowers the effectors back
    along what it commanded (each at most the step limit per tick) and
    ends where it began."""
    np = pytest.importorskip("numpy")
    sup = limb_mpc.SpatialSupervisor({"hold_s": 0.5})
    start = np.array(sup.x_eq)
    assert start.shape == (6,) and np.all(np.isfinite(start))
    q = np.array([0.15, 0.0, 0.0, -0.15])
    step = 0.01  # SpatialQpParams' default step limit, m
    commands, last = [], start
    for k in range(1, 80):
        out = sup.tick(k / 3.0, q + 1e-9 * k, np.zeros(6) + 1e-9 * k, start + 1e-9 * k)
        x = np.asarray(out["x_eq"])
        moves = np.linalg.norm((x - last).reshape(2, 3), axis=1)
        assert moves.max() <= step * (1 + 1e-9), (k, out["command"], moves)
        commands.append(out["command"])
        last = x
        if out["command"] == "done":
            break
    assert commands[-1] == "done", commands
    assert "hold" in commands and sup.outcome == "stopped", (commands, sup.outcome)
    first = sup.events[0]
    assert first["response"] in ("hold_then_retreat", "retreat"), first
    readings = sup.readings
    assert set(readings) >= {"slip_m", "friction_ratio", "external_moment_ratio"}, readings
    np.testing.assert_allclose(last, start, atol=1e-12)


def test_the_3d_supervisor_refuses_pads_too_soft_to_hold_the_start():
    """At Table I's low stiffness the model's start is unstable on its
    pads: refused before the first command, as the planar supervisor
    refuses an unholdable goal, the reason on the first tick."""
    np = pytest.importorskip("numpy")
    sup = limb_mpc.SpatialSupervisor({"world": {"effector": {"stiffness_n_per_m": 500.0}}})
    assert sup.outcome == "refused"
    start = np.array(sup.x_eq)
    out = sup.tick(0.0, np.array([0.15, 0.0, 0.0, -0.15]), np.zeros(6), start)
    assert out["command"] == "done"
    np.testing.assert_array_equal(np.asarray(out["x_eq"]), start)
    event = next(e for e in out["events"] if e["kind"] == "unreachable")
    assert event["response"] == "refuse" and "stability" in event["reason"], event
    assert limb_mpc.SpatialSupervisor().outcome == "running"


def test_the_3d_supervisors_bad_input_names_the_field():
    np = pytest.importorskip("numpy")
    with pytest.raises(limb_mpc.ConfigError, match="holds"):
        limb_mpc.SpatialSupervisor({"holds": 1.0})
    with pytest.raises(limb_mpc.ConfigError, match="q_goal_rad"):
        limb_mpc.SpatialSupervisor({"q_goal_rad": [0.1, 0.2]})
    with pytest.raises(limb_mpc.LimbError, match="x_eq"):
        limb_mpc.SpatialSupervisor(None, np.zeros(5))
    sup = limb_mpc.SpatialSupervisor()
    with pytest.raises(limb_mpc.LimbError, match="pad_forces_n"):
        sup.tick(1.0, np.zeros(4), np.zeros(5), np.zeros(6))
    with pytest.raises(limb_mpc.LimbError, match="q"):
        sup.tick(1.0, np.zeros(3), np.zeros(6), np.zeros(6))
    with pytest.raises(TypeError):
        sup.tick("now", np.zeros(4), np.zeros(6), np.zeros(6))
    with pytest.raises(limb_mpc.LimbError, match="pressure_along_m"):
        sup.tick(1.0, np.zeros(4), np.zeros(6), np.zeros(6), pressure_along_m=np.zeros(3))
    with pytest.raises(TypeError):
        limb_mpc.SpatialSupervisor(3)
    assert "pads=2" in repr(sup)


def test_a_3d_reading_that_cannot_be_true_holds_as_in_the_plane():
    """Non-finite pad forces are a sensor fault (held until the sensors
    read sanely again), not an error, as in the planar supervisor."""
    np = pytest.importorskip("numpy")
    sup = limb_mpc.SpatialSupervisor()
    start = np.array(sup.x_eq)
    q = np.array([0.15, 0.0, 0.0, -0.15])
    out = sup.tick(1 / 3, q, np.full(6, np.nan), start)
    assert out["command"] == "hold", out
    event = out["events"][0]
    assert event["kind"] == "sensor" and event["fault"] == "non_finite", event
    assert event["sensor"] == "forces" and event["response"] == "hold_until_sane", event
    np.testing.assert_array_equal(np.asarray(out["x_eq"]), start)


class _StillWorld:
    """A 3D world whose leg never moves and whose pads read no force: the
    3D trial's protocol runs in it (the supervisor stops on the first check
    the readings trip) and its metrics read the world's own samples."""

    def __init__(self, np, x_eq):
        self.np, self.x_eq, self.t_s, self.commands = np, np.array(x_eq, dtype=float), 0.0, 0

    def sense(self):
        np = self.np
        return {
            "t_s": self.t_s,
            "q": np.array([0.15, 0.0, 0.0, -0.15]),
            "forces_n": np.zeros(6),
            "contact_m": self.x_eq.copy(),
            "x_eq": self.x_eq.copy(),
        }

    def set_equilibrium(self, x_eq):
        assert x_eq.shape == (6,) and x_eq.dtype == self.np.float64
        self.x_eq = x_eq.copy()
        self.commands += 1

    def advance(self, duration_s):
        steps = int(round(duration_s / 0.001))
        self.t_s += steps * 0.001
        return {"normal_force_n": self.np.full((steps, 2), 7.0), "slip_m": self.np.full((steps, 2), 0.002)}


def test_the_3d_trial_runs_in_a_world_written_in_python():
    np = pytest.importorskip("numpy")
    x_eq = limb_mpc.SpatialSupervisor().x_eq
    world = _StillWorld(np, x_eq)
    r = limb_mpc.run_trial_in(world, {"hold_s": 0.5}, limb="leg3d")
    assert isinstance(r, limb_mpc.SpatialTrialResult)
    s = r.summary
    assert not r.success and s["safety_stop"] is not None, s
    # The metrics are the world's samples: 7 N on both pads, 2 mm of slip.
    assert s["max_normal_force_n"] == 7.0 and s["min_normal_force_n"] == 7.0, s
    assert s["max_slip_m"] == pytest.approx(0.002) and not s["contact_lost"], s
    assert world.commands > 0 and s["duration_s"] > 0.0, (world.commands, s)
    assert s["joint_range_excess_rad"] == 0.0, s

    class KneeBlip(_StillWorld):
        """One step's knee 0.04 rad past its range (-0.01) between ticks."""

        def advance(self, duration_s):
            out = super().advance(duration_s)
            q = np.tile([0.15, 0.0, 0.0, -0.15], (len(out["slip_m"]), 1))
            q[len(q) // 2, 3] = 0.03
            out["q"] = q
            return out

    s = limb_mpc.run_trial_in(KneeBlip(np, x_eq), {"hold_s": 0.5}, limb="leg3d").summary
    assert s["joint_range_excess_rad"] == pytest.approx(0.04), s


def test_a_python_3d_world_that_fails_or_answers_wrongly_is_named():
    np = pytest.importorskip("numpy")
    x_eq = limb_mpc.SpatialSupervisor().x_eq

    class Unplugged(_StillWorld):
        def sense(self):
            if self.commands > 3:
                raise ValueError("force sensor unplugged")
            return super().sense()

    with pytest.raises(ValueError, match="unplugged"):
        limb_mpc.run_trial_in(Unplugged(np, x_eq), {"hold_s": 0.5}, limb="leg3d")

    class Ragged(_StillWorld):
        def advance(self, duration_s):
            out = super().advance(duration_s)
            out["normal_force_n"] = out["normal_force_n"][:, :1]
            return out

    with pytest.raises(limb_mpc.ConfigError, match="normal_force_n"):
        limb_mpc.run_trial_in(Ragged(np, x_eq), limb="leg3d")

    class Silent(_StillWorld):
        def advance(self, duration_s):
            super().advance(duration_s)
            return {"slip_m": np.zeros((1, 2))}

    with pytest.raises(KeyError, match="normal_force_n"):
        limb_mpc.run_trial_in(Silent(np, x_eq), limb="leg3d")

    class ShortAngles(_StillWorld):
        def advance(self, duration_s):
            out = super().advance(duration_s)
            out["q"] = np.zeros((len(out["slip_m"]), 3))
            return out

    with pytest.raises(limb_mpc.ConfigError, match="`q` needs 4"):
        limb_mpc.run_trial_in(ShortAngles(np, x_eq), limb="leg3d")

    class NoForces(_StillWorld):
        def sense(self):
            out = super().sense()
            del out["forces_n"]
            return out

    with pytest.raises(KeyError, match="forces_n"):
        limb_mpc.run_trial_in(NoForces(np, x_eq), limb="leg3d")
    with pytest.raises(TypeError, match="sense"):
        limb_mpc.run_trial_in(object(), limb="leg3d")
    with pytest.raises(limb_mpc.ConfigError, match="preset"):
        limb_mpc.run_trial_in(_StillWorld(np, x_eq), None, "paper", limb="leg3d")


def _rot(axis, angle, np):
    x, y, z = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    c, s = np.cos(angle), np.sin(angle)
    k = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) * c + s * k + (1 - c) * np.outer([x, y, z], [x, y, z])


def test_the_spatial_legs_description_builds_the_models_limb():
    """Forward kinematics written from the description alone (each link's
    axes in order, in the turned frame; the next link at the tip along
    its x) puts the contacts where the model does, at any pose: another
    engine built from it holds the same limb."""
    np = pytest.importorskip("numpy")
    leg = limb_mpc.spatial_leg()
    assert len(leg["links"]) == 2 and len(leg["contacts"]) == 2
    assert sum(len(l["axes"]) for l in leg["links"]) == len(leg["ranges_rad"]) == 4
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = rng.uniform([-0.2, -0.4, -0.5, -1.5], [1.2, 0.4, 0.5, 0.0])
        rot, origin, k, frames = np.eye(3), np.zeros(3), 0, []
        for link in leg["links"]:
            for axis in link["axes"]:
                rot = rot @ _rot(axis, q[k], np)
                k += 1
            frames.append((rot.copy(), origin.copy()))
            origin = origin + rot @ np.array([link["length_m"], 0.0, 0.0])
        mine = np.concatenate([frames[c["link"]][1] + frames[c["link"]][0] @ np.array(c["point_m"]) for c in leg["contacts"]])
        np.testing.assert_allclose(mine, limb_mpc.spatial_leg(q)["contact_m"], atol=1e-12)
    with pytest.raises(limb_mpc.LimbError, match="q"):
        limb_mpc.spatial_leg(np.zeros(3))
    # The supervisor's configuration with every default filled in.
    cfg = limb_mpc.SpatialSupervisor({"hold_s": 0.7}).config
    assert cfg["hold_s"] == 0.7 and cfg["world"]["effector"]["friction"] > 0 and "qp" in cfg


def test_the_3d_studies_trials_and_records_come_from_the_extension():
    """`spatial_study` gives the trials `study3d` runs; a run in any world
    becomes the record `study3d` reads with `spatial_record`."""
    trials = limb_mpc.spatial_study("reported")
    names = [t["name"] for t in trials]
    assert len(names) == len(set(names))
    assert {t["kind"] for t in trials} == {"goals", "robustness", "sensing"}
    noisy = next(t for t in trials if t["name"] == "sensing-g1-kmedium-m1.00")
    assert noisy["config"]["sensing"]["errors"]["angle_noise_rad"] > 0
    assert noisy["config"]["safety"]["sensor_noise"]["angle_rad"] > 0
    assert all("sensing" not in t["config"] for t in trials if t["kind"] != "sensing")
    tuning = limb_mpc.spatial_study("tuning")
    assert {t["kind"] for t in tuning} == {"tuning", "sensing"}
    assert len({t["config"]["qp"]["mu"] for t in tuning if t["kind"] == "tuning"}) > 1
    trial = next(t for t in trials if t["name"] == "g1-kmedium-m1.00")
    r = limb_mpc.run_trial(trial["config"], limb="leg3d")
    record = limb_mpc.spatial_record(trial, r.summary)
    assert record["trial"] == trial and record["summary"] == r.summary and record["holdable"] is True
    # Stamped with the build of the 3D code, which a report checks.
    version, _, source_hash = record["build"].partition("+")
    assert version and len(source_hash) == 16
    with pytest.raises(limb_mpc.ConfigError, match="study"):
        limb_mpc.spatial_study("grid")
    with pytest.raises(limb_mpc.LimbError):
        limb_mpc.spatial_record(trial, {"reached": True})


def test_a_stopped_3d_run_keeps_every_record_it_appended(tmp_path):
    """Each record appended as its trial finishes is read back after a
    stop, but for one of another build and a line a kill cut short; the
    run's end writes the records whole and removes the partial file."""
    trial = next(t for t in limb_mpc.spatial_study("reported") if t["name"] == "g1-klow-m1.00")
    r = limb_mpc.run_trial(trial["config"], limb="leg3d")  # refused at its first tick: quick
    record = limb_mpc.spatial_record(trial, r.summary)
    out = tmp_path / "records.jsonl"
    assert limb_mpc.finished_spatial_records(str(out)) == []
    partial = limb_mpc.append_spatial_record(str(out), record)
    assert partial == str(out) + ".partial"
    limb_mpc.append_spatial_record(str(out), dict(record, build="0.0.0+0000000000000000"))
    with open(partial, "a") as f:
        f.write('{"trial": {"name": "cut sh')  # killed while writing
    second = dict(record, world="another world")
    limb_mpc.append_spatial_record(str(out), second)
    assert limb_mpc.finished_spatial_records(str(out)) == [record, second]
    limb_mpc.write_spatial_records(str(out), [record, second])
    assert not os.path.exists(partial)
    assert limb_mpc.finished_spatial_records(str(out)) == []
    assert [json.loads(line) for line in out.read_text().splitlines()] == [record, second]
    with pytest.raises(TypeError, match="trial"):
        limb_mpc.append_spatial_record(str(out), dict(record, trial=1))
