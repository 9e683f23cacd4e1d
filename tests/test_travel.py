"""Specification of brachio.travel: the hybrid simulation with catches located inside the step."""

import math

import numpy as np
import pytest

from brachio import ParamsError, Robot, RobotParams, Trajectory
from brachio.controllers import ZeroTorque
from brachio.line import Gripper, Line
from brachio.travel import EVENT_TOLERANCE, hanging_pose, start_state, travel
from line_fixtures import unequal_params

LINE = Line.regular(1.0, 4)
# A circle of 1.1 m around each grasp: the free swing of Table 1's robot from the start
# enters the one of grasp 2 (it comes within 1.04 m), so a catch happens without control.
WIDE = Gripper(capture_radius=1.1, capture_speed=10.0)


@pytest.mark.parametrize("params", [RobotParams.paper(), unequal_params()], ids=["table1", "unequal"])
def test_the_start_has_both_hands_on_the_line_and_the_body_hanging(params):
    """start_state: support hand on grasp 1, the other hand on grasp 0, body straight down, at rest."""
    line = Line([0.0, 1.2, 2.0])
    x0 = start_state(params, line)
    robot = Robot(params)
    np.testing.assert_allclose(robot.end_effector(x0[:3]), [-1.2, 0.0], atol=1e-12)
    assert math.isclose(x0[0] + x0[2], -math.pi / 2, abs_tol=1e-12)
    assert robot.support_hand(x0[:3])[1] == 0.0 and np.all(x0[3:] == 0)
    assert np.all(np.abs(x0[:3]) <= math.pi)


@pytest.mark.parametrize("params", [RobotParams.paper(), unequal_params()], ids=["table1", "unequal"])
@pytest.mark.parametrize("hand", [(0.51, 0.0), (-1.4, 0.0), (0.8, -0.3), (1.6, 0.05)])
def test_the_hanging_pose_puts_the_hand_at_the_point_with_the_shoulder_under_it_and_the_body_straight_down(params, hand):
    """hanging_pose: the hand at the point (the grip's frame), the shoulder the lower of the two arm circles' crossings."""
    robot = Robot(params)
    q = hanging_pose(params, hand)
    np.testing.assert_allclose(robot.end_effector(q), hand, atol=1e-12)
    shoulder = params.links[0].length * np.array([math.cos(q[0]), math.sin(q[0])])
    mirrored = 2 * np.dot(shoulder, hand) / np.dot(hand, hand) * np.asarray(hand) - shoulder  # the other crossing
    assert shoulder[1] < mirrored[1]
    assert math.isclose(math.remainder(q[0] + q[2] + math.pi / 2, 2 * math.pi), 0.0, abs_tol=1e-12)
    assert np.all(np.abs(q) <= math.pi)


def _reference_entry_time(params, line, radius, h=1e-4):
    """First time the free swing's hand comes within ``radius`` of a grasp other than 1, by fine RK4."""
    robot = Robot(params)
    x = start_state(params, line)
    grip = line.point(1)
    others = [i for i in range(line.count) if i != 1]
    previous = 0.0  # the hand starts on grasp 0: only a later entry counts
    for k in range(int(3.0 / h)):
        hand = grip + robot.end_effector(x[:3])
        distance = min(np.hypot(*(hand - line.point(i))) for i in others)
        if distance <= radius < previous:
            return k * h
        previous = distance
        x = robot.rk4_step(x, np.zeros(2), h)
    raise AssertionError("no entry")


def test_the_catch_time_is_located_inside_the_step_to_a_millisecond():
    """The event time is the hand's entry into the capture circle, within 1 ms (here 0.2 ms) of a fine reference."""
    trajectory = travel(RobotParams.paper(), LINE, ZeroTorque(), 1.5, gripper=WIDE)
    first = trajectory.events[0]
    reference = _reference_entry_time(RobotParams.paper(), LINE, WIDE.capture_radius)
    assert abs(first["time"] - reference) < 2e-4
    assert first["time"] % 0.0025 > 10 * EVENT_TOLERANCE  # not a substep's end
    assert first["kind"] == "catch" and first["grasp"] == 2


def test_a_catch_re_roots_the_plant_and_records_the_event():
    """After the catch the other hand holds grasp 2 where the hand was, the energy lost is recorded, and the world pose is continuous."""
    params = RobotParams.paper()
    trajectory = travel(params, LINE, ZeroTorque(), 1.5, gripper=WIDE)
    event = trajectory.events[0]
    k = int(np.searchsorted(trajectory.t, event["time"]))
    assert trajectory.grasp[k - 1] == 1 and trajectory.hand[k - 1] == 0
    assert trajectory.grasp[k] == 2 and trajectory.hand[k] == 1
    assert event["energy_lost"] > 0.0
    np.testing.assert_allclose(np.hypot(*(trajectory.grip[k] - LINE.point(2))), WIDE.capture_radius, atol=1e-6)
    # The body's far end, in the world, moves continuously across the catch.
    robot = Robot(params)
    body = [trajectory.grip[i] + _body_tip(robot, trajectory.q[i]) for i in (k - 1, k)]
    assert np.linalg.norm(body[1] - body[0]) < 0.1


