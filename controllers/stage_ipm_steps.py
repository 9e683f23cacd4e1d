r"""Pieces of the interior point of :mod:`controllers.stage_ipm_kernels` (numba): the folded
stage weights, the step to the boundary, the centrality safeguard and the kept best point.
"""

from __future__ import annotations

import numba
import numpy as np

_jit = numba.njit(cache=True, nogil=True)

CENTRALITY = 1e-3  # smallest λt kept, relative to the mean (see keep_central)
ACCEPTED = 4


@_jit
def fold(Q, M, R, Cx, Cu, omega, omega_box, Qt, Mt, Rt):  # pragma: no cover - compiled
    r"""The Newton step's stage weights: :math:`\tilde Q = Q + C_x^T\Omega C_x`, :math:`\tilde M = M + C_u^T\Omega C_x`, :math:`\tilde R = R + C_u^T\Omega C_u + \Omega_b`."""
    N, m, nx = Cx.shape
    nu = Cu.shape[2]
    for j in range(N):
        Qt[j] = Q[j]
        Mt[j] = M[j]
        Rt[j] = R[j]
        for i in range(m):
            if omega[j, i] != 0.0:
                _add_outer(Qt[j], omega[j, i], Cx[j, i], Cx[j, i])
                _add_outer(Mt[j], omega[j, i], Cu[j, i], Cx[j, i])
                _add_outer(Rt[j], omega[j, i], Cu[j, i], Cu[j, i])
        for c in range(nu):
            Rt[j, c, c] += omega_box[j, c]


@numba.njit(cache=True, nogil=True, inline="always")
def _add_outer(T, weight, x, y):  # pragma: no cover - compiled
    """T += weight·x yᵀ, skipping the zero entries of x (the rows are mostly unit vectors)."""
    for a in range(x.shape[0]):
        wa = weight * x[a]
        if wa != 0.0:
            for b in range(y.shape[0]):
                T[a, b] += wa * y[b]


@_jit
def max_step(t, dt, alpha):  # pragma: no cover - compiled
    """The largest step ≤ alpha keeping t + step·dt ≥ 0 (t > 0)."""
    if dt < 0.0:
        limit = -t / dt
        if limit < alpha:
            return limit
    return alpha


@_jit
def keep_central(has, is_soft, t, lam, S, lam_s, n_ineq):  # pragma: no cover - compiled
    r"""Raise each slack (t, or s) whose :math:`\lambda t` fell below ``CENTRALITY`` times the mean to that bound.

    Without it a few products race to 1e-17 while the others lag, and the weights
    :math:`\lambda/t` of the former wreck the recursion's rounding before the latter
    converge; the primal residual the raise makes is the next step's to remove.
    """
    N, p, _ = t.shape
    m = S.shape[1]
    mu = 0.0
    for j in range(N):
        for k in range(p):
            for side in range(2):
                if has[j, k, side]:
                    mu += lam[j, k, side] * t[j, k, side]
        for i in range(m):
            if is_soft[j, i]:
                mu += lam_s[j, i] * S[j, i]
    floor = CENTRALITY * mu / max(n_ineq, 1)
    for j in range(N):
        for k in range(p):
            for side in range(2):
                if has[j, k, side] and lam[j, k, side] * t[j, k, side] < floor:
                    t[j, k, side] = floor / lam[j, k, side]
        for i in range(m):
            if is_soft[j, i] and lam_s[j, i] * S[j, i] < floor:
                S[j, i] = floor / lam_s[j, i]


@_jit
def best_point(best, best_residual, bX, bU, bS, bw, X, U, S, w, status, iteration, residual):  # pragma: no cover - compiled
    """The kept best point into X, U, S, w and ``(ACCEPTED, iteration, its residual)``, or ``(status, iteration, residual)`` without one."""
    if not np.isfinite(best):
        return status, iteration, residual
    X[:] = bX
    U[:] = bU
    S[:] = bS
    w[:] = bw
    return ACCEPTED, iteration, best_residual


__all__ = ["ACCEPTED", "CENTRALITY", "best_point", "fold", "keep_central", "max_step"]
