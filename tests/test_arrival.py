"""Specification of brachio.controllers.arrival: the body's band at a swing's last knot."""

from dataclasses import replace

import numpy as np
import pytest

from brachio import ParamsError, RobotParams
from brachio.controllers.arrival import ArrivalPosture, add_arrival
from brachio.controllers.brachiate import BrachiateSettings
from brachio.controllers.nmpc import NMPC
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
