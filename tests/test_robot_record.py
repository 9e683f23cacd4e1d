"""Specification of brachio.robot_record: a robot's record rebuilds the same robot, on the same base."""

from __future__ import annotations

import json

import numpy as np
from reference_models import DOUBLE_PENDULUM_TIP_3D, double_pendulum_urdf_path

from brachio import Robot, RobotParams
from brachio.placement import Base
from brachio.robot_record import robot_from_record, robot_record


def _round_trip(robot):
    return robot_from_record(json.loads(json.dumps(robot_record(robot))))


def test_a_brachiator_on_a_base_at_its_other_hand_comes_back_the_same():
    robot = Robot(RobotParams.paper().replace_link(0, com=0.3), base=Base(1.5, -0.25, hand=1))
    back = _round_trip(robot)
    q = np.array([-2.0, 0.4, 1.0])
    assert back.params == robot.params and back.base.x == 1.5 and back.base.y == -0.25
    np.testing.assert_array_equal(back.end_effector(q), robot.end_effector(q))
    np.testing.assert_array_equal(back.support_hand(q), robot.support_hand(q))


def test_a_urdf_robot_on_a_base_comes_back_the_same():
    robot = Robot.from_urdf(double_pendulum_urdf_path(), end_effector="link2", end_effector_offset=DOUBLE_PENDULUM_TIP_3D,
                            base=Base(0.5, 2.0))  # fmt: skip
    back = _round_trip(robot)
    q = np.array([0.3, -1.1])
    np.testing.assert_array_equal(back.end_effector(q), robot.end_effector(q))
    assert "base" not in robot_record(Robot())  # the origin is not written: old records stay valid
