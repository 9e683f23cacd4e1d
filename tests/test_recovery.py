"""Specification of brachio.controllers.recovery: when a plan is worth trying, and the brake until then."""

import numpy as np

from brachio import RobotParams
from brachio.controllers.recovery import brake_and_return, brake_guess, plannable, posture_guess, stopping_angles, wrap_passive
from brachio.travel import hanging_pose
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


def test_the_brake_guess_is_the_brake_along_its_own_rollout_and_zero_at_rest():
    """Each knot's torque is the brake at the state the guess itself reaches; hanging at rest it is zero torques."""
    np.testing.assert_allclose(brake_guess(ROBOT, HANGING, 10, 0.02, 0.2, 60.0, 10.0), np.zeros((10, 2)), atol=1e-12)
    x = _state([-1.2, 0.8, 0.3], [2.0, -6.0, 8.0])
    us = brake_guess(ROBOT, x, 25, 0.02, 0.2, 60.0, 10.0)
    xs = ROBOT.rk4_rollout(x, us, 0.02)[0]
    for k in (0, 7, 24):
        np.testing.assert_allclose(us[k], brake_and_return(ROBOT, xs[k], 0.2, 60.0, 10.0), atol=1e-9)
    assert np.all(np.abs(us) <= 30.0)
    a = ROBOT.actuated
    assert np.abs(xs[-1][3:][a]).max() < 0.5 * np.abs(x[3:][a]).max()  # the motors' joints brought nearly to rest


def test_the_posture_guess_takes_the_swing_arm_the_long_way_to_the_v_at_the_next_grasp():
    """From the V behind the grip (a catch at 0.5 m) to the V at 0.51 m ahead: the actuated angles follow
    the minimum-jerk ramp within their bounds, the swing arm turning under the shoulder (θ2 through 0,
    never across ±π), and the rollout ends with the hand near the point."""
    params = ROBOT.params
    x = _state(hanging_pose(params, (-0.5, 0.0)), [0.0, 0.0, 0.0])
    q_final = hanging_pose(params, (0.51, 0.0))
    us = posture_guess(ROBOT, x, q_final, 50, 0.02, 60.0, 10.0)
    xs = ROBOT.rk4_rollout(x, us, 0.02)[0]
    assert us.shape == (50, 2) and np.all(np.abs(us) <= 30.0)
    assert x[1] < -2.5 and q_final[1] > 2.5 and np.all(np.abs(xs[:, 1]) < np.pi)  # -2.64 to +2.63 by way of 0
    assert np.hypot(*(ROBOT.end_effector(xs[-1][:3]) - [0.51, 0.0])) < 0.15
    np.testing.assert_allclose(xs[-1][1:3], q_final[1:], atol=0.15)
    # The law at each knot is the PD on the ramp at the state the guess reaches.
    s = 20 / 50
    ramp = x[1:3] + (q_final[1:] - x[1:3]) * (10 * s**3 - 15 * s**4 + 6 * s**5)
    rate = (q_final[1:] - x[1:3]) * (30 * s**2 - 60 * s**3 + 30 * s**4) / 1.0
    np.testing.assert_allclose(us[20], np.clip(60.0 * (ramp - xs[20][1:3]) + 10.0 * (rate - xs[20][4:]), -30, 30), atol=1e-9)


def test_the_posture_guess_holds_a_posture_already_reached_at_rest_against_gravity_only():
    """Already at the final posture, at rest, hanging straight: no ramp, so the torques are the PD's reply to what gravity does."""
    us = posture_guess(ROBOT, HANGING, HANGING[:3], 10, 0.02, 60.0, 10.0)
    np.testing.assert_allclose(us, np.zeros((10, 2)), atol=1e-9)
