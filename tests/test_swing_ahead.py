"""Specification of brachio.controllers.swing_ahead: the next swing's plan and the swing QPs' limits."""

import numpy as np

from brachio import RobotParams
from brachio.controllers.brachiate import BrachiateSettings
from brachio.controllers.nmpc import NMPC
from brachio.controllers.soft import QP_ITERATION_LIMITS
from brachio.controllers.swing_ahead import BACKOFF, SwingAhead, limit_qps, near_obstacles
from brachio.exceptions import SolveFailed
from brachio.line import Line, Sphere
from brachio.robot import Robot
from brachio.controllers.recovery import posture_guess
from brachio.travel import hanging_pose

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


def test_a_failed_refinement_backs_off_and_a_second_failure_in_a_row_restarts_the_plan_cold():
    """After the n-th failure in a row the next min(n, BACKOFF) refinements are skipped; after two, the plan is dropped."""
    settings = BrachiateSettings()
    arrival = np.array([-np.pi / 3, 2 * np.pi / 3, -np.pi / 6, 0.0, 0.0, 0.0])
    ahead = SwingAhead(LINE, settings.nmpc, settings.knots, settings.qp_max_iter, settings.active_set_max)
    ahead.refine(ROBOT, arrival, 2)
    assert ahead.us is not None and ahead.iterations == 1
    solve, calls = ahead.nmpc.solve, []

    def failing(*args, **kwargs):
        calls.append(1)
        raise SolveFailed("QP not solved: primal_infeasible")

    ahead.nmpc.solve = failing
    pattern = []
    for _ in range(1 + 1 + 1 + 2 + 1):
        before = len(calls)
        ahead.refine(ROBOT, arrival, 2)
        pattern.append(len(calls) - before)
    assert pattern == [1, 0, 1, 0, 0, 1]  # fail, wait 1, fail, wait 2, fail
    assert ahead.failures == 3 and ahead.failed == 3 and ahead.skipped == 3 and ahead.us is None
    assert BACKOFF >= 2
    ahead.nmpc.solve = solve
    for _ in range(3):
        ahead.refine(ROBOT, arrival, 2)  # the wait of 3, then a success from zero torques
    ahead.refine(ROBOT, arrival, 2)
    assert ahead.failures == 0 and ahead.us is not None


def test_the_spheres_near_are_those_the_body_can_reach_in_the_grips_frame():
    """Table 1's body (1.5 m) hangs from the shoulder 1 m from the grip: with 3 cm capsules a point of the robot
    reaches 2.53 m. A 0.3 m sphere 2.7 m ahead is near (the arms' 2 m would miss it), one 2.9 m ahead is not;
    the near one is given in the grip's frame."""
    robot = Robot(RobotParams.paper())
    line = Line((0.0, 1.0, 2.0, 4.0), obstacles=(Sphere(3.2, 0.0, 0.3), Sphere(7.4, 0.0, 0.3)))
    (near,) = near_obstacles(line, np.array([0.5, 0.0]), robot)
    assert (near.x, near.y, near.radius) == (2.7, 0.0, 0.3)
    assert near_obstacles(line, np.array([0.3, 0.0]), robot) == ()


def test_with_a_posture_the_plan_starts_from_the_posture_guess_and_restarts_from_zero_torques():
    """The first SQP iteration starts from the arms' V at the target (posture_guess on the predicted catch);
    after two failed refinements in a row the plan restarts from zero torques, not from the posture again."""
    settings = BrachiateSettings()
    arrival = np.array([-np.pi / 3, 2 * np.pi / 3, -np.pi / 6, 0.0, 0.0, 0.0])
    gains = (settings.recover_stiffness, settings.recover_gain)
    ahead = SwingAhead(LINE, settings.nmpc, settings.knots, settings.qp_max_iter, settings.active_set_max, posture=gains)
    ahead.refine(ROBOT, arrival, 2)  # builds the NMPC
    solve, starts = ahead.nmpc.solve, []

    def recording(x0, us, **kwargs):
        starts.append(None if us is None else np.array(us))
        return solve(x0, us, **kwargs)

    expected = posture_guess(ROBOT, ahead.x0, hanging_pose(ROBOT.params, (1.0, 0.0)), settings.knots, settings.nmpc.dt, *gains)
    ahead.forget()
    ahead.nmpc.solve = recording
    ahead.refine(ROBOT, arrival, 2)
    np.testing.assert_array_equal(starts[0], expected)
    ahead.us, ahead.failures = None, 2  # as after two failed refinements in a row
    ahead.refine(ROBOT, arrival, 2)
    assert starts[1] is None  # zero torques
