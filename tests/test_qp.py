"""Tests of the QP data, its result's residuals and the ProxSuite adapter."""

import math

import numpy as np
import pytest

from brachio import ParamsError
from brachio.controllers.qp import QP, ProxQPSolver, QPResult


def _random_qp(seed: int, n: int = 6, m: int = 8) -> QP:
    rng = np.random.default_rng(seed)
    M = rng.normal(size=(n, n))
    C = rng.normal(size=(m, n))
    return QP(
        H=M @ M.T + 0.1 * np.eye(n),
        g=rng.normal(size=n),
        C=C,
        l=-np.abs(rng.normal(size=m)) * 0.1,
        u=np.abs(rng.normal(size=m)) * 0.1,
        lb=-0.2 * np.ones(n),
        ub=0.3 * np.ones(n),
    )


def test_solution_meets_kkt_conditions():
    """A solved random QP has primal and dual residuals below 1e-8 and complementary multipliers."""
    qp = _random_qp(0)
    result = ProxQPSolver(eps_abs=1e-10).solve(qp)
    assert result.found and result.status == "solved"
    assert result.primal_residual() < 1e-8
    assert result.dual_residual() < 1e-8
    cz = qp.C @ result.z
    assert np.all(np.abs(result.w) * np.minimum(np.abs(cz - qp.u), np.abs(cz - qp.l)) < 1e-7)
    assert result.is_optimal(1e-8)


def test_matches_scipy_on_a_box_qp():
    """The adapter's solution of a QP with bounds and rows equals SLSQP's to 1e-6."""
    from scipy.optimize import minimize

    qp = _random_qp(1)
    result = ProxQPSolver().solve(qp)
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
    qp = _random_qp(2)
    solver = ProxQPSolver(active_set_first=False)
    cold = solver.solve(qp)
    warm = solver.solve(qp, cold.z, None, cold.w, cold.w_box)
    assert warm.found
    assert warm.iterations <= cold.iterations
    np.testing.assert_allclose(warm.z, cold.z, atol=1e-7)


def test_solver_follows_changing_dimensions():
    """One adapter solves QPs of different sizes one after the other."""
    solver = ProxQPSolver()
    for seed, (n, m) in enumerate([(4, 3), (7, 10), (4, 3)]):
        result = solver.solve(_random_qp(seed, n, m))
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
    result = ProxQPSolver().solve(qp)
    np.testing.assert_allclose(result.z, [1.0, 0.5], atol=1e-7)
    assert result.w_box[1] > 0  # the upper bound of z[1] is active: positive multiplier


def test_infeasible_qp_is_not_reported_solved():
    """Contradictory rows give a status other than 'solved'."""
    qp = QP(
        H=np.eye(1),
        g=np.zeros(1),
        C=np.array([[1.0], [1.0]]),
        l=np.array([1.0, -np.inf]),
        u=np.array([np.inf, -1.0]),
    )
    result = ProxQPSolver(max_iter=200).solve(qp)
    assert result.status != "solved"


def test_unfound_result_has_infinite_residuals():
    """A result without a solution reports infinite residuals instead of raising."""
    result = QPResult(qp=_random_qp(3), found=False)
    assert math.isinf(result.primal_residual()) and math.isinf(result.dual_residual())
    assert not result.is_optimal(1.0)


def test_bad_shapes_are_refused_with_the_field_named():
    """A Hessian that does not match g raises ParamsError naming QP.H."""
    with pytest.raises(ParamsError, match="QP.H"):
        QP(H=np.eye(3), g=np.zeros(2))


def test_save_and_load_round_trip(tmp_path):
    """A QP written to .npz reads back equal."""
    qp = _random_qp(4)
    qp.save(tmp_path / "qp.npz")
    back = QP.load(tmp_path / "qp.npz")
    for name in ("H", "g", "C", "l", "u", "lb", "ub"):
        np.testing.assert_array_equal(getattr(back, name), getattr(qp, name))


def test_stalled_warm_start_is_retried_cold_within_the_warm_limit():
    """A warm attempt that exceeds warm_max_iter is solved again from scratch, and the QP is still solved."""
    qp = _random_qp(5)
    solver = ProxQPSolver(warm_max_iter=1)
    cold = ProxQPSolver().solve(qp)
    bad_duals = np.full(qp.n_in, 50.0)
    result = solver.solve(qp, np.full(qp.n, 3.0), None, bad_duals, np.full(qp.n, -50.0))
    assert result.found and result.status == "solved"
    np.testing.assert_allclose(result.z, cold.z, atol=1e-7)


def test_warm_limit_must_be_positive():
    """warm_max_iter below 1 raises ParamsError naming it."""
    with pytest.raises(ParamsError, match="warm_max_iter"):
        ProxQPSolver(warm_max_iter=0)


