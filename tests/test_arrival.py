"""Specification of brachio.controllers.arrival: the body's band at a swing's last knot."""

from dataclasses import replace

import numpy as np
import pytest

from brachio import ParamsError, RobotParams
from brachio.controllers.arrival import ArrivalPosture, BodyOffSwingArm, ShoulderUnderLine, StoppableArrival, add_arrival
from brachio.controllers.brachiate import BrachiateSettings
from brachio.controllers.nmpc import NMPC
from brachio.reroot import reroot_angles
from brachio.robot import Robot

ROBOT = Robot(RobotParams.paper())
X0 = np.array([-2.0, -2.0, 0.3, 0.5, 1.0, 2.0])


def _plan(width):
    nmpc = NMPC(ROBOT, replace(BrachiateSettings().nmpc, horizon=10, target=(1.0, 0.0)))
    add_arrival(nmpc.problem, width)
    return nmpc.solve(X0), nmpc


def test_the_row_is_the_bodys_absolute_angle_at_the_last_knot_with_its_gradient():
    term = ArrivalPosture(0.5)
    assert term.terminal and term.size == 1
    np.testing.assert_allclose([term.lower[0], term.upper[0]], [-np.pi / 2 - 0.5, -np.pi / 2 + 0.5])
    _, nmpc = _plan(0.5)
    data = nmpc.problem.rollout(X0, np.zeros((10, 2)), derivatives=True)
    rows, *_ = term.blocks(data)
    assert rows.shape == (1, 1)
    np.testing.assert_allclose(rows[0, 0], data.xs[-1][0] + data.xs[-1][2])


def test_a_narrow_band_moves_the_planned_arrival_into_it():
    """Unbounded the plan arrives with the body 0.52 rad off straight down; with w = 0.4 it arrives on the band's edge."""
    free, _ = _plan(None)
    bound, _ = _plan(0.4)
    deviation = lambda plan: plan.xs[-1][0] + plan.xs[-1][2] + np.pi / 2  # noqa: E731
    assert free.status == bound.status == "converged"
    assert abs(deviation(free)) > 0.5
    np.testing.assert_allclose(deviation(bound), -0.4, atol=1e-9)


@pytest.mark.parametrize("width", [0.0, -0.1, 2.0, float("nan"), True])
def test_a_width_outside_zero_to_half_pi_is_refused_by_name(width):
    with pytest.raises(ParamsError, match="arrival_width"):
        ArrivalPosture(width)


def test_the_stoppable_rows_are_where_each_motor_joint_would_stop_with_their_gradient():
    """r_i = θ_i + θ̇_i|θ̇_i|/(2a) at knot N for joints 2 and 3, bounds π − m; the Jacobian matches finite differences."""
    term = StoppableArrival(ROBOT, 0.05, 20.0)
    assert term.terminal and term.size == 2
    np.testing.assert_allclose(term.upper, np.pi - 0.05)
    nmpc = NMPC(ROBOT, replace(BrachiateSettings().nmpc, horizon=10, target=(1.0, 0.0)))
    data = nmpc.problem.rollout(X0, np.full((10, 2), 3.0), derivatives=True)
    rows = np.zeros((2, 1 + 6 + 2))
    term.fill(data, rows, 0, True)
    x = data.xs[-1]
    np.testing.assert_allclose(rows[:, 0], x[1:3] + x[4:6] * np.abs(x[4:6]) / 40.0)
    for i in range(6):
        step = np.zeros(6)
        step[i] = 1e-6
        plus, minus = x + step, x - step
        numeric = ((plus[1:3] + plus[4:6] * np.abs(plus[4:6]) / 40) - (minus[1:3] + minus[4:6] * np.abs(minus[4:6]) / 40)) / 2e-6
        np.testing.assert_allclose(rows[:, 1 + i], numeric, atol=1e-6)


