"""Tests of the multiple-shooting points: free nodes, their defects, the restart at x0 and the shift between calls."""

import numpy as np
import pytest

from brachio import Robot
from brachio.controllers import NMPCSettings, build_problem
from brachio.controllers.plan import shift_controls
from brachio.controllers.shooting import ShootingData, at_nodes, restarted, shifted, stepped

ROBOT = Robot()
FIELDS = ("xs", "us", "X", "Xdot", "J", "dXdot_dq", "A", "B", "defects")


def _problem(integrator: str, horizon: int = 8):
    return build_problem(ROBOT, NMPCSettings(horizon=horizon, integrator=integrator, Q_terminal=(3.0, 1.0)))


def _start(seed: int, horizon: int = 8):
    rng = np.random.default_rng(seed)
    x0 = np.concatenate([rng.uniform(-2.5, 2.5, 3), rng.normal(0.0, 3.0, 3)])
    return rng, x0, rng.uniform(-25.0, 25.0, (horizon, 2))


def _assert_same_point(a, b, atol: float) -> None:
    for name in FIELDS:
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=0, atol=atol, err_msg=f"Wrong {name}.")


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_at_a_rollouts_states_the_point_has_no_defects_and_the_rollouts_qp(integrator):
    """Nodes equal to the rollout: zero defects, and the QP equals linearize_stages at the rollout to 1e-12."""
    problem = _problem(integrator)
    _, x0, us = _start(0)
    rollout = problem.rollout(x0, us, derivatives=True)
    point = at_nodes(problem, rollout.xs.copy(), us)
    assert np.max(np.abs(point.defects)) <= 1e-12
    lifted, single = problem.linearize_stages(point), problem.linearize_stages(problem.rollout(x0, us, derivatives=True))
    assert single.d is None and lifted.d is not None
    for name in ("A", "B", "Q", "M", "R", "q", "r", "Cx", "Cu", "l", "u", "lb", "ub"):
        np.testing.assert_allclose(getattr(lifted, name), getattr(single, name), rtol=0, atol=1e-12, err_msg=f"Wrong {name}.")
    np.testing.assert_array_equal(lifted.order, single.order)


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_each_step_starts_from_its_node(integrator):
    """Free nodes: d_j is the model's step from node j less node j + 1; A_j, B_j and the hand are those at the nodes."""
    problem = _problem(integrator)
    rng, x0, us = _start(1)
    nodes = problem.rollout(x0, us).xs + rng.normal(0.0, 0.2, (9, 6))
    nodes[0] = x0
    point = at_nodes(problem, nodes, us)
    step = ROBOT.euler_step_derivatives if integrator == "euler" else ROBOT.rk4_step_derivatives
    for j in range(8):
        x_next, A, B = step(nodes[j], us[j], problem.dt)
        np.testing.assert_allclose(point.defects[j], x_next - nodes[j + 1], rtol=0, atol=1e-12)
        np.testing.assert_allclose(point.A[j], A, rtol=0, atol=1e-12)
        np.testing.assert_allclose(point.B[j], B, rtol=0, atol=1e-12)
        hand, speed = ROBOT.end_effector_state(nodes[j + 1][:3], nodes[j + 1][3:])
        np.testing.assert_allclose(point.X[j], hand, rtol=0, atol=1e-12)
        np.testing.assert_allclose(point.Xdot[j], speed, rtol=0, atol=1e-12)


def test_restarting_at_the_measured_state_is_the_point_of_those_nodes():
    """restarted(point, x0) equals at_nodes with the first node replaced, to 1e-13: only the first step is recomputed."""
    problem = _problem("euler")
    rng, x0, us = _start(2)
    point = at_nodes(problem, problem.rollout(x0, us).xs + rng.normal(0.0, 0.1, (9, 6)), us)
    measured = x0 + rng.normal(0.0, 0.05, 6)
    nodes = point.xs.copy()
    nodes[0] = measured
    _assert_same_point(restarted(problem, point, measured), at_nodes(problem, nodes, us), 1e-13)


def test_the_shifted_point_is_that_of_the_shifted_nodes_with_the_tail_integrated():
    """shifted(point, 2): nodes, controls and derivatives advanced by two knots, the last two the model's steps
    from the last node under the last control (no defects there), equal to at_nodes of those nodes to 1e-13."""
    problem = _problem("euler")
    rng, x0, us = _start(3)
    point = at_nodes(problem, problem.rollout(x0, us).xs + rng.normal(0.0, 0.1, (9, 6)), us)
    moved = shifted(problem, point, 2)
    assert isinstance(moved, ShootingData)
    tail = problem.rollout(point.xs[-1], np.repeat(us[-1:], 2, axis=0)).xs[1:]
    nodes = np.concatenate([point.xs[2:], tail])
    _assert_same_point(moved, at_nodes(problem, nodes, shift_controls(us, 2)), 1e-13)
    np.testing.assert_array_equal(moved.defects[-2:], 0.0)
    assert shifted(problem, point, 8) is None


def test_a_step_moves_every_node_but_the_first():
    """stepped(point, dX, α, us): nodes 1..N move by α·dX, node 0 (the measured state) stays."""
    problem = _problem("euler")
    rng, x0, us = _start(4)
    point = at_nodes(problem, problem.rollout(x0, us).xs, us)
    dX = rng.normal(0.0, 0.1, (8, 6))
    moved = stepped(problem, point, dX, 0.5, us)
    np.testing.assert_array_equal(moved.xs[0], x0)
    np.testing.assert_allclose(moved.xs[1:], point.xs[1:] + 0.5 * dX, rtol=0, atol=1e-15)
