"""Tests of the ProxSuite backend: warm starts, the cold retry, the presolve and the two ways of passing bounds."""

import numpy as np
import pytest
from qp_problems import assert_kkt, random_qp

from brachio import ParamsError
from brachio.controllers.qp import QP
from brachio.controllers.solvers import ProxSuiteSolver, WarmStart


def test_matches_scipy_on_a_box_qp():
    """The backend's solution of a QP with bounds and rows equals SLSQP's to 1e-6."""
    from scipy.optimize import minimize

    qp = random_qp(1)
    result = ProxSuiteSolver().solve(qp)
    constraints = [
        {"type": "ineq", "fun": lambda z: qp.u - qp.C @ z, "jac": lambda z: -qp.C},
        {"type": "ineq", "fun": lambda z: qp.C @ z - qp.l, "jac": lambda z: qp.C},
    ]
    ref = minimize(
        qp.objective,
        np.zeros(qp.n),
        jac=lambda z: qp.H @ z + qp.g,
        bounds=list(zip(qp.lb, qp.ub)),
        constraints=constraints,
        method="SLSQP",
        options={"ftol": 1e-14, "maxiter": 500},
    )
    assert ref.success
    np.testing.assert_allclose(result.z, ref.x, atol=1e-6)


def test_warm_start_from_the_solution_takes_no_more_iterations():
    """Warm-starting the same QP from its own solution needs at most as many iterations as a cold start."""
    qp = random_qp(2)
    solver = ProxSuiteSolver()
    cold = solver.solve(qp)
    warm = solver.solve(qp, WarmStart(z=cold.z, w=cold.w, w_box=cold.w_box))
    assert warm.found
    assert warm.iterations <= cold.iterations
    np.testing.assert_allclose(warm.z, cold.z, atol=1e-7)


def test_solver_follows_changing_dimensions():
    """One backend object solves QPs of different sizes one after the other."""
    solver = ProxSuiteSolver()
    for seed, (n, m) in enumerate([(4, 3), (7, 10), (4, 3)]):
        result = solver.solve(random_qp(seed, n, m))
        assert result.found and result.z.shape == (n,) and result.w.shape == (m,)


def test_unbounded_rows_are_accepted():
    """Infinite bounds on rows and on variables are passed as absent bounds."""
    qp = QP(
        H=np.eye(2),
        g=np.array([-1.0, -1.0]),
        C=np.array([[1.0, 1.0]]),
        l=np.array([-np.inf]),
        u=np.array([np.inf]),
        lb=np.array([-np.inf, 0.0]),
        ub=np.array([np.inf, 0.5]),
    )
    result = ProxSuiteSolver().solve(qp)
    np.testing.assert_allclose(result.z, [1.0, 0.5], atol=1e-7)
    assert result.w_box[1] > 0  # the upper bound of z[1] is active: positive multiplier


def test_infeasible_qp_is_not_reported_solved():
    """Contradictory rows give a status other than 'solved'."""
    qp = QP(H=np.eye(1), g=np.zeros(1), C=np.array([[1.0], [1.0]]), l=np.array([1.0, -np.inf]), u=np.array([np.inf, -1.0]))
    assert ProxSuiteSolver(max_iter=200).solve(qp).status != "solved"


def test_stalled_warm_start_is_retried_cold_within_the_warm_limit():
    """A warm attempt that exceeds warm_max_iter is solved again from scratch, and the QP is still solved."""
    qp = random_qp(5)
    cold = ProxSuiteSolver().solve(qp)
    bad = WarmStart(z=np.full(qp.n, 3.0), w=np.full(qp.n_in, 50.0), w_box=np.full(qp.n, -50.0))
    result = ProxSuiteSolver(warm_max_iter=1).solve(qp, bad)
    assert result.found and result.status == "solved"
    np.testing.assert_allclose(result.z, cold.z, atol=1e-7)


