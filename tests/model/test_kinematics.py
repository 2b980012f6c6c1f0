"""Planar kinematics (against Drake's) and the quintic trajectories."""

import numpy as np
import pytest

import arm_drake as ad
from arm_drake.errors import ConfigError
from arm_drake.model.kinematics import forward_kinematics, inverse_kinematics, quintic_trajectory
from arm_drake.model.plant import MakeArmPlant, joint_and_tip_positions


def test_forward_kinematics_is_drakes_tip_in_the_plane():
    s = ad.default_scenario()
    plant = MakeArmPlant(s.arm)
    ctx = plant.CreateDefaultContext()
    rng = np.random.default_rng(0)
    for q in rng.uniform(-np.pi, np.pi, size=(20, 3)):
        tip = joint_and_tip_positions(plant, ctx, q, s.arm)[-1]
        x, y, phi = forward_kinematics(q, s.arm.link_lengths)
        np.testing.assert_allclose([x, y], [tip[0], tip[2]], atol=1e-12)  # Drake's world x-z plane
        assert phi == pytest.approx(q.sum())


@pytest.mark.parametrize("elbow", ["up", "down"])
def test_fk_of_ik_is_the_target_on_both_branches(elbow):
    lengths = [0.5, 0.5, 0.5]
    rng = np.random.default_rng(1)
    for q in rng.uniform(-np.pi, np.pi, size=(200, 3)):
        target = forward_kinematics(q, lengths)
        sol = inverse_kinematics(target, lengths, elbow)
        np.testing.assert_allclose(forward_kinematics(sol, lengths)[:2], target[:2], atol=1e-9)
        assert np.isclose(np.cos(sol.sum() - target[2]), 1.0)
        assert (sol[1] >= -1e-12) if elbow == "down" else (sol[1] <= 1e-12)
    up, down = (inverse_kinematics([0.7, 0.2, 0.0], lengths, e) for e in ("up", "down"))
    assert up[1] == pytest.approx(-down[1]) and up[1] < 0  # the two branches mirror the elbow


def test_an_unreachable_target_is_one_line_naming_it():
    with pytest.raises(ConfigError, match=r"trajectory\.end_effector_targets_m: \(2, 0, 0\) puts the wrist 1\.5 m "
                                          r"from the base; expected a target whose wrist lies 0 to 1 m from it"):
        inverse_kinematics([2.0, 0.0, 0.0], [0.5, 0.5, 0.5])
    with pytest.raises(ConfigError, match=r"trajectory\.elbow: expected up or down"):
        inverse_kinematics([0.5, 0.0, 0.0], [0.5, 0.5, 0.5], "sideways")


def test_the_quintic_is_rest_to_rest_through_its_waypoints():
    W = [[-np.pi / 2, np.pi / 2, 0.0], [-0.4, 1.2, -0.6], [0.0, 0.5, 0.0]]
    traj = quintic_trajectory(W, 2.0)
    v, a = traj.derivative(1), traj.derivative(2)
    for k, w in enumerate(W):
        np.testing.assert_allclose(traj.value(2.0 * k).ravel(), w, atol=1e-12)
        np.testing.assert_allclose(v.value(2.0 * k).ravel(), 0.0, atol=1e-12)
        np.testing.assert_allclose(a.value(2.0 * k).ravel(), 0.0, atol=1e-10)
    # the minimum-jerk peak velocity: 15/8 of the mean, at mid-segment
    np.testing.assert_allclose(v.value(1.0).ravel(), 15 / 8 * (np.array(W[1]) - W[0]) / 2.0, rtol=1e-12)
    with pytest.raises(ConfigError, match=r"trajectory\.waypoints_rad: expected at least two waypoints"):
        quintic_trajectory([[0.0, 0.0, 0.0]], 1.0)
