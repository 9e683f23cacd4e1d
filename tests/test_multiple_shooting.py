"""Tests of the multiple-shooting linearisation: the same rows, free rows and violations as the condensed one."""

import numpy as np
from horizon_reference import HandPlusTorque

from brachio import Robot
from brachio.controllers import NMPCSettings, build_problem

ROBOT = Robot()


def test_free_rows_and_violations_are_the_condensed_ones():
    """linearize_stages flags the same free rows (the Euler angles at knot 1) and the same violations as linearize."""
    problem = build_problem(ROBOT, NMPCSettings(horizon=6))
    x0 = np.array([-np.pi, 0.0, np.pi / 2, 25.0, -25.0, 0.0])  # speeds beyond their limits
    us = np.full((6, 2), 30.0)
    condensed = problem.rollout(x0, us, derivatives=True)
    problem.linearize(condensed)
    stages = problem.rollout(x0, us, derivatives=True)
    problem.linearize_stages(stages)
    assert condensed.free_rows.any()
    np.testing.assert_array_equal(stages.free_rows, condensed.free_rows)
    np.testing.assert_array_equal(stages.violation, condensed.violation)


def test_a_new_term_of_state_and_control_gives_the_same_qp():
    """With a new cost term of state and control (M ≠ 0), the stage blocks condense to linearize's QP."""
    problem = build_problem(ROBOT, NMPCSettings(horizon=5, Q_terminal=2.0))
    problem.costs[0] = HandPlusTorque((5.0, 15.0))
    rng = np.random.default_rng(4)
    x0 = np.concatenate([rng.uniform(-2.0, 2.0, 3), rng.normal(0.0, 1.0, 3)])
    us = rng.uniform(-10.0, 10.0, (5, 2))
    qp = problem.linearize(problem.rollout(x0, us, derivatives=True))
    dense = problem.linearize_stages(problem.rollout(x0, us, derivatives=True)).to_condensed()
    np.testing.assert_allclose(dense.H, qp.H, rtol=0, atol=1e-12 * np.abs(qp.H).max(), err_msg="Wrong H.")
    np.testing.assert_allclose(dense.g, qp.g, rtol=0, atol=1e-12, err_msg="Wrong g.")
    np.testing.assert_allclose(dense.C, qp.C, rtol=0, atol=1e-14, err_msg="Wrong C.")
