"""Tests of the Gram products from half LQ solves: g_aᵀH⁻¹g_b of constraint normals, against the condensed Hessian."""

import numpy as np

from brachio import Robot
from brachio.controllers import NMPCSettings, build_problem
from brachio.controllers.riccati_kernels import factorize
from brachio.controllers.stage_gram import gram_dot, half_response


def test_the_products_of_normals_are_those_of_the_inverse_condensed_hessian():
    """For rows and bounds at any stages and sides, gram_dot of their half responses equals ñ_aᵀH⁻¹ñ_b to 1e-12 (relative)."""
    problem = build_problem(Robot(), NMPCSettings(horizon=30))
    rng = np.random.default_rng(4)
    x0 = np.concatenate([rng.uniform(-2.0, 2.0, 3), rng.normal(0.0, 3.0, 3)])
    qp = problem.linearize_stages(problem.rollout(x0, rng.uniform(-20.0, 20.0, (30, 2)), derivatives=True))
    N, nx, nu = qp.B.shape
    m = qp.l.shape[1]
    K, Lu = np.empty((N, nu, nx)), np.empty((N, nu, nu))
    assert factorize(qp.A, qp.B, qp.Q, qp.M, qp.R, K, Lu, np.empty((0, nx, nx)))
    condensed = qp.to_condensed()
    H_inv = np.linalg.inv(condensed.H)
    picks = rng.choice(N * m + N * nu, 25, replace=False)
    sides = rng.choice([-1.0, 1.0], picks.size)
    normals, halves = [], []
    for index, side in zip(picks, sides):
        normal = np.zeros(N * nu)
        if index < N * m:
            normal = condensed.C[qp.order[index]].copy()
        else:
            normal[index - N * m] = 1.0
        normals.append(side * normal)
        Y = np.full((N, nu), np.nan)  # past its stage a half response is not written, nor read
        halves.append((Y, half_response(qp.A, qp.B, K, Lu, index, side, qp.Cx, qp.Cu, Y)))
    exact = np.array(normals) @ H_inv @ np.array(normals).T
    got = np.array([[gram_dot(Ya, sa, Yb, sb) for Yb, sb in halves] for Ya, sa in halves])
    assert np.max(np.abs(got - exact)) <= 1e-12 * np.max(np.abs(exact))
