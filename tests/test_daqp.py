"""Tests of the DAQP backend's own parts: the bounds' layout, the multipliers' signs and the warm start."""

import numpy as np
import pytest
from qp_problems import assert_kkt, random_qp

pytest.importorskip("daqp")

from brachio.controllers.solvers import ActiveSetSolver, WarmStart  # noqa: E402
from brachio.controllers.solvers.daqp import DAQPSolver  # noqa: E402


def test_solution_and_multipliers_are_the_active_set_methods():
    """On a QP with an active bound and active rows, z, w and w_box equal the hand-written method's, signs included."""
    qp = random_qp(6)
    result = DAQPSolver(eps_abs=1e-10).solve(qp)
    exact = ActiveSetSolver(eps_abs=1e-10).solve(qp)
    assert_kkt(result, 1e-10)
    for name in ("z", "w", "w_box"):
        np.testing.assert_allclose(getattr(result, name), getattr(exact, name), rtol=0, atol=1e-10)


def test_warm_start_from_the_solution_takes_no_more_iterations():
    """Started from its own solution and multipliers, the same QP takes at most as many iterations, to the same z."""
    qp = random_qp(13)
    solver = DAQPSolver(eps_abs=1e-10)
    cold = solver.solve(qp)
    warm = solver.solve(qp, WarmStart(z=cold.z, w=cold.w, w_box=cold.w_box))
    assert warm.found and warm.iterations <= cold.iterations
    np.testing.assert_allclose(warm.z, cold.z, rtol=0, atol=1e-10)
