"""Tests of the condensed horizon: the QP's linearisation against finite differences of the rollout."""

import numpy as np
import pytest

from brachio import ParamsError, Robot
from horizon_reference import HandPlusTorque, reference_qp

from brachio.controllers import NMPCSettings, build_problem
from brachio.controllers.horizon import HorizonProblem

ROBOT = Robot()


def _problem(integrator: str = "euler", horizon: int = 4):
    settings = NMPCSettings(horizon=horizon, integrator=integrator, Q_terminal=(3.0, 1.0), R_terminal=0.5)
    return build_problem(ROBOT, settings)


def _point(seed: int, horizon: int):
    rng = np.random.default_rng(seed)
    x0 = np.concatenate([rng.uniform(-2.5, 2.5, 3), rng.normal(0.0, 1.0, 3)])
    return x0, rng.uniform(-10.0, 10.0, (horizon, 2))


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_sensitivities_match_finite_differences_of_the_rollout(integrator):
    """∂x_j/∂z from the recursion equals central differences of the rollout to 1e-6."""
    problem = _problem(integrator)
    x0, us = _point(0, problem.horizon)
    data = problem.rollout(x0, us)
    problem.linearize(data)
    eps = 1e-6
    z = us.reshape(-1)
    for i in range(z.size):
        dz = np.zeros_like(z)
        dz[i] = eps
        plus = problem.rollout(x0, (z + dz).reshape(us.shape)).xs[1:]
        minus = problem.rollout(x0, (z - dz).reshape(us.shape)).xs[1:]
        np.testing.assert_allclose(
            data.sensitivity[:, :, i], (plus - minus) / (2 * eps), atol=1e-6, err_msg=f"Wrong S[:, :, {i}]."
        )


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_qp_gradient_and_rows_match_finite_differences(integrator):
    """The QP's g is the gradient of Φ and its C the Jacobian of the constraint values, by central differences."""
    problem = _problem(integrator)
    x0, us = _point(1, problem.horizon)
    data = problem.rollout(x0, us)
    qp = problem.linearize(data)
    eps = 1e-6
    z = us.reshape(-1)

    def values(zz):
        d = problem.rollout(x0, zz.reshape(us.shape))
        rows = np.concatenate([c.value(d).reshape(-1) for c in problem.constraints if not c.box])
        return problem.cost(d), rows

    grad = np.zeros(z.size)
    jac = np.zeros((qp.n_in, z.size))
    for i in range(z.size):
        dz = np.zeros_like(z)
        dz[i] = eps
        (fp, cp), (fm, cm) = values(z + dz), values(z - dz)
        grad[i] = (fp - fm) / (2 * eps)
        jac[:, i] = (cp - cm) / (2 * eps)
    np.testing.assert_allclose(qp.g, grad, rtol=1e-6, atol=1e-5, err_msg="Wrong g.")
    np.testing.assert_allclose(qp.C, jac, atol=1e-6, err_msg="Wrong C.")
    # The bounds are those of the step: l − c ≤ CΔ ≤ u − c, and the box at z.
    _, rows = values(z)
    finite = np.isfinite(qp.u)
    lower = np.concatenate([np.tile(c.lower, problem.horizon) for c in problem.constraints if not c.box])
    upper = np.concatenate([np.tile(c.upper, problem.horizon) for c in problem.constraints if not c.box])
    np.testing.assert_allclose(qp.u[finite], (upper - rows)[finite])
    np.testing.assert_allclose(qp.l[finite], (lower - rows)[finite])
    np.testing.assert_allclose(qp.ub, ROBOT.tau_max[0] - z)
    np.testing.assert_allclose(qp.lb, -ROBOT.tau_max[0] - z)


def test_gauss_newton_hessian_is_exact_for_the_torque_term():
    """With only the torque cost S, H = 2 S ⊗ I_N exactly and g = 2 S z."""
    problem = _problem()
    problem.costs = [c for c in problem.costs if c.name == "S"]
    x0, us = _point(2, problem.horizon)
    qp = problem.linearize(problem.rollout(x0, us))
    np.testing.assert_allclose(qp.H, 2 * 0.01 * np.eye(us.size))
    np.testing.assert_allclose(qp.g, 2 * 0.01 * us.reshape(-1))


def test_angles_at_the_first_knot_are_free_rows_under_euler():
    """Under Euler θ at knot 1 does not depend on the torques: those rows are left unbounded."""
    problem = _problem()
    x0, us = _point(3, problem.horizon)
    data = problem.rollout(x0, us)
    qp = problem.linearize(data)
    assert np.all(data.free_rows[:3]) and not np.any(data.free_rows[3:])
    assert np.all(np.isinf(qp.l[:3])) and np.all(np.isinf(qp.u[:3]))


