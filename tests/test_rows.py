"""The built-in terms' compiled rows (controllers.rows): each kind's definition, and one call for many terms."""

import numpy as np
import pytest

from brachio import ParamsError, Robot
from brachio.controllers import (
    HandPositionCost,
    HandVelocityCost,
    JointPositionLimit,
    JointVelocityLimit,
    NMPCSettings,
    TorqueCost,
    build_problem,
)
from brachio.controllers.rows import Group
from brachio.controllers.terms import Layout, evaluate

ROBOT = Robot()
N = 4


def _data(derivatives: bool, seed: int = 1):
    rng = np.random.default_rng(seed)
    problem = build_problem(ROBOT, NMPCSettings(horizon=N))
    x0 = np.concatenate([rng.uniform(-2, 2, 3), rng.normal(size=3)])
    return problem.rollout(x0, rng.normal(size=(N, 2)), derivatives=derivatives)


def test_each_kind_writes_its_definition():
    """Position X_j − t with [J, 0, 0]; velocity Ẋ_j with [∂Ẋ/∂θ, J, 0]; controls u_{j−1} with [0, 0, I]; states x_j[c] with e_c."""
    data = _data(True)
    target = np.array([0.4, -0.2])
    zeros_u = np.zeros((N, 2, 2))
    r, jx, ju = HandPositionCost(1.0, target).blocks(data)
    np.testing.assert_array_equal(r, data.X - target)
    np.testing.assert_array_equal(jx, np.concatenate([data.J, np.zeros((N, 2, 3))], axis=2))
    np.testing.assert_array_equal(ju, zeros_u)
    r, jx, ju = HandVelocityCost(1.0).blocks(data)
    np.testing.assert_array_equal(r, data.Xdot)
    np.testing.assert_array_equal(jx, np.concatenate([data.dXdot_dq, data.J], axis=2))
    r, jx, ju = TorqueCost(1.0).blocks(data)
    np.testing.assert_array_equal(r, data.us)
    np.testing.assert_array_equal(ju, np.broadcast_to(np.eye(2), (N, 2, 2)))
    np.testing.assert_array_equal(jx, np.zeros((N, 2, 6)))
    limit = JointVelocityLimit([1.0, np.inf, 2.0])  # the unbounded speed has no row
    r, jx, ju = limit.blocks(data)
    np.testing.assert_array_equal(r, data.xs[1:, [3, 5]])
    expected = np.zeros((N, 2, 6))
    expected[:, 0, 3] = expected[:, 1, 5] = 1.0
    np.testing.assert_array_equal(jx, expected)


def test_terminal_terms_cover_the_last_knot():
    data = _data(True)
    r, jx, _ = HandPositionCost(1.0, (0.1, 0.0), terminal=True).blocks(data)
    np.testing.assert_array_equal(r, data.X[-1:] - [0.1, 0.0])
    np.testing.assert_array_equal(jx[0, :, :3], data.J[-1])


@pytest.mark.parametrize("derivatives", [True, False])
def test_one_call_fills_the_same_rows_as_each_term_alone(derivatives):
    """A layout's group of compiled terms (one call) writes exactly what each term's own fill writes."""
    data = _data(derivatives, seed=2)
    costs = [HandPositionCost(2.0, (0.3, 0.1)), HandVelocityCost(0.5), TorqueCost(0.1), HandPositionCost(1.0, terminal=True)]
    constraints = [JointPositionLimit([-3.0] * 3, [3.0] * 3), JointVelocityLimit([5.0] * 3)]
    layout = Layout.of(costs, constraints, N, 6, 2)
    assert not layout.fills  # every built-in term is in the one group
    Y = evaluate(layout, data)
    columns = slice(None) if derivatives else slice(0, 1)
    for term, start in zip(costs + constraints, layout.index[0]):
        alone = np.full((term.knots(N) * term.size, 9), np.nan)
        term.fill(data, alone, 0, derivatives)
        np.testing.assert_array_equal(Y[start : start + alone.shape[0], columns], alone[:, columns], err_msg=term.name)


def test_costs_only_leaves_the_constraint_rows():
    data = _data(False)
    layout = Layout.of([TorqueCost(1.0)], [JointVelocityLimit([5.0] * 3)], N, 6, 2)
    Y = evaluate(layout, data, costs_only=True)
    np.testing.assert_array_equal(Y[: 2 * N, 0], data.us.reshape(-1))


def test_a_frame_the_rollouts_do_not_carry_is_refused():
    class ElbowPosition(HandPositionCost):
        frame = "elbow"

    with pytest.raises(ParamsError, match="elbow"):
        Group.of([ElbowPosition(1.0)], [0], [0])