def test_a_plan_with_the_stoppable_arrival_ends_where_its_motor_joints_can_stop():
    """Free, this plan ends with the body at −2.55 rad turning at −5.3 rad/s (it would stop past −π + m at 20 rad/s²);
    with the rows it ends where it can stop."""
    stops = []
    for deceleration in (None, 20.0):
        nmpc = NMPC(ROBOT, replace(BrachiateSettings().nmpc, horizon=20, target=(1.0, 0.0)))
        add_arrival(nmpc.problem, None, 0.05, deceleration)
        plan = nmpc.solve(X0)
        assert plan.status == "converged"
        x = plan.xs[-1]
        stops.append(x[1:3] + x[4:6] * np.abs(x[4:6]) / 40.0)
    assert stops[0][1] < -np.pi + 0.05 - 0.1
    assert np.all(np.abs(stops[1]) <= np.pi - 0.05 + 1e-7)


def test_the_body_row_is_the_next_roots_body_bound_itself():
    """m <= |θ3 − θ2| <= 2π − m holds exactly when the re-rooted body angle θ3' is within π − m, over a grid of poses."""
    term = BodyOffSwingArm(0.27)
    angles = np.linspace(-np.pi + 1e-9, np.pi - 1e-9, 181)
    theta2, theta3 = (a.ravel() for a in np.meshgrid(angles, angles))
    row = np.abs(theta3 - theta2)
    inside = (row >= term.lower[0]) & (row <= term.upper[0])
    rerooted = np.array([reroot_angles(np.array([-1.0, b, c]))[2] for b, c in zip(theta2, theta3)])
    margin = np.abs(np.abs(rerooted) - (np.pi - 0.27)) > 1e-9  # off the boundary, where rounding decides
    np.testing.assert_array_equal(inside[margin], (np.abs(rerooted) <= np.pi - 0.27)[margin])
    assert not inside.all() and inside.any()


def test_the_body_row_and_its_gradient_at_the_last_knot():
    """r = |θ3 − θ2| at knot N; its Jacobian matches finite differences on either side of θ3 = θ2."""
    term = BodyOffSwingArm(0.3)
    assert term.terminal and term.size == 1
    nmpc = NMPC(ROBOT, replace(BrachiateSettings().nmpc, horizon=10, target=(1.0, 0.0)))
    for torque in (3.0, -3.0):
        data = nmpc.problem.rollout(X0, np.full((10, 2), torque), derivatives=True)
        rows = np.zeros((1, 1 + 6 + 2))
        term.fill(data, rows, 0, True)
        x = data.xs[-1]
        np.testing.assert_allclose(rows[0, 0], abs(x[2] - x[1]))
        for i in range(6):
            step = np.zeros(6)
            step[i] = 1e-6
            numeric = (abs((x + step)[2] - (x + step)[1]) - abs((x - step)[2] - (x - step)[1])) / 2e-6
            np.testing.assert_allclose(rows[0, 1 + i], numeric, atol=1e-6)


@pytest.mark.parametrize("margin", [0.0, -0.1, 2.0, float("nan"), True])
def test_a_body_margin_outside_zero_to_half_pi_is_refused_by_name(margin):
    with pytest.raises(ParamsError, match="arrival_margin"):
        BodyOffSwingArm(margin)


def test_the_shoulder_row_is_the_grip_angle_at_the_last_knot_between_minus_pi_and_zero():
    """θ1 at knot N within [−π, 0] (the shoulder under the grip's line), gradient 1 at θ1; appended by add_arrival."""
    term = ShoulderUnderLine()
    assert term.terminal and term.size == 1 and (term.lower[0], term.upper[0]) == (-np.pi, 0.0)
    nmpc = NMPC(ROBOT, replace(BrachiateSettings().nmpc, horizon=10, target=(1.0, 0.0)))
    data = nmpc.problem.rollout(X0, np.full((10, 2), 3.0), derivatives=True)
    rows = np.full((1, 1 + 6 + 2), np.nan)
    term.fill(data, rows, 0, True)
    np.testing.assert_array_equal(rows[0], [data.xs[-1][0], 1, 0, 0, 0, 0, 0, 0, 0])
    add_arrival(nmpc.problem, None, shoulder=True)
    assert [c.name for c in nmpc.problem.constraints][-1] == "arrival_shoulder"
