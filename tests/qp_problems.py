"""Named QPs shared by the tests of the QP data and of every backend, and the KKT check written once."""

import numpy as np

from brachio.controllers.qp import QP, QPResult


def random_qp(seed: int, n: int = 6, m: int = 8, width: float = 0.1) -> QP:
    """A strictly convex QP of n variables with m two-sided rows of half-width about ``width`` and bounds [−0.2, 0.3]."""
    rng = np.random.default_rng(seed)
    M = rng.normal(size=(n, n))
    return QP(
        H=M @ M.T + 0.1 * np.eye(n),
        g=rng.normal(size=n),
        C=rng.normal(size=(m, n)),
        l=-np.abs(rng.normal(size=m)) * width,
        u=np.abs(rng.normal(size=m)) * width,
        lb=-0.2 * np.ones(n),
        ub=0.3 * np.ones(n),
    )


def inactive_qp(seed: int, n: int = 6, m: int = 8) -> QP:
    """A random QP whose rows and bounds are 1 away from its unconstrained minimiser: none is active."""
    qp = random_qp(seed, n, m)
    z = np.linalg.solve(qp.H, -qp.g)
    cz = qp.C @ z
    return QP(H=qp.H, g=qp.g, C=qp.C, l=cz - 1.0, u=cz + 1.0, lb=z - 1.0, ub=z + 1.0)


def equality_qp(seed: int, n: int = 5, m: int = 4) -> QP:
    """A random QP with two equality rows besides its inequality rows and bounds."""
    qp = random_qp(seed, n, m)
    A = np.random.default_rng(seed + 1).normal(size=(2, n))
    return QP(H=qp.H, g=qp.g, C=qp.C, l=qp.l, u=qp.u, lb=qp.lb, ub=qp.ub, A=A, b=0.01 * np.ones(2))


def assert_kkt(result: QPResult, tol: float) -> None:
    """Found, and primal feasibility, stationarity and complementarity (signs included) each within ``tol``."""
    assert result.found, result.status
    assert result.primal_residual() <= tol, f"primal residual {result.primal_residual():.1e}"
    assert result.dual_residual() <= tol, f"dual residual {result.dual_residual():.1e}"
    assert result.complementarity() <= tol, f"complementarity {result.complementarity():.1e}"


def lifted_stage_qp(horizon: int, seed: int, spread: float = 0.1):
    """A multiple-shooting QP with defects: the paper's problem at the nodes of a random rollout moved by ``spread``."""
    from brachio import Robot
    from brachio.controllers import NMPCSettings, build_problem
    from brachio.controllers.shooting import at_nodes

    problem = build_problem(Robot(), NMPCSettings(horizon=horizon))
    rng = np.random.default_rng(seed)
    x0 = np.concatenate([rng.uniform(-2.5, 2.5, 3), rng.normal(0.0, 4.0, 3)])
    us = rng.uniform(-29.0, 29.0, (horizon, 2))
    nodes = problem.rollout(x0, us).xs + rng.normal(0.0, spread, (horizon + 1, x0.size))
    nodes[0] = x0
    return problem.linearize_stages(at_nodes(problem, nodes, us))
