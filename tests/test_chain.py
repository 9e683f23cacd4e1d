"""Tests of the default backend: the dual active-set method first, ProxSuite when it gives up."""

import numpy as np
import pytest
from qp_problems import assert_kkt, inactive_qp, random_qp

from brachio.controllers.qp import QP
from brachio.controllers.solvers import ChainSolver, ProxSuiteSolver, WarmStart


def test_qp_with_inactive_constraints_is_solved_by_its_unconstrained_minimiser():
    """Inactive constraints: the Cholesky solution, zero multipliers, no iteration, ProxSuite's z."""
    qp = inactive_qp(10)
    result = ChainSolver(eps_abs=1e-10).solve(qp)
    assert result.found and result.status == "solved" and result.iterations == 0
    assert result.extras["method"] == "unconstrained"
    np.testing.assert_array_equal(result.w, 0.0)
    np.testing.assert_array_equal(result.w_box, 0.0)
    assert result.dual_residual() < 1e-12 and result.primal_residual() == 0.0
    np.testing.assert_allclose(result.z, ProxSuiteSolver(eps_abs=1e-10).solve(qp).z, atol=1e-9)


@pytest.mark.parametrize("seed", [6, 13, 14])
def test_qp_with_active_constraints_is_solved_by_the_active_set_method_as_by_proxsuite(seed):
    """Active rows or bounds: the dual active-set method's z and multipliers, signs included, are ProxSuite's."""
    qp = random_qp(seed)
    result = ChainSolver(eps_abs=1e-10).solve(qp)
    assert result.found and result.extras["method"] == "active_set" and result.extras["active"] >= 1
    proxsuite = ProxSuiteSolver(eps_abs=1e-10).solve(qp)
    np.testing.assert_allclose(result.z, proxsuite.z, atol=1e-8)
    np.testing.assert_allclose(result.w, proxsuite.w, atol=1e-7)
    np.testing.assert_allclose(result.w_box, proxsuite.w_box, atol=1e-7)
    assert_kkt(result, 1e-12)


def test_more_active_constraints_than_the_limit_send_the_qp_and_the_next_one_to_proxsuite():
    """Past active_set_max the QP goes to ProxSuite; so does the next, until ProxSuite finds few enough active."""
    solver = ChainSolver(eps_abs=1e-10, active_set_max=1)
    crowded = random_qp(9)
    result = solver.solve(crowded)
    assert result.extras["method"] == "proxsuite" and np.count_nonzero(np.r_[result.w, result.w_box]) > 1
    assert_kkt(result, 1e-8)
    free = inactive_qp(11)
    assert solver.solve(free).extras["method"] == "proxsuite"  # predicted crowded: not tried
    assert solver.solve(free).extras["method"] == "unconstrained"  # ProxSuite found none active
    solver.solve(crowded)
    solver.reset()  # forgets the prediction
    assert solver.solve(free).extras["method"] == "unconstrained"


@pytest.mark.parametrize(
    "qp",
    [
        QP(H=np.zeros((2, 2)), g=np.array([1.0, -1.0]), lb=-np.ones(2), ub=np.ones(2)),  # an LP: H singular
        QP(H=np.eye(2), g=np.zeros(2), A=np.array([[1.0, 1.0]]), b=np.array([1.0])),  # equality rows
    ],
    ids=["singular-hessian", "equality-rows"],
)
def test_qp_outside_the_active_set_method_goes_to_proxsuite(qp):
    """A singular Hessian or equality rows are left to ProxSuite, which solves the QP."""
    result = ChainSolver(eps_abs=1e-10).solve(qp)
    assert result.extras["method"] == "proxsuite"
    assert_kkt(result, 1e-8)


def test_warm_started_qp_goes_to_proxsuite():
    """A QP given a dual guess is ProxSuite's, warm-started; the same QP cold is the active-set method's."""
    qp = random_qp(13)
    solver = ChainSolver(eps_abs=1e-10)
    assert solver.solve(qp).extras["method"] == "active_set"
    assert solver.solve(qp, WarmStart(w=np.zeros(qp.n_in))).extras["method"] == "proxsuite"


def test_one_sided_bounds_and_no_rows_take_the_unconstrained_shortcut_too():
    """A QP with only lower bounds, inactive, and no rows: the minimiser, with a zero multiplier per bound."""
    base = inactive_qp(12)
    qp = QP(H=base.H, g=base.g, lb=base.lb)
    result = ChainSolver().solve(qp)
    assert result.extras["method"] == "unconstrained" and result.w.shape == (0,)
    np.testing.assert_array_equal(result.w_box, np.zeros(qp.n))
    np.testing.assert_allclose(result.z, np.linalg.solve(qp.H, -qp.g), rtol=0, atol=1e-12)


def test_a_limit_set_on_the_chain_reaches_both_stages():
    """Setting eps_abs or max_iter on the chain sets it on the active-set stage and on ProxSuite."""
    solver = ChainSolver()
    solver.eps_abs, solver.max_iter = 1e-7, 17
    for stage in (solver.active_set, solver.proxsuite):
        assert (stage.eps_abs, stage.max_iter) == (1e-7, 17)