def test_redundant_rows_are_left_out_with_zero_multipliers():
    """Rows that no z within the bounds can bring to their limits get multiplier 0, and the solution is that of the whole QP."""
    qp = _random_qp(6, n=6, m=8)
    far = QP(
        H=qp.H,
        g=qp.g,
        C=np.vstack([qp.C, np.ones((3, qp.n))]),
        l=np.concatenate([qp.l, [-100.0, -np.inf, -100.0]]),
        u=np.concatenate([qp.u, [100.0, np.inf, np.inf]]),
        lb=qp.lb,
        ub=qp.ub,
    )
    whole = ProxQPSolver(eps_abs=1e-10, drop_redundant_rows=False).solve(far)
    presolved = ProxQPSolver(eps_abs=1e-10, presolve_min_rows=1, active_set_first=False).solve(far)
    assert presolved.found and presolved.w.shape == (11,)
    assert presolved.extras["method"] == "proxsuite"
    np.testing.assert_array_equal(presolved.w[8:], 0.0)
    np.testing.assert_allclose(presolved.z, whole.z, atol=1e-8)
    np.testing.assert_allclose(presolved.w, whole.w, atol=1e-7)
    assert presolved.is_optimal(1e-8)


def test_cold_box_and_warm_rows_give_the_same_solution_and_multipliers():
    """A cold solve (ProxSuite's box) and a warm one (bounds as rows) agree in z, w and w_box, signs included."""
    qp = _random_qp(9)  # a variable bound is active at its solution
    solver = ProxQPSolver(eps_abs=1e-10, active_set_first=False)
    cold = solver.solve(qp)
    warm = solver.solve(qp, np.zeros(qp.n), None, np.zeros(qp.n_in), np.zeros(qp.n))
    assert cold.found and warm.found
    assert np.any(np.abs(cold.w_box) > 1e-6), "some variable bound should be active"
    np.testing.assert_allclose(cold.z, warm.z, atol=1e-8)
    np.testing.assert_allclose(cold.w, warm.w, atol=1e-7)
    np.testing.assert_allclose(cold.w_box, warm.w_box, atol=1e-7)
    assert cold.is_optimal(1e-8) and warm.is_optimal(1e-8)


def _inactive_qp(seed: int, n: int = 6, m: int = 8) -> QP:
    """A random QP whose constraints are wide enough to be inactive at its solution."""
    qp = _random_qp(seed, n, m)
    z = np.linalg.solve(qp.H, -qp.g)
    cz = qp.C @ z
    return QP(H=qp.H, g=qp.g, C=qp.C, l=cz - 1.0, u=cz + 1.0, lb=z - 1.0, ub=z + 1.0)


def test_qp_with_inactive_constraints_is_solved_by_its_unconstrained_minimiser():
    """Inactive constraints: the Cholesky solution, zero multipliers, no ProxSuite iteration, ProxSuite's z."""
    qp = _inactive_qp(10)
    result = ProxQPSolver(eps_abs=1e-10).solve(qp)
    assert result.found and result.status == "solved" and result.iterations == 0
    assert result.extras["method"] == "unconstrained"
    np.testing.assert_array_equal(result.w, 0.0)
    np.testing.assert_array_equal(result.w_box, 0.0)
    assert result.dual_residual() < 1e-12 and result.primal_residual() == 0.0
    proxsuite = ProxQPSolver(eps_abs=1e-10, active_set_first=False).solve(qp)
    assert proxsuite.extras["method"] == "proxsuite"
    np.testing.assert_allclose(result.z, proxsuite.z, atol=1e-9)


@pytest.mark.parametrize("seed", [9, 13, 14])
def test_qp_with_active_constraints_is_solved_by_the_active_set_method_as_by_proxsuite(seed):
    """Active rows or bounds: the dual active-set method's z and multipliers, signs included, are ProxSuite's."""
    qp = _random_qp(seed)
    result = ProxQPSolver(eps_abs=1e-10).solve(qp)
    assert result.found and result.extras["method"] == "active_set" and result.extras["active"] >= 1
    proxsuite = ProxQPSolver(eps_abs=1e-10, active_set_first=False).solve(qp)
    np.testing.assert_allclose(result.z, proxsuite.z, atol=1e-8)
    np.testing.assert_allclose(result.w, proxsuite.w, atol=1e-7)
    np.testing.assert_allclose(result.w_box, proxsuite.w_box, atol=1e-7)
    assert result.dual_residual() < 1e-12 and result.primal_residual() < 1e-12


def test_more_active_constraints_than_the_limit_send_the_qp_and_the_next_one_to_proxsuite():
    """Past active_set_max the QP goes to ProxSuite; so does the next, until ProxSuite finds few enough active."""
    solver = ProxQPSolver(eps_abs=1e-10, active_set_max=1)
    crowded = _random_qp(9)
    result = solver.solve(crowded)
    assert result.extras["method"] == "proxsuite" and np.count_nonzero(np.r_[result.w, result.w_box]) > 1
    assert result.is_optimal(1e-8)
    free = _inactive_qp(11)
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
    result = ProxQPSolver(eps_abs=1e-10).solve(qp)
    assert result.found and result.extras["method"] == "proxsuite"
    assert result.is_optimal(1e-8)


def test_one_sided_bounds_and_no_rows_take_the_unconstrained_shortcut_too():
    """A QP with only lower bounds, inactive, and no rows: the minimiser, with a zero multiplier per bound."""
    base = _inactive_qp(12)
    qp = QP(H=base.H, g=base.g, lb=base.lb)
    result = ProxQPSolver().solve(qp)
    assert result.extras["method"] == "unconstrained" and result.w.shape == (0,)
    np.testing.assert_array_equal(result.w_box, np.zeros(qp.n))
    np.testing.assert_allclose(result.z, np.linalg.solve(qp.H, -qp.g), rtol=0, atol=1e-12)
