"""The 3D trial from Python: `run_trial(limb="leg3d")` lifts the spatial
leg in the 3D world and returns its summary; bad input raises the
package's errors naming the field."""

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
