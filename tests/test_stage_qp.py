"""Tests of the multiple-shooting QP as data: it is the condensed QP with the states kept."""

import numpy as np
import pytest

from brachio import ParamsError, Robot
from brachio.controllers import NMPCSettings, build_problem
from brachio.controllers.kkt import qp_kkt

ROBOT = Robot()


def _pair(integrator: str, seed: int = 0, horizon: int = 8):
    problem = build_problem(ROBOT, NMPCSettings(horizon=horizon, integrator=integrator, Q_terminal=(3.0, 1.0), R_terminal=0.5))
    rng = np.random.default_rng(seed)
    x0 = np.concatenate([rng.uniform(-2.5, 2.5, 3), rng.normal(0.0, 3.0, 3)])
    us = rng.uniform(-25.0, 25.0, (horizon, 2))
    condensed = problem.linearize(problem.rollout(x0, us, derivatives=True))
    stages = problem.linearize_stages(problem.rollout(x0, us, derivatives=True))
    return problem, condensed, stages


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_condensing_the_stage_qp_gives_the_horizons_condensed_qp(integrator):
    """StageQP.to_condensed() has the H, g, C, bounds of HorizonProblem.linearize to rounding."""
    _, qp, stages = _pair(integrator)
    dense = stages.to_condensed()
    np.testing.assert_allclose(dense.H, qp.H, rtol=0, atol=1e-12 * np.abs(qp.H).max(), err_msg="Wrong H.")
    np.testing.assert_allclose(dense.g, qp.g, rtol=0, atol=1e-12, err_msg="Wrong g.")
    np.testing.assert_array_equal(dense.C, qp.C, err_msg="Wrong C.")
    for name in ("l", "u", "lb", "ub"):
        np.testing.assert_array_equal(getattr(dense, name), getattr(qp, name), err_msg=f"Wrong {name}.")


def test_kkt_residuals_match_the_condensed_ones():
    """StageQP.kkt_residuals (adjoint pass) equals qp_kkt of the condensed QP at Δ = 0 for the same multipliers."""
    problem, qp, stages = _pair("euler", seed=3)
    rng = np.random.default_rng(1)
    w = rng.normal(size=qp.n_in) * (rng.uniform(size=qp.n_in) < 0.2)
    w_box = rng.normal(size=qp.n) * (rng.uniform(size=qp.n) < 0.2)
    violation = rng.uniform(size=qp.n_in)
    expected = qp_kkt(qp, None, w, w_box)
    np.testing.assert_allclose(stages.kkt_residuals(violation, w, w_box), expected, rtol=1e-12, atol=1e-12)


def test_a_block_of_the_wrong_shape_is_refused_by_name():
    """A StageQP whose R has the wrong shape raises ParamsError naming StageQP.R."""
    _, _, stages = _pair("euler")
    blocks = {name: getattr(stages, name) for name in ("A", "B", "Q", "M", "R", "q", "r", "Cx", "Cu", "l", "u", "lb", "ub", "order")}
    blocks["R"] = blocks["R"][:, :1]
    with pytest.raises(ParamsError, match="StageQP.R"):
        type(stages)(**blocks)


def _full_space_solution(qp):
    """The LQ problem of ``qp`` without its rows and bounds, by one dense KKT solve over (x_1..x_N, u_0..u_{N-1}) with
    the dynamics x_{j+1} = A_j x_j + B_j u_j + d_j as equality rows: the reference the stage recursions are held to."""
    N, nx, nu = qp.B.shape
    n = N * (nx + nu)
    H, g = np.zeros((n, n)), np.zeros(n)
    E, e = np.zeros((N * nx, n)), np.zeros(N * nx)
    x = lambda j: slice(j * nx, (j + 1) * nx)  # noqa: E731  (x_{j+1})
    u = lambda j: slice(N * nx + j * nu, N * nx + (j + 1) * nu)  # noqa: E731
    for j in range(N):
        H[x(j), x(j)], H[u(j), u(j)] = qp.Q[j], qp.R[j]
        H[u(j), x(j)], H[x(j), u(j)] = qp.M[j], qp.M[j].T
        g[x(j)], g[u(j)] = qp.q[j], qp.r[j]
        E[x(j), x(j)] = np.eye(nx)
        E[x(j), u(j)] = -qp.B[j]
        if j:
            E[x(j), x(j - 1)] = -qp.A[j]
        e[x(j)] = qp.d[j]
    kkt = np.block([[H, E.T], [E, np.zeros((N * nx, N * nx))]])
    solution = np.linalg.solve(kkt, np.concatenate([-g, e]))
    return solution[: N * nx].reshape(N, nx), solution[N * nx : n].reshape(N, nu)


def test_a_qp_with_defects_is_the_full_space_kkt_systems():
    """With defects and no active constraint, the Riccati recursion's states and controls are the full-space KKT
    solution's (to 1e-9 of their size), and so are the folded condensed QP's minimiser and the affine rollout of it."""
    from dataclasses import replace as replace_fields

    from qp_problems import lifted_stage_qp

    from brachio.controllers.riccati import RiccatiSolver

    lifted = lifted_stage_qp(25, 6)
    assert lifted.defect > 1e-2
    free = replace_fields(lifted, l=np.full_like(lifted.l, -np.inf), u=np.full_like(lifted.u, np.inf),
                          lb=np.full_like(lifted.lb, -np.inf), ub=np.full_like(lifted.ub, np.inf))  # fmt: skip
    X, U = _full_space_solution(free)
    result = RiccatiSolver().solve(free)
    assert result.found and result.extras["active"] == 0
    scale = max(1.0, np.abs(X).max(), np.abs(U).max())
    np.testing.assert_allclose(result.states, X, rtol=0, atol=1e-9 * scale, err_msg="Wrong states.")
    np.testing.assert_allclose(result.z.reshape(U.shape), U, rtol=0, atol=1e-9 * scale, err_msg="Wrong controls.")
    dense = free.to_condensed()
    z = np.linalg.solve(dense.H, -dense.g)
    np.testing.assert_allclose(z.reshape(U.shape), U, rtol=0, atol=1e-9 * scale, err_msg="Wrong folded form.")
    np.testing.assert_allclose(free.trajectory(z)[0], X, rtol=0, atol=1e-9 * scale, err_msg="Wrong affine rollout.")


def test_the_kkt_residuals_with_defects_are_the_nlps():
    """Primal residual: the largest defect when it is the largest violation; stationarity that of the stage
    gradients (not of the folded form), so a QP without defects keeps its residuals."""
    from dataclasses import replace as replace_fields

    from qp_problems import lifted_stage_qp

    lifted = lifted_stage_qp(10, 7, spread=0.5)
    plain = replace_fields(lifted, d=None)
    stationarity, primal, comp = lifted.kkt_residuals(np.zeros(0), None, None)
    plain_residuals = plain.kkt_residuals(np.zeros(0), None, None)
    assert stationarity == plain_residuals[0] and comp == plain_residuals[2]
    assert primal == max(plain_residuals[1], np.abs(lifted.d).max())
    assert primal > plain_residuals[1]
