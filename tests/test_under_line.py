"""Specification of brachio.controllers.under_line: the swing hand's height bounded by the line's."""

from dataclasses import replace

import numpy as np
import pytest

from brachio import ParamsError, RobotParams
from brachio.controllers.brachiate import BrachiateSettings
from brachio.controllers.nmpc import NMPC
from brachio.controllers.arrival import add_arrival
from brachio.controllers.swing_ahead import limit_qps
from brachio.controllers.under_line import HandUnderLine, support_length
from brachio.robot import Robot

ROBOT = Robot(RobotParams.paper())
X0 = np.array([-2.0, -2.0, 0.3, 0.5, 1.0, 2.0])


def _data(horizon=10):
    nmpc = NMPC(ROBOT, replace(BrachiateSettings().nmpc, horizon=horizon, target=(1.0, 0.0)))
    return nmpc, nmpc.problem.rollout(X0, np.full((horizon, 2), 3.0), derivatives=True)


def test_the_rows_are_the_hands_height_after_the_first_knots_with_its_gradient_in_the_angles():
    """Knots 1..s: the constant 1, no gradient; after: h − y_j with its gradient minus the hand Jacobian's second row."""
    term = HandUnderLine(0.01, skip=3)
    assert not term.terminal and term.size == 1 and term.lower[0] == 0.0 and term.upper[0] == np.inf
    _, data = _data()
    rows = np.full((10, 1 + 6 + 2), np.nan)
    term.fill(data, rows, 0, True)
    np.testing.assert_allclose(rows[:3, 0], 1.0)
    np.testing.assert_array_equal(rows[:3, 1:], 0.0)
    for j in (3, 9):  # knot j + 1
        np.testing.assert_allclose(rows[j, 0], 0.01 - ROBOT.end_effector(data.xs[j + 1][:3])[1], atol=1e-12)
        step, q = 1e-7, data.xs[j + 1][:3]
        numeric = [(ROBOT.end_effector(q - step * e)[1] - ROBOT.end_effector(q + step * e)[1]) / (2 * step) for e in np.eye(3)]
        np.testing.assert_allclose(rows[j, 1:4], numeric, atol=1e-7)
        np.testing.assert_array_equal(rows[j, 4:], 0.0)  # no θ̇ or u
    values = np.full((10, 1 + 6 + 2), np.nan)
    term.fill(data, values, 0, False)
    np.testing.assert_array_equal(values[:, 0], rows[:, 0])


def test_the_shoulder_rows_are_the_shoulders_height_under_the_line_with_its_gradient():
    """With ``shoulder`` = l1, a second row a knot: h − y_shoulder (the joint2 frame's height) and −∂y/∂θ by differences."""
    l1 = support_length(ROBOT)
    assert l1 == pytest.approx(RobotParams.paper().links[0].length)
    term = HandUnderLine(0.02, skip=2, shoulder=l1)
    assert term.size == 2 and term.lower.shape == (2,)
    _, data = _data()
    rows = np.full((20, 9), np.nan)
    term.fill(data, rows, 0, True)
    rows = rows.reshape(10, 2, 9)
    np.testing.assert_array_equal(rows[:2, :, 0], 1.0)
    np.testing.assert_array_equal(rows[:2, :, 1:], 0.0)
    hand = np.full((10, 9), np.nan)
    HandUnderLine(0.02, skip=2).fill(data, hand, 0, True)
    np.testing.assert_array_equal(rows[:, 0, :], hand)  # the hand's rows as without the shoulder
    for j in (2, 9):
        q = data.xs[j + 1][:3]
        np.testing.assert_allclose(rows[j, 1, 0], 0.02 - ROBOT.frame_position(q, "joint2")[1], atol=1e-12)
        step = 1e-7
        numeric = [(ROBOT.frame_position(q - step * e, "joint2")[1] - ROBOT.frame_position(q + step * e, "joint2")[1]) / (2 * step)
                   for e in np.eye(3)]  # fmt: skip
        np.testing.assert_allclose(rows[j, 1, 1:4], numeric, atol=1e-7)
        np.testing.assert_array_equal(rows[j, 1, 4:], 0.0)


def test_the_depth_ramps_from_the_swings_start_and_to_its_arrival_and_lowers_the_bound():
    """d_j = depth · min(a, T − a)/ramp in [0, 1] at the swing's knot a = elapsed + j; the rows are h − d_j − y_j."""
    term = HandUnderLine(0.0, skip=0, depth=0.1, ramp=4, elapsed=2)
    depths = term.depths(10)  # knots a = 3..12 of a swing of T = 12
    np.testing.assert_allclose(depths, 0.1 * np.array([0.75, 1, 1, 1, 1, 1, 0.75, 0.5, 0.25, 0.0]), atol=1e-15)
    assert depths[0] == pytest.approx(0.075) and depths[-1] == 0.0 and depths[4] == pytest.approx(0.1)
    _, data = _data()
    rows, flat = np.zeros((10, 9)), np.zeros((10, 9))
    term.fill(data, rows, 0, False)
    HandUnderLine(0.0, skip=0).fill(data, flat, 0, False)
    np.testing.assert_allclose(flat[:, 0] - rows[:, 0], depths, atol=1e-15)