def _body_tip(robot, q):
    length = robot.params.links[2].length
    return robot.support_hand(q) + robot.params.links[0].length * np.array([math.cos(q[0]), math.sin(q[0])]) + length * np.array(
        [math.cos(q[0] + q[2]), math.sin(q[0] + q[2])]
    )


def test_a_hand_too_fast_misses_and_the_swing_goes_on():
    """With a capture speed the hand exceeds, entering the circle is a recorded miss and no re-rooting."""
    trajectory = travel(RobotParams.paper(), LINE, ZeroTorque(), 1.5, gripper=Gripper(1.1, 0.01))
    assert trajectory.events and all(e["kind"] == "miss" for e in trajectory.events)
    assert np.all(trajectory.grasp == 1) and np.all(trajectory.hand == 0)


def test_the_trajectory_keeps_the_travel_fields_through_a_file(tmp_path):
    """grip, grasp, hand and events are saved and loaded back."""
    trajectory = travel(RobotParams.paper(), LINE, ZeroTorque(), 1.2, gripper=WIDE)
    loaded = Trajectory.load(trajectory.save(tmp_path / "run.npz"))
    np.testing.assert_array_equal(loaded.grip, trajectory.grip)
    np.testing.assert_array_equal(loaded.grasp, trajectory.grasp)
    np.testing.assert_array_equal(loaded.hand, trajectory.hand)
    assert loaded.events == trajectory.events


def test_a_line_the_arms_cannot_span_is_refused():
    """travel checks the line against the robot before it starts."""
    with pytest.raises(ParamsError, match=r"line.grasps\[2\]"):
        travel(RobotParams.paper(), Line([0.0, 1.0, 3.5]), ZeroTorque(), 0.1)


@pytest.mark.parametrize("params", [RobotParams.paper(), unequal_params()], ids=["table1", "unequal"])
def test_canonical_poses_put_every_body_where_the_run_had_it(params):
    """canonical_poses: hand A's robot at the mapped angles, rooted at hand A, has the run's world body poses."""
    from brachio.reroot import swapped_params
    from brachio.travel import canonical_poses

    line = Line([0.0, 1.0, 2.0, 3.0]) if params == RobotParams.paper() else Line([0.0, 1.2, 2.4, 3.6])
    trajectory = travel(params, line, ZeroTorque(), 1.5, gripper=WIDE)
    assert np.any(trajectory.hand == 1)  # a catch happened: hand B holds at the end
    q, root = canonical_poses(trajectory)
    robots = (Robot(params), Robot(swapped_params(params)))
    a = robots[0]
    for k in range(0, len(q), 7):
        held = robots[int(trajectory.hand[k])]
        hands_run = [trajectory.grip[k], trajectory.grip[k] + held.end_effector(trajectory.q[k])]
        hands_a = [root[k], root[k] + a.end_effector(q[k])]
        np.testing.assert_allclose(sorted(map(tuple, hands_a)), sorted(map(tuple, hands_run)), atol=1e-9)
        np.testing.assert_allclose(root[k] + a.center_of_mass(q[k]), trajectory.grip[k] + held.center_of_mass(trajectory.q[k]), atol=1e-9)


class _Constant:
    """A controller commanding the same torques at every call."""

    def __init__(self, u):
        self.u = np.asarray(u, dtype=float)

    def __call__(self, t, x):
        return self.u


def test_a_disturbance_adds_its_joint_torques_to_the_plant():
    """An external torque on the actuated joints moves the plant as the same commanded torque does, and
    a zero one changes nothing; after the catch it still acts (mapped to the new root)."""
    params, tau = RobotParams.paper(), np.array([0.0, 1.5, -2.0])
    plain = travel(params, LINE, ZeroTorque(), 1.5, gripper=WIDE)
    zero = travel(params, LINE, ZeroTorque(), 1.5, gripper=WIDE, disturbance=lambda t, x: np.zeros(3))
    np.testing.assert_array_equal(zero.q, plain.q)
    pushed = travel(params, LINE, ZeroTorque(), 0.3, gripper=WIDE, disturbance=lambda t, x: tau)
    commanded = travel(params, LINE, _Constant(tau[1:]), 0.3, gripper=WIDE)
    assert not pushed.events  # before any catch
    np.testing.assert_allclose(pushed.q, commanded.q, atol=1e-12)
    assert np.max(np.abs(pushed.q - plain.q[: len(pushed.q)])) > 1e-3
    after = travel(params, LINE, ZeroTorque(), 1.5, gripper=WIDE, disturbance=lambda t, x: tau)
    k = int(np.searchsorted(after.t, after.events[0]["time"])) + 5
    assert after.hand[k] == 1 and np.max(np.abs(after.q[k:] - plain.q[k:])) > 1e-3
