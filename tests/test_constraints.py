"""Tests of the constraints of eq. (8)–(9) and of the speed limit."""

import numpy as np
import pytest

from brachio import ParamsError, Robot
from brachio.controllers import JointPositionLimit, JointVelocityLimit, NMPCSettings, TorqueLimit, build_problem

ROBOT = Robot()


def _data(seed: int = 0, horizon: int = 3):
    rng = np.random.default_rng(seed)
    problem = build_problem(ROBOT, NMPCSettings(horizon=horizon))
    x0 = np.concatenate([rng.uniform(-4, 4, 3), rng.normal(0, 15, 3)])
    data = problem.rollout(x0, rng.normal(0, 40, (horizon, 2)))
    problem.linearize(data)
    return data


def test_violation_is_the_distance_outside_the_bounds():
    """Each row's violation is max(c − u, l − c, 0) of the rollout's angles and speeds."""
    data = _data()
    limit = JointPositionLimit(ROBOT.q_lower, ROBOT.q_upper)
    q = data.xs[1:, :3]
    np.testing.assert_allclose(limit.violation(data), np.maximum(np.abs(q) - np.pi, 0.0))
    speed = JointVelocityLimit(ROBOT.v_max)
    v = data.xs[1:, 3:]
    np.testing.assert_allclose(speed.violation(data), np.maximum(np.abs(v) - 20.0, 0.0))
    torque = TorqueLimit(30.0)
    np.testing.assert_allclose(torque.violation(data), np.maximum(np.abs(data.us) - 30.0, 0.0))


def test_rows_are_the_sensitivities_of_the_bounded_coordinates():
    """The speed limit's QP rows are the velocity rows of ∂x_j/∂z, with bounds ±v_max − v_j."""
    data = _data(1)
    problem = build_problem(ROBOT, NMPCSettings(horizon=data.horizon))
    problem.constraints = [JointVelocityLimit(ROBOT.v_max)]
    qp = problem.linearize(data)
    C, l, u = qp.C, qp.l, qp.u
    np.testing.assert_allclose(C, data.sensitivity[:, 3:, :].reshape(-1, data.us.size))
    np.testing.assert_allclose(u, (20.0 - data.xs[1:, 3:]).reshape(-1))
    np.testing.assert_allclose(l, (-20.0 - data.xs[1:, 3:]).reshape(-1))


def test_unbounded_coordinates_make_no_rows():
    """Joints without angle bounds get no rows."""
    limit = JointPositionLimit([-1.0, -np.inf, -2.0], [1.0, np.inf, 2.0])
    assert limit.rows.tolist() == [0, 2]
    np.testing.assert_array_equal(limit.upper, [1.0, 2.0])


@pytest.mark.parametrize("make", [lambda: TorqueLimit(-1.0), lambda: JointVelocityLimit([1.0, 0.0, 1.0])])
def test_non_positive_bounds_are_refused(make):
    """A non-positive torque or speed bound raises ParamsError."""
    with pytest.raises(ParamsError):
        make()


def test_crossed_angle_bounds_are_refused():
    """A lower angle bound above the upper raises ParamsError naming the bound."""
    with pytest.raises(ParamsError, match="joint_position.lower"):
        JointPositionLimit([1.0, 0.0, 0.0], [0.0, 1.0, 1.0])
