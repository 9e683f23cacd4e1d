"""The horizon's block array (controllers.terms): laid out once, evaluated once per point, its cost."""

import numpy as np
import pytest
from horizon_reference import HandPlusTorque

from brachio import Robot
from brachio.controllers import HandPositionCost, JointVelocityLimit, NMPCSettings, TorqueCost, build_problem
from brachio.controllers.condensing import cost_value
from brachio.controllers.terms import Layout, evaluate

ROBOT = Robot()
N = 4


def _data(derivatives: bool):
    rng = np.random.default_rng(5)
    problem = build_problem(ROBOT, NMPCSettings(horizon=N))
    x0 = np.concatenate([rng.uniform(-2, 2, 3), rng.normal(size=3)])
    return problem.rollout(x0, rng.normal(size=(N, 2)), derivatives=derivatives)


def _expected_cost(costs, data) -> float:
    return sum(term.value(data) for term in costs)


@pytest.mark.parametrize("derivatives", [True, False])
@pytest.mark.parametrize("with_new_term", [False, True])
def test_the_cost_is_the_sum_of_the_terms_values(derivatives, with_new_term):
    """One compiled call for the compiled terms, the other terms' own fills: Φ of the rows is the sum of the values."""
    data = _data(derivatives)
    costs = [HandPositionCost(np.diag([5.0, 15.0]), (0.2, -0.1)), TorqueCost(0.01)]
    if with_new_term:
        costs.append(HandPlusTorque(0.3))
    layout = Layout.of(costs, [JointVelocityLimit([5.0] * 3)], N, 6, 2)
    assert bool(layout.fills) == with_new_term
    value = cost_value(layout.index, layout.n_costs, layout.L, evaluate(layout, data, costs_only=not derivatives))
    assert value == pytest.approx(_expected_cost(costs, data), rel=1e-13)


def test_a_point_is_evaluated_once_and_the_rows_kept():
    data = _data(True)
    layout = Layout.of([TorqueCost(1.0)], [JointVelocityLimit([5.0] * 3)], N, 6, 2)
    Y = evaluate(layout, data)
    assert data.blocks[3] is Y and evaluate(layout, data) is Y  # the rows, Jacobians and constraints included, serve the cost and the QP
    assert np.all(Y[2 * N :, 0] == data.xs[1:, 3:].reshape(-1))


def test_rows_of_costs_only_are_completed_when_the_constraints_are_asked_for():
    data = _data(False)
    layout = Layout.of([TorqueCost(1.0)], [JointVelocityLimit([5.0] * 3)], N, 6, 2)
    first = evaluate(layout, data, costs_only=True)
    Y = evaluate(layout, data)
    assert Y is not first
    np.testing.assert_array_equal(Y[2 * N :, 0], data.xs[1:, 3:].reshape(-1))
