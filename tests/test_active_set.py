"""Tests of the dual active-set method (Goldfarb–Idnani): exact solutions, and where it gives up."""

import numpy as np
import pytest
from qp_problems import assert_kkt, equality_qp
from qp_problems import random_qp as _qp

from brachio.controllers.qp import QP, QPResult
from brachio.controllers.solvers import ActiveSetSolver, ProxSuiteSolver, WarmStart
from brachio.controllers.solvers.active_set import (
    STATUS,
    backward,
    cholesky,
    dual_active_set,
    forward,
)


def _solve(qp: QP, max_active: int = 20, eps: float = 1e-9, max_steps: int = 1000):
    n, m = qp.n, qp.n_in
    z, w, w_box, L = np.empty(n), np.empty(m), np.empty(n), np.empty((n, n))
    status, steps, active = dual_active_set(
        qp.H, qp.g, qp.C, qp.l, qp.u, qp.lb, qp.ub, max_active, max_steps, eps, L, z, w, w_box
    )
    return STATUS[status], steps, active, QPResult(qp, True, z=z, w=w, w_box=w_box)


def test_cholesky_and_triangular_solves_invert_a_positive_definite_matrix():
    """L Lᵀ = H, and forward then backward solves give H⁻¹b."""
    qp = _qp(0, 7, 1)
    L = np.zeros((7, 7))
    assert cholesky(qp.H, L)
    np.testing.assert_allclose(np.tril(L) @ np.tril(L).T, qp.H, rtol=0, atol=1e-12)
    b = np.arange(7.0)
    x = np.empty(7)
    forward(L, b, x)
    backward(L, x, x)
    np.testing.assert_allclose(qp.H @ x, b, atol=1e-10)


@pytest.mark.parametrize("seed", range(40))
def test_random_qps_are_solved_exactly_and_as_by_proxsuite(seed):
    """Random QPs with rows and bounds: KKT to 1e-11, and ProxSuite's solution and multipliers."""
    rng = np.random.default_rng(1000 + seed)
    qp = _qp(seed, n=int(rng.integers(2, 12)), m=int(rng.integers(0, 16)))
    status, steps, active, result = _solve(qp)
    assert status == "solved"
    assert active == np.count_nonzero(np.r_[result.w, result.w_box]) and steps >= active
    assert_kkt(result, 1e-11)
    reference = ProxSuiteSolver(eps_abs=1e-11).solve(qp)
    np.testing.assert_allclose(result.z, reference.z, atol=1e-7)
    np.testing.assert_allclose(np.r_[result.w, result.w_box], np.r_[reference.w, reference.w_box], atol=1e-6)


