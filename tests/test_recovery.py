"""Specification of brachio.controllers.recovery: when a plan is worth trying, and the brake until then."""

import numpy as np

from brachio import RobotParams
from brachio.controllers.recovery import brake_and_return, plannable, stopping_angles, wrap_passive
from brachio.robot import Robot

ROBOT = Robot(RobotParams.paper())
HANGING = np.array([-np.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0])


def _state(q, v):
    return np.concatenate([np.asarray(q, dtype=float), np.asarray(v, dtype=float)])


def test_an_actuated_joint_stops_where_its_speed_squared_over_twice_the_deceleration_takes_it():
    x = _state([-1.0, 0.5, 2.5], [0.0, -4.0, 9.0])
    np.testing.assert_allclose(stopping_angles(ROBOT, x, 20.0), [0.5 - 16 / 40, 2.5 + 81 / 40])


def test_a_plan_is_tried_only_from_a_state_that_can_be_kept_within_the_limits():
    """At rest inside: yes. Past an angle bound, over a speed bound, or too fast towards a bound to stop: no."""
    assert plannable(ROBOT, HANGING, 0.05, 1.5, 20.0)
    assert not plannable(ROBOT, _state([-1.5, 0.0, np.pi - 0.01], [0, 0, 0]), 0.05, 1.5, 20.0)  # within 0.05 of π
    assert not plannable(ROBOT, _state([-1.5, 0.0, 2 * np.pi + 0.1], [0, 0, 0]), 0.05, 1.5, 20.0)  # one turn round
    assert not plannable(ROBOT, _state([-1.5, 0.0, 0.0], [19.0, 0, 0]), 0.05, 1.5, 20.0)  # over 20 − 1.5 rad/s
    towards = _state([-1.5, 0.0, 2.5], [0.0, 0.0, 9.0])  # stops at 4.5 rad
    away = _state([-1.5, 0.0, 2.5], [0.0, 0.0, -9.0])  # stops at 0.475 rad
    assert not plannable(ROBOT, towards, 0.05, 1.5, 20.0) and plannable(ROBOT, away, 0.05, 1.5, 20.0)


def test_inside_the_limits_the_recovery_brakes_the_actuated_joints():
    u = brake_and_return(ROBOT, _state([-1.0, 0.3, -0.2], [5.0, 1.0, -2.0]), 0.05, 20.0, 10.0)
    np.testing.assert_allclose(u, [-10.0, 20.0])  # −k_d θ̇ of joints 2 and 3; the grip's speed has no torque


def test_past_a_limit_the_recovery_pushes_back_inside_within_the_torque_limits():
    """θ3 = π + 0.2 at rest: pushed back towards π − 0.05 by k_p; a large excess saturates at 30 N·m."""
    u = brake_and_return(ROBOT, _state([-1.0, 0.0, np.pi + 0.2], [0, 0, 0]), 0.05, 20.0, 10.0)
    np.testing.assert_allclose(u, [0.0, -20.0 * 0.25])
    u = brake_and_return(ROBOT, _state([-1.0, -np.pi - 3.0, 0.0], [0, 0, 0]), 0.05, 20.0, 10.0)
    np.testing.assert_allclose(u, [30.0, 0.0])


def test_only_the_grip_angle_is_wrapped():
    """The passive joint one turn round is the same pose; the motors' joints keep their turns."""
    x = _state([-np.pi / 2 + 2 * np.pi, 0.3 + 2 * np.pi, -0.2 - 2 * np.pi], [1.0, 2.0, 3.0])
    np.testing.assert_allclose(wrap_passive(ROBOT, x), _state([-np.pi / 2, 0.3 + 2 * np.pi, -0.2 - 2 * np.pi], [1, 2, 3]))
