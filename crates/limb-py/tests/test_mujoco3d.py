"""The 3D trial in a second engine (`limb_mpc.mujoco_world3d`): the MuJoCo
world is built from the extension's description of the spatial leg (its
pads' faces on the model's contacts), holds the leg at the start with the
forces its impedances exert, and runs the default 3D lift through the one
3D trial protocol (`run_trial_in(limb="leg3d")`) to its goal and back with
no safety event and no harm."""

import pytest

np = pytest.importorskip("numpy")
mujoco_world3d = pytest.importorskip("limb_mpc.mujoco_world3d", exc_type=ImportError)

import limb_mpc  # noqa: E402


def test_the_mujoco_3d_world_is_the_models_leg_and_holds_it_at_the_start():
    cfg = {"hold_s": 0.5}
    w = mujoco_world3d.SpatialMujocoWorld(cfg)
    s = w.sense()
    q0 = np.array(limb_mpc.SpatialSupervisor(cfg).config["q_start_rad"])
    np.testing.assert_allclose(s["q"], q0, atol=1e-3)
    # The pads' faces where the model's contacts are, to the contacts'
    # softness (MuJoCo presses them a fraction of a millimetre in).
    np.testing.assert_allclose(s["contact_m"], limb_mpc.spatial_leg(s["q"])["contact_m"], atol=1e-3)
    out = w.advance(1.0)
    s = w.sense()
    assert np.abs(s["q"] - q0).max() < 0.005, s["q"]
    # At rest each pad's force on the leg is its impedance's pull.
    k = limb_mpc.SpatialSupervisor(cfg).config["world"]["effector"]["stiffness_n_per_m"]
    np.testing.assert_allclose(s["forces_n"], k * (s["x_eq"] - s["contact_m"]), atol=1.0)
    assert out["normal_force_n"].shape == (1000, 2) and out["slip_m"].max() < 1e-3
    # Every step's joint coordinates, the last the world's own now.
    assert out["q"].shape == (1000, 4)
    np.testing.assert_allclose(out["q"][-1], w.joint_angles())


def test_the_default_3d_lift_in_mujoco_completes_without_an_event():
    r = mujoco_world3d.run_trial({"hold_s": 0.5})
    s = r.summary
    assert r.success and s["reached"] and s["completed"] and s["events"] == [], s
    assert s["max_normal_force_n"] < 155.0 and s["max_slip_m"] < 0.015 and not s["dropped"], s


def test_bad_input_to_the_mujoco_3d_world_is_named():
    with pytest.raises(TypeError):
        mujoco_world3d.SpatialMujocoWorld(3)
    with pytest.raises(limb_mpc.ConfigError, match="x_eq0"):
        mujoco_world3d.SpatialMujocoWorld(None, x_eq0=np.zeros(5))
    w = mujoco_world3d.SpatialMujocoWorld()
    with pytest.raises(limb_mpc.ConfigError, match="x_eq"):
        w.set_equilibrium(np.full(6, np.nan))
    with pytest.raises(limb_mpc.ConfigError, match="holds"):
        mujoco_world3d.SpatialMujocoWorld({"holds": 1})
