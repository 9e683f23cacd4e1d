"""Specification of brachio.reroot: the state maps between the two roots of the brachiator."""

import math

import numpy as np
import pinocchio as pin
import pytest

from brachio import Robot, RobotParams
from brachio.reroot import reroot_angles, reroot_rates, reroot_state, swapped_params, wrap
from line_fixtures import unequal_params

AXIS_FLIP = pin.utils.rotate("y", math.pi)


def _states(count, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(-math.pi, math.pi, (count, 3)), rng.uniform(-5, 5, (count, 3))


def test_table_1_is_its_own_swap():
    """For Table 1's equal arms the robot rooted at the other hand has the same parameters."""
    assert swapped_params(RobotParams.paper()) == RobotParams.paper()


def test_swapping_twice_gives_the_robot_back():
    """swapped_params is an involution: arms swap back, centres of mass mirror back."""
    params = unequal_params()
    swapped = swapped_params(params)
    assert swapped.links[0].length == 0.9 and swapped.links[1].length == 0.8
    assert swapped.links[1].com == pytest.approx(0.5)  # 0.8 − 0.3
    assert swapped.links[0].damping == params.links[0].damping  # the grip keeps its friction
    back = swapped_params(swapped)
    for link, original in zip(back.links, params.links):
        assert (link.name, link.mass, link.length, link.damping, link.inertia) == (
            original.name, original.mass, original.length, original.damping, original.inertia
        )
        assert link.com == pytest.approx(original.com, abs=1e-15)


def test_the_angle_map_is_an_involution_up_to_wrapping():
    """Re-rooting twice gives back the angles, wrapped to (−π, π]."""
    q, v = _states(50)
    for qi, vi in zip(q, v):
        np.testing.assert_allclose(reroot_angles(reroot_angles(qi)), wrap(qi), atol=1e-12)
        np.testing.assert_allclose(reroot_rates(reroot_rates(vi)), vi, atol=1e-12)
    assert wrap(np.array([-math.pi]))[0] == math.pi


@pytest.mark.parametrize("params", [RobotParams.paper(), unequal_params()], ids=["table1", "unequal"])
def test_every_body_keeps_its_pose(params):
    """Each body's world placement is unchanged to 1e-12 by re-rooting at the swing hand.

    The arms' frames sit at the other end of the same rod and are turned by π about the
    axis; the body's frame is the same frame.
    """
    old, new = Robot(params), Robot(swapped_params(params))
    lengths = [link.length for link in params.links]
    flips = [pin.SE3(AXIS_FLIP, np.array([lengths[1], 0, 0])), pin.SE3(AXIS_FLIP, np.array([lengths[0], 0, 0]))]
    for q in _states(20, seed=1)[0]:
        grip = old.plane.T @ old.end_effector(q)
        q_new = reroot_angles(q)
        pin.forwardKinematics(old.model, old.data, q)
        pin.forwardKinematics(new.model, new.data, q_new)
        shift = pin.SE3(np.eye(3), grip)
        # new joint 1 is the old swing arm (joint 2), new joint 2 the old support arm, joint 3 the body
        for j_new, j_old, flip in ((1, 2, flips[0]), (2, 1, flips[1]), (3, 3, pin.SE3.Identity())):
            expected = old.data.oMi[j_old] * flip
            got = shift * new.data.oMi[j_new]
            np.testing.assert_allclose(got.homogeneous, expected.homogeneous, atol=1e-12)
        np.testing.assert_allclose(new.end_effector(q_new) + old.end_effector(q), [0, 0], atol=1e-12)


def test_reroot_state_is_angles_and_rates():
    """reroot_state maps (θ, θ̇) with reroot_angles and reroot_rates."""
    q, v = _states(1)
    x = np.concatenate([q[0], v[0]])
    np.testing.assert_array_equal(reroot_state(x), np.concatenate([reroot_angles(q[0]), reroot_rates(v[0])]))