def test_with_grasps_the_depth_is_windowed_round_them_and_the_gradient_follows_the_hands_x():
    """Rows h − d_j Σ exp(−((x_j − g)/σ)²) − y_j; their θ-gradient checked by differences of the whole row."""
    grasps, width = np.array([0.3, 1.0]), 0.2
    term = HandUnderLine(0.0, skip=1, depth=0.1, ramp=2, grasps=grasps, width=width)
    window, slope = term.windows(np.array([0.3, 0.65, 5.0]))
    np.testing.assert_allclose(window, [1 + np.exp(-(0.7 / width) ** 2), 2 * np.exp(-(0.35 / width) ** 2), 0.0], atol=1e-15)
    assert slope[1] == pytest.approx(0.0, abs=1e-12) and slope[2] == pytest.approx(0.0, abs=1e-100)
    _, data = _data()
    rows = np.full((10, 9), np.nan)
    term.fill(data, rows, 0, True)
    depths = term.depths(10)

    def row(q):
        hand = ROBOT.end_effector(q)
        return -depths[j] * np.exp(-(((hand[0] - grasps) / width) ** 2)).sum() - hand[1]

    for j in (1, 4, 9):
        q, step = data.xs[j + 1][:3], 1e-7
        assert rows[j, 0] == pytest.approx(row(q), abs=1e-12)
        numeric = [(row(q + step * e) - row(q - step * e)) / (2 * step) for e in np.eye(3)]
        np.testing.assert_allclose(rows[j, 1:4], numeric, atol=1e-6)


def test_a_plan_with_the_bound_keeps_the_hand_under_the_line_where_one_without_goes_over():
    """From the catch state where the whole-swing plan went 0.55 m over the line (line-irregular seed 1, docs/line.md)."""
    x0 = np.array([-2.374, -1.539, -0.498, 0.104, -0.31, -0.249])
    heights, settings = [], BrachiateSettings()
    for bound in (False, True):
        nmpc = NMPC(ROBOT, replace(settings.nmpc, horizon=50, max_iterations=30, target=(0.8638, 0.0)))
        limit_qps(nmpc, settings.qp_max_iter, settings.active_set_max)
        add_arrival(nmpc.problem, settings.arrival_width, settings.nmpc.q_margin, settings.recover_deceleration)
        if bound:
            nmpc.problem.constraints.append(HandUnderLine(0.0, 3))
        heights.append(nmpc.solve(x0).X[3:, 1].max())
    assert heights[0] > 0.3 and heights[1] < 0.02  # 30 SQP iterations, not converged: within the capture radius of it


@pytest.mark.parametrize(("field", "height", "skip"), [("height", float("nan"), 3), ("height", True, 3), ("skip", 0.0, -1), ("skip", 0.0, 1.5)])
def test_a_bad_height_or_skip_is_refused_by_name(field, height, skip):
    with pytest.raises(ParamsError, match=f"hand_under_line.{field}"):
        HandUnderLine(height, skip)


@pytest.mark.parametrize(("field", "kwargs"), [("depth", {"depth": -0.1}), ("depth", {"depth": float("inf")}), ("ramp", {"ramp": 0}),
                                               ("elapsed", {"elapsed": -1}), ("shoulder", {"shoulder": 0.0}),
                                               ("grasps", {"grasps": [0.0, float("nan")]}), ("width", {"width": 0.0})])  # fmt: skip
def test_a_bad_depth_ramp_or_elapsed_is_refused_by_name(field, kwargs):
    with pytest.raises(ParamsError, match=f"hand_under_line.{field}"):
        HandUnderLine(0.0, 3, **kwargs)



def test_the_bound_held_at_a_grasp_has_its_shoulder_and_the_other_grasps_in_the_grip_frame():
    """held_at: the shoulder row at the robot's support length when asked, the windows round every grasp but the held one."""
    from brachio.line import Line

    line = Line((0.0, 1.0, 2.1, 2.9))
    bound = HandUnderLine.held_at(ROBOT, line, 1, 1.0, 0.01, 3, 0.1, 15, 4, True, 0.2)
    assert (bound.height, bound.skip, bound.depth, bound.ramp, bound.elapsed, bound.width) == (0.01, 3, 0.1, 15, 4, 0.2)
    assert bound.shoulder == support_length(ROBOT) and bound.size == 2
    np.testing.assert_allclose(bound.grasps, [-1.0, 1.1, 1.9], rtol=0, atol=1e-15)
    plain = HandUnderLine.held_at(ROBOT, line, 1, 1.0, 0.0, 3, 0.1, 15, 0, False, None)
    assert plain.shoulder is None and plain.grasps is None and plain.size == 1 and plain.width == 1.0
