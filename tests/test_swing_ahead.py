"""Specification of brachio.controllers.swing_ahead: the next swing's plan and the swing QPs' limits."""

import numpy as np

from brachio import RobotParams
from brachio.controllers.brachiate import BrachiateSettings
from brachio.controllers.nmpc import NMPC
from brachio.controllers.soft import QP_ITERATION_LIMITS
from brachio.controllers.swing_ahead import SwingAhead, limit_qps
from brachio.line import Line
from brachio.robot import Robot

LINE = Line.regular(1.0, 4)
ROBOT = Robot(RobotParams.paper())


def test_limit_qps_lets_the_active_set_method_take_many_active_constraints_and_bounds_proxsuite():
    """The chain's active-set stage takes up to active_set_max; ProxSuite gets bounded inner iterations and no cold retry."""
    nmpc = NMPC(ROBOT, BrachiateSettings().nmpc)
    assert nmpc.solver.active_set.max_active == 10  # the chain's default
    limit_qps(nmpc, 100, 64)
    assert nmpc.solver.active_set.max_active == 64
    assert nmpc.solver.proxsuite.max_iter == 100 and nmpc.solver.active_set.max_iter == 4 * 64 + 8
    assert nmpc.solver.proxsuite.max_iter_in == QP_ITERATION_LIMITS[1]
    assert not nmpc.solver.proxsuite.retry_cold and not nmpc.solver.proxsuite.infeasibility_solving


def test_without_a_deadline_each_refine_is_one_sqp_iteration_and_the_same_every_time():
    """Untimed, refine adds one SQP iteration from the predicted catch; two planners given the same calls agree exactly."""
    settings = BrachiateSettings()
    arrival = np.array([-np.pi / 3, 2 * np.pi / 3, -np.pi / 6, 0.0, 0.0, 0.0])  # the hand on grasp 2, 1 m ahead
    plans = []
    for _ in range(2):
        ahead = SwingAhead(LINE, settings.nmpc, settings.knots, settings.qp_max_iter, settings.active_set_max)
        for k in range(3):
            ahead.refine(ROBOT, arrival, 2)
            assert ahead.iterations == k + 1 and ahead.grasp == 3
        plans.append(ahead.us.copy())
    np.testing.assert_array_equal(plans[0], plans[1])
