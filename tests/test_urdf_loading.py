"""Specification of brachio.urdf_loading: what a robot's URDF must be, and the errors that say why not."""

from __future__ import annotations

import numpy as np
import pytest
from robot_pairs import close

from brachio import Robot, URDFError, urdf


def _urdf_with_joint3(axis: str = "0.0 -1.0 0.0", kind: str = "revolute") -> str:
    text = urdf.build()
    head, tail = text.split('<joint name="joint3" type="revolute">')
    tail = tail.replace('<axis xyz="0.0 -1.0 0.0"/>', f'<axis xyz="{axis}"/>', 1)
    return head + f'<joint name="joint3" type="{kind}">' + tail


def test_loads_its_own_urdf_text():
    """Robot.from_urdf on the brachiator's URDF text gives the same dynamics as Robot()."""
    robot = Robot()
    loaded = Robot.from_urdf(urdf.build(), end_effector="swing_hand", support="support_hand")
    q, v, u = np.array([-2.0, 0.3, 1.1]), np.array([0.5, -1.0, 2.0]), np.array([1.0, -2.0])
    close(loaded.forward_dynamics(q, v, u), robot.forward_dynamics(q, v, u))
    np.testing.assert_array_equal(loaded.tau_max, [30.0, 30.0])


def test_non_planar_urdf_is_refused():
    """A joint whose axis is not parallel to the others is refused: the robot is not planar."""
    with pytest.raises(URDFError, match=r"joint3.*not planar"):
        Robot.from_urdf(_urdf_with_joint3(axis="1.0 0.0 0.0"), end_effector="swing_hand")


def test_non_revolute_urdf_is_refused():
    """A prismatic joint is refused, naming the joint; a continuous one names the cure."""
    with pytest.raises(URDFError, match=r"joint3.*revolute"):
        Robot.from_urdf(_urdf_with_joint3(kind="prismatic"), end_effector="swing_hand")
    with pytest.raises(URDFError, match="continuous"):
        Robot.from_urdf(_urdf_with_joint3(kind="continuous"), end_effector="swing_hand")


def test_malformed_urdf_is_refused():
    """A URDF that does not parse raises URDFError, and so does a missing file."""
    with pytest.raises(URDFError, match="cannot parse"):
        Robot.from_urdf("<robot name='x'><link name='a'></robot>", end_effector="a")
    with pytest.raises(URDFError, match="not found"):
        Robot.from_urdf("/nonexistent/robot.urdf", end_effector="a")