def test_linearize_matches_the_rollout_states():
    """The states of a linearised horizon are the rollout's."""
    problem = _problem()
    x0, us = _point(4, problem.horizon)
    data = problem.rollout(x0, us)
    xs = data.xs.copy()
    problem.linearize(data)
    np.testing.assert_allclose(data.xs, xs, atol=1e-14)


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_compiled_condensing_agrees_with_dense_numpy_from_the_terms_blocks(integrator):
    """The QP, cost and violations equal those stacked densely in NumPy from each term's blocks, to 1e-12."""
    problem = _problem(integrator, horizon=6)
    x0, us = _point(3, problem.horizon)
    us[2] = 40.0  # outside the torque box
    x0[4] = 30.0  # beyond the 20 rad/s speed limit: violated rows too
    data = problem.rollout(x0, us)
    qp = problem.linearize(data)
    H, g, C, l, u, free = reference_qp(problem, problem.rollout(x0, us))
    for name, b in (("H", H), ("g", g), ("C", C), ("l", l), ("u", u)):
        a = getattr(qp, name)
        scale = max(1.0, float(np.abs(b[np.isfinite(b)]).max()))
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * scale, err_msg=f"QP field {name}")
    np.testing.assert_array_equal(data.free_rows, free)
    expected_cost = sum(term.value(data) for term in problem.costs)
    assert problem.cost(data) == pytest.approx(expected_cost, rel=1e-12)
    violation = problem.violation(data, data.free_rows)
    assert violation.sum() > 0  # the test sees violated rows
    expected = np.concatenate([c.violation(data).reshape(-1) for c in problem.rows_order()])
    expected[free] = 0.0
    np.testing.assert_allclose(violation, expected, atol=1e-12)
    # linearize leaves the same violations in the data, and the merit's two numbers agree.
    np.testing.assert_array_equal(data.violation, violation)
    cost, total = problem.cost_and_violation(data, data.free_rows)
    assert cost == problem.cost(data) and total == pytest.approx(violation.sum(), rel=1e-14)  # summed in another order


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_kkt_residuals_in_one_call_are_those_of_the_qp(integrator):
    """kkt_residuals(data, w, w_box) equals kkt_at on linearize's QP bit for bit, also with active multipliers."""
    from brachio.controllers.nmpc import kkt_at

    problem = _problem(integrator, horizon=6)
    x0, us = _point(5, problem.horizon)
    us[1] = 40.0  # outside the torque box: the bounds' residuals count too
    rng = np.random.default_rng(6)
    data = problem.rollout(x0, us, derivatives=True)
    qp = problem.linearize(data)
    violation = problem.violation(data, data.free_rows)
    w = rng.normal(size=qp.n_in) * (rng.uniform(size=qp.n_in) < 0.3)
    w_box = rng.normal(size=qp.n) * (rng.uniform(size=qp.n) < 0.3)
    for multipliers in ((None, None), (w, None), (w, w_box)):
        expected = kkt_at(qp, violation, *multipliers)
        got = problem.kkt_residuals(problem.rollout(x0, us, derivatives=True), *multipliers)
        assert got == (expected.stationarity, expected.primal, expected.complementarity)
    assert expected.primal == max(violation.max(), 40.0 - ROBOT.tau_max[0])  # the rows' and the box's violations at Δ = 0
    assert expected.stationarity > 0 and expected.complementarity > 0


def test_a_new_term_takes_the_same_compiled_path_and_a_change_reaches_it():
    """A new target, a replaced term and an appended subclass (of state and control) reach the QP at the next call."""
    problem = _problem()
    x0, us = _point(4, problem.horizon)
    data = problem.rollout(x0, us)
    before = problem.cost(data)
    problem.set_target((0.3, -0.1))
    problem.replace_term(problem.costs[2], problem.costs[2].replaced(weight=5.0))
    data = problem.rollout(x0, us)
    expected = sum(term.value(data) for term in problem.costs)
    assert problem.cost(data) == pytest.approx(expected, rel=1e-12)
    assert problem.cost(data) != pytest.approx(before)
    problem.costs.append(HandPlusTorque(np.array([[2.0, 0.5], [0.5, 1.0]]), velocity=True))
    assert problem.layout().costs[-1] is problem.costs[-1]
    data = problem.rollout(x0, us)
    assert problem.cost(data) == pytest.approx(expected + problem.costs[-1].value(data), rel=1e-12)
    qp = problem.linearize(data)
    H, g, *_ = reference_qp(problem, problem.rollout(x0, us))
    np.testing.assert_allclose(qp.H, H, rtol=0, atol=1e-12 * np.abs(H).max())
    np.testing.assert_allclose(qp.g, g, rtol=0, atol=1e-12 * np.abs(g).max())


def test_a_term_asking_for_an_unknown_frame_is_refused_naming_it():
    """Knot data carry the hand's frame; another name is a ParamsError naming it."""
    problem = _problem()
    data = problem.rollout(*_point(4, problem.horizon))
    with pytest.raises(ParamsError, match="elbow"):
        data.frame("elbow")


