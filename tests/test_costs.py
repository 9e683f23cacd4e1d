"""Tests of the cost terms of eq. (20)."""

import numpy as np
import pytest
from horizon_reference import reference_qp

from brachio import ParamsError, Robot
from brachio.controllers import HandPositionCost, HandVelocityCost, NMPCSettings, TorqueCost, build_problem

ROBOT = Robot()


def _data(seed: int = 0, horizon: int = 3):
    rng = np.random.default_rng(seed)
    problem = build_problem(ROBOT, NMPCSettings(horizon=horizon))
    x0 = np.concatenate([rng.uniform(-2, 2, 3), rng.normal(size=3)])
    data = problem.rollout(x0, rng.normal(size=(horizon, 2)), derivatives=True)
    problem.linearize(data)
    return data


def test_jacobians_match_finite_differences_of_the_residuals():
    """Each built-in cost's ∂r/∂x_j and ∂r/∂u_{j-1} are central differences of its residual in the knot data."""
    data = _data(3)
    eps = 1e-6
    for term in (HandPositionCost(1.0), HandVelocityCost(1.0), TorqueCost(1.0)):
        _, jx, ju = term.blocks(data)
        for k in range(6):  # x_j by the rollout's own Jacobians: moving x_j moves X_j by J, Ẋ_j by [∂Ẋ/∂θ, J]
            step = np.zeros(6)
            step[k] = eps
            moved = []
            for sign in (1.0, -1.0):
                xs = data.xs.copy()
                xs[1:] += sign * step
                X = np.array([ROBOT.end_effector(x[:3]) for x in xs[1:]])
                V = np.array([ROBOT.end_effector_velocity(x[:3], x[3:]) for x in xs[1:]])
                moved.append(term.blocks(type(data)(x0=data.x0, us=data.us, xs=xs, X=X, Xdot=V))[0])
            np.testing.assert_allclose(jx[:, :, k], (moved[0] - moved[1]) / (2 * eps), atol=1e-6, err_msg=f"{term.name} x[{k}]")
        for k in range(2):
            us = data.us.copy()
            us[:, k] += eps
            plus = term.blocks(type(data)(x0=data.x0, us=us, xs=data.xs, X=data.X, Xdot=data.Xdot))[0]
            us[:, k] -= 2 * eps
            minus = term.blocks(type(data)(x0=data.x0, us=us, xs=data.xs, X=data.X, Xdot=data.Xdot))[0]
            np.testing.assert_allclose(ju[:, :, k], (plus - minus) / (2 * eps), atol=1e-6, err_msg=f"{term.name} u[{k}]")


def test_values_are_the_sums_of_eq_20():
    """Each term's value is Σ_j r_jᵀ W r_j with the hand position, velocity and torque of the rollout."""
    data = _data()
    Q, R, S = np.diag([5.0, 15.0]), np.diag([0.01, 0.01]), 0.01 * np.eye(2)
    target = np.array([0.3, -0.1])
    expected_q = sum((X - target) @ Q @ (X - target) for X in data.X)
    expected_r = sum(V @ R @ V for V in data.Xdot)
    expected_s = sum(u @ S @ u for u in data.us)
    assert HandPositionCost(Q, target).value(data) == pytest.approx(expected_q, rel=1e-12)
    assert HandVelocityCost(R).value(data) == pytest.approx(expected_r, rel=1e-12)
    assert TorqueCost(S).value(data) == pytest.approx(expected_s, rel=1e-12)


def test_terminal_term_covers_the_last_knot_only():
    """A terminal hand position term costs (X_N − X_ref)ᵀ W (X_N − X_ref) only."""
    data = _data(1)
    term = HandPositionCost(np.diag([2.0, 3.0]), (0.0, 0.0), terminal=True)
    X = data.X[-1]
    assert term.value(data) == pytest.approx(2 * X[0] ** 2 + 3 * X[1] ** 2, rel=1e-12)


def test_qp_pair_is_twice_the_gauss_newton_products():
    """For the velocity term, the QP's (H, g) = (2EᵀE, 2Eᵀe) with E = L ∂r/∂z built independently."""
    data = _data(2)
    R = np.array([[2.0, 0.5], [0.5, 1.0]])
    problem = build_problem(ROBOT, NMPCSettings(horizon=data.horizon))
    problem.costs = [HandVelocityCost(R)]
    H, c, *_ = reference_qp(problem, data)
    qp = problem.linearize(data)
    np.testing.assert_allclose(qp.H, H, atol=1e-10)
    np.testing.assert_allclose(qp.g, c, atol=1e-10)
    rows = []
    for j in range(data.horizon):
        jx = np.hstack([data.dXdot_dq[j], data.J[j]])
        rows.append(jx @ data.sensitivity[j])
    Jz = np.vstack(rows)
    W = np.kron(np.eye(data.horizon), R)
    r = data.Xdot.reshape(-1)
    np.testing.assert_allclose(H, 2 * Jz.T @ W @ Jz, atol=1e-10)
    np.testing.assert_allclose(c, 2 * Jz.T @ W @ r, atol=1e-10)


@pytest.mark.parametrize(
    "weight,reason",
    [(np.diag([1.0, -1.0]), "positive semidefinite"), (np.array([[1.0, 2.0], [0.0, 1.0]]), "symmetric"), ((1.0, 2.0, 3.0), "2x2")],
)
def test_bad_weights_are_refused_naming_field_and_value(weight, reason):
    """A non-PSD, non-symmetric or wrongly-sized weight raises ParamsError naming the weight."""
    with pytest.raises(ParamsError, match=reason) as info:
        HandPositionCost(weight)
    assert info.value.field == "Q.weight"


def test_target_must_be_a_point():
    """A target that is not two finite numbers raises ParamsError naming 'target'."""
    with pytest.raises(ParamsError, match="target"):
        HandPositionCost(1.0, target=(0.0, np.nan))