def test_some_random_qps_need_a_constraint_dropped_on_the_way():
    """Steps beyond the adds are drops (a multiplier that reached zero): the method is not add-only."""
    drops = []
    for seed in range(40):
        rng = np.random.default_rng(1000 + seed)
        qp = _qp(seed, n=int(rng.integers(2, 12)), m=int(rng.integers(0, 16)))
        status, steps, active, *_ = _solve(qp)
        assert status == "solved"
        drops.append((steps - active) // 2)
    assert max(drops) >= 1


def test_unconstrained_minimiser_is_returned_when_no_constraint_is_violated():
    """Wide bounds: no step, zero multipliers, z = −H⁻¹g."""
    qp = _qp(3, 5, 4, width=1e3)
    qp = QP(H=qp.H, g=qp.g, C=qp.C, l=qp.l, u=qp.u, lb=np.full(5, -1e3), ub=np.full(5, 1e3))
    status, steps, active, result = _solve(qp, max_active=0)
    assert (status, steps, active) == ("solved", 0, 0)
    np.testing.assert_allclose(result.z, np.linalg.solve(qp.H, -qp.g), atol=1e-12)
    assert not result.w.any() and not result.w_box.any()


def test_more_active_constraints_than_allowed_give_up():
    """A QP that needs more active constraints than max_active is left to the caller."""
    qp = _qp(9, 6, 8)
    assert _solve(qp)[2] >= 2
    assert _solve(qp, max_active=1)[0] == "too_many_active"


def test_infeasible_rows_give_up_without_a_step():
    """z ≥ 1 and z ≤ −1: no step satisfies the second row once the first is active."""
    C = np.array([[1.0], [1.0]])
    qp = QP(
        H=np.eye(1),
        g=np.zeros(1),
        C=C,
        l=np.array([1.0, -np.inf]),
        u=np.array([np.inf, -1.0]),
        lb=np.full(1, -5.0),
        ub=np.full(1, 5.0),
    )
    assert _solve(qp)[0] == "no_step"


def test_singular_hessian_gives_up():
    """An LP (H = 0) is not strictly convex: the method does not start."""
    qp = QP(
        H=np.zeros((2, 2)),
        g=np.ones(2),
        C=np.zeros((0, 2)),
        l=np.zeros(0),
        u=np.zeros(0),
        lb=-np.ones(2),
        ub=np.ones(2),
    )
    assert _solve(qp)[0] == "not_positive_definite"


def test_duplicate_rows_and_equality_rows_are_solved():
    """The same row twice, and a row with l = u, solve exactly: a dependent normal is never added."""
    base = _qp(4, 4, 2)
    C = np.vstack([base.C, base.C[:1], np.ones((1, 4))])
    l = np.r_[base.l, base.l[:1], 0.05]
    u = np.r_[base.u, base.u[:1], 0.05]
    qp = QP(H=base.H, g=base.g, C=C, l=l, u=u, lb=base.lb, ub=base.ub)
    status, _, _, result = _solve(qp)
    assert status == "solved"
    assert_kkt(result, 1e-11)
    assert np.isclose(np.ones(4) @ result.z, 0.05, atol=1e-12)


def test_missing_bounds_and_missing_rows_are_accepted():
    """lb/ub of size 0 mean no bounds; C with no rows means no rows."""
    qp = _qp(5, 4, 0)
    z, L = np.empty(4), np.empty((4, 4))
    empty = np.zeros(0)
    status, steps, _ = dual_active_set(
        qp.H,
        qp.g,
        np.zeros((0, 4)),
        empty,
        empty,
        empty,
        empty,
        5,
        1000,
        1e-9,
        L,
        z,
        empty.copy(),
        empty.copy(),
    )
    assert STATUS[status] == "solved" and steps == 0
    np.testing.assert_allclose(z, np.linalg.solve(qp.H, -qp.g), atol=1e-12)


def test_a_nan_in_the_qp_is_never_reported_solved():
    """A NaN in g reaches z; the final check, which a NaN fails, gives up."""
    qp = _qp(6, 4, 3)
    g = qp.g.copy()
    g[1] = np.nan
    nan_qp = QP(H=qp.H, g=g, C=qp.C, l=qp.l, u=qp.u, lb=qp.lb, ub=qp.ub)
    assert _solve(nan_qp)[0] == "inexact"


def test_step_limit_below_the_steps_needed_gives_up_with_max_iter():
    """A QP that needs two steps, given one, ends with status max_iter."""
    qp = _qp(9, 6, 8)
    assert _solve(qp)[1] >= 2
    assert _solve(qp, max_steps=1)[0] == "max_iter"


def test_backend_solves_equality_rows_as_rows_with_equal_bounds():
    """ActiveSetSolver takes A z = b as rows l = u = b; y are their multipliers, and the KKT conditions hold."""
    qp = equality_qp(3)
    result = ActiveSetSolver(eps_abs=1e-10).solve(qp)
    assert result.y.shape == (2,)
    assert_kkt(result, 1e-10)
    np.testing.assert_allclose(qp.A @ result.z, qp.b, atol=1e-12)


def test_backend_ignores_a_warm_start():
    """A guess changes nothing: the method always starts from the unconstrained minimiser."""
    qp = _qp(13, 6, 8)
    solver = ActiveSetSolver()
    cold = solver.solve(qp)
    warm = solver.solve(qp, WarmStart(z=np.ones(qp.n), w=np.ones(qp.n_in)))
    np.testing.assert_array_equal(cold.z, warm.z)
    assert cold.iterations == warm.iterations