def test_shift_duals_moves_knots_forward():
    """Shifting the row multipliers by s knots moves each constraint's block up by s rows of knots."""
    problem = _problem()
    n_in = sum(problem.horizon * c.lower.size for c in problem.constraints if not c.box)
    w = np.arange(n_in, dtype=float)
    shifted = problem.shift_duals(w, 2)
    block = problem.horizon * 3
    np.testing.assert_array_equal(shifted[: block - 6], w[6:block])
    np.testing.assert_array_equal(shifted[block - 6 : block], 0.0)


@pytest.mark.parametrize("shift", [0, 1, 3, 5, 6, -1])
def test_shift_duals_moves_each_block_by_its_own_knots(shift):
    """With a terminal constraint (one knot) after per-knot ones, each block moves by ``shift`` of its own knots."""
    from brachio.controllers.arrival import ArrivalPosture

    problem = _problem(horizon=5)
    problem.constraints = list(problem.constraints) + [ArrivalPosture(1.0)]
    rows = problem.rows_order()
    w = np.arange(1.0, 1.0 + sum(c.knots(problem.horizon) * c.size for c in rows))
    expected, start = np.zeros_like(w), 0
    for constraint in rows:  # the definition, block by block
        K, m = constraint.knots(problem.horizon), constraint.size
        if 0 <= shift < K:
            expected[start : start + (K - shift) * m] = w[start + shift * m : start + K * m]
        start += K * m
    np.testing.assert_array_equal(problem.shift_duals(w, shift), expected)


@pytest.mark.parametrize("field,value", [("horizon", 0), ("dt", -0.01), ("integrator", "midpoint")])
def test_bad_settings_are_refused_naming_the_field(field, value):
    """A non-positive horizon or step, or an unknown integrator, raises ParamsError naming it."""
    kwargs = {"robot": ROBOT, "horizon": 5, "dt": 0.01, field: value}
    with pytest.raises(ParamsError, match=field):
        HorizonProblem(**kwargs)


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_embedding_moves_the_rollout_to_a_new_initial_state_to_first_order(integrator):
    """The embedded states and hand path are the rollout from x0 + δ up to O(|δ|²), and exact at δ = 0."""
    problem = _problem(integrator)
    x0, us = _point(7, problem.horizon)
    data = problem.rollout(x0, us, derivatives=True)
    same = problem.embed(data, x0)
    for name in ("xs", "X", "Xdot"):
        np.testing.assert_array_equal(getattr(same, name), getattr(data, name))
    direction = np.random.default_rng(8).normal(size=x0.size)
    errors = []
    for eps in (1e-3, 5e-4):
        moved = problem.embed(data, x0 + eps * direction)
        exact = problem.rollout(x0 + eps * direction, us)
        errors.append(max(np.abs(getattr(moved, k) - getattr(exact, k)).max() for k in ("xs", "X", "Xdot")))
        first_order = max(np.abs(getattr(data, k) - getattr(exact, k)).max() for k in ("xs", "X", "Xdot"))
        assert errors[-1] < 1e-2 * first_order  # far closer than the rollout it started from
    assert 3.0 < errors[0] / errors[1] < 5.0  # halving δ quarters the error: second order
    np.testing.assert_array_equal(moved.us, us)
    assert moved.A is data.A and moved.J is data.J  # the derivatives are shared, not recomputed


def test_terms_are_immutable_and_the_problem_owns_changes():
    """A term's weight and target cannot be set; replaced() validates a copy; replace_term refuses a stranger."""
    problem = _problem()
    term = problem.costs[0]
    with pytest.raises(AttributeError):
        term.target = (1.0, 0.0)
    with pytest.raises(AttributeError):
        term.weight = 1.0
    moved = term.replaced(target=(0.5, 0.0))
    assert moved.target.tolist() == [0.5, 0.0] and term.target.tolist() != [0.5, 0.0]
    with pytest.raises(ParamsError, match="target"):
        term.replaced(target=(np.nan, 0.0))
    with pytest.raises(ParamsError, match=r"Q\.speed"):
        term.replaced(speed=1.0)
    with pytest.raises(ParamsError, match="term"):
        problem.replace_term(moved, term)


def test_control_bounds_follow_a_replaced_constraint_after_the_first_call():
    """The control bounds are kept while the constraints hold and read again when one is replaced
    (the cache once shadowed the method that computes them, so the second reading raised)."""
    from brachio.controllers.constraints import TorqueLimit

    problem = _problem()
    lo, hi = problem.control_bounds()
    np.testing.assert_array_equal(hi, ROBOT.tau_max)
    old = next(term for term in problem.constraints if isinstance(term, TorqueLimit))
    problem.replace_term(old, TorqueLimit(0.5 * ROBOT.tau_max, ROBOT.nu))
    lo, hi = problem.control_bounds()
    np.testing.assert_array_equal(hi, 0.5 * ROBOT.tau_max)
    np.testing.assert_array_equal(lo, -0.5 * ROBOT.tau_max)