def test_warm_limit_must_be_positive():
    """warm_max_iter below 1 raises ParamsError naming it."""
    with pytest.raises(ParamsError, match="warm_max_iter"):
        ProxSuiteSolver(warm_max_iter=0)


def test_redundant_rows_are_left_out_with_zero_multipliers():
    """Rows that no z within the bounds can bring to their limits get multiplier 0, and the solution is that of the whole QP."""
    qp = random_qp(6, n=6, m=8)
    far = QP(
        H=qp.H,
        g=qp.g,
        C=np.vstack([qp.C, np.ones((3, qp.n))]),
        l=np.concatenate([qp.l, [-100.0, -np.inf, -100.0]]),
        u=np.concatenate([qp.u, [100.0, np.inf, np.inf]]),
        lb=qp.lb,
        ub=qp.ub,
    )
    whole = ProxSuiteSolver(eps_abs=1e-10, drop_redundant_rows=False).solve(far)
    presolved = ProxSuiteSolver(eps_abs=1e-10, presolve_min_rows=1).solve(far)
    assert presolved.found and presolved.w.shape == (11,)
    np.testing.assert_array_equal(presolved.w[8:], 0.0)
    np.testing.assert_allclose(presolved.z, whole.z, atol=1e-8)
    np.testing.assert_allclose(presolved.w, whole.w, atol=1e-7)
    assert_kkt(presolved, 1e-8)


def test_cold_box_and_warm_rows_give_the_same_solution_and_multipliers():
    """A cold solve (ProxSuite's box) and a warm one (bounds as rows) agree in z, w and w_box, signs included."""
    qp = random_qp(6)  # a variable bound is active at its solution
    solver = ProxSuiteSolver(eps_abs=1e-10)
    cold = solver.solve(qp)
    warm = solver.solve(qp, WarmStart(z=np.zeros(qp.n), w=np.zeros(qp.n_in), w_box=np.zeros(qp.n)))
    assert np.any(np.abs(cold.w_box) > 1e-6), "some variable bound should be active"
    np.testing.assert_allclose(cold.z, warm.z, atol=1e-8)
    np.testing.assert_allclose(cold.w, warm.w, atol=1e-7)
    np.testing.assert_allclose(cold.w_box, warm.w_box, atol=1e-7)
    assert_kkt(cold, 1e-8)
    assert_kkt(warm, 1e-8)


def test_singular_hessian_is_solved():
    """An LP in a box (H = 0) is solved at its vertex."""
    qp = QP(H=np.zeros((2, 2)), g=np.array([1.0, -1.0]), lb=-np.ones(2), ub=np.ones(2))
    result = ProxSuiteSolver(eps_abs=1e-10).solve(qp)
    assert_kkt(result, 1e-8)
    np.testing.assert_allclose(result.z, [-1.0, 1.0], atol=1e-8)


def test_backend_uses_the_build_without_avx():
    """The backend's ProxSuite is the plain (SSE2) build, whose solves do not depend on memory addresses."""
    from brachio.controllers.solvers.proxsuite import PLAIN_BUILD, proxqp

    assert proxqp.__name__.startswith(PLAIN_BUILD + ".")


def test_a_sequence_of_solves_repeats_to_the_bit():
    """Fifteen QPs of shrinking size through one solver (a new ProxSuite object each), three times: the same bits.

    Each new object's workspace lands where the earlier ones' memory was freed, at
    another place each time round; with ProxSuite's AVX2 build 4 of these 15 solutions
    differed in their last bits between the rounds (``docs/obstacles.md``).
    """
    qps = [random_qp(n, n, 3 * n, width=0.01) for n in range(61, 31, -2)]

    def solutions():
        solver = ProxSuiteSolver(presolve_min_rows=10**6)
        return [(r.z.tobytes(), r.w.tobytes(), r.w_box.tobytes()) for r in map(solver.solve, qps)]

    first = solutions()
    assert solutions() == first
    assert solutions() == first
