"""Specification of brachio.controllers.under_line: the swing hand's height bounded by the line's."""

from dataclasses import replace

import numpy as np
import pytest

from brachio import ParamsError, RobotParams
from brachio.controllers.brachiate import BrachiateSettings
from brachio.controllers.nmpc import NMPC
from brachio.controllers.arrival import add_arrival
from brachio.controllers.swing_ahead import limit_qps
from brachio.controllers.under_line import HandUnderLine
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

