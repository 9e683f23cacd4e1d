r"""The dual active-set method on the Riccati factors of a multiple-shooting QP (numba).

Goldfarb and Idnani's method as :func:`controllers.active_set.dual_active_set` runs it
on the condensed QP, with every product by the inverse condensed Hessian made by an
LQ solve (:func:`controllers.riccati_kernels.lq_solve`) on one Riccati factorisation
(:func:`controllers.riccati_kernels.factorize`). The constraints are numbered as the
stage rows, j·m + i for row i of stage j, then N·m + j·nu + c for the bound of
:math:`u_j[c]`. :class:`controllers.riccati.RiccatiSolver` calls it.
"""

from __future__ import annotations

import numba
import numpy as np

from .solvers.active_set import INEXACT, NO_STEP, NOT_POSITIVE_DEFINITE, SOLVED, TOO_MANY_ACTIVE, backward, cholesky, forward, ratio_test
from .riccati_kernels import factorize, lq_solve, reduced_gradient, row_value, row_values

_jit = numba.njit(cache=True, nogil=True)


@_jit
def _normal_dot(index, side, Cx, Cu, X, U):  # pragma: no cover - compiled
    """The signed normal of constraint ``index`` (a row j·m + i, or N·m + j·nu + c for a bound) applied to the trajectory (X, U)."""
    N, m, nx = Cx.shape
    nu = Cu.shape[2]
    if index < N * m:
        return side * row_value(Cx, Cu, X, U, index // m, index % m)
    k = index - N * m
    return side * U[k // nu, k % nu]


@_jit
def _set_normal(index, scale, Cx, Cu, qt, rt):  # pragma: no cover - compiled
    """Write ``scale`` times constraint ``index``'s normal into the linear terms qt, rt (``scale`` 0 clears them); returns its stage."""
    N, m, nx = Cx.shape
    nu = Cu.shape[2]
    if index < N * m:
        j, i = index // m, index % m
        for a in range(nx):
            qt[j, a] = scale * Cx[j, i, a]
        for c in range(nu):
            rt[j, c] = scale * Cu[j, i, c]
        return j
    k = index - N * m
    j = k // nu
    rt[j, k % nu] = scale
    return j


@_jit
def _most_violated(cz, l, u, U, lb, ub, active, tol):  # pragma: no cover - compiled
    """The inactive constraint violated most (index, side +1 upper / −1 lower, violation), or index −1."""
    N, m = cz.shape
    nu = U.shape[1]
    best, side, worst = -1, 0.0, 0.0
    for j in range(N):
        for i in range(m):
            if active[j * m + i]:
                continue
            over, under = cz[j, i] - u[j, i], l[j, i] - cz[j, i]
            if over > tol * (1.0 + abs(u[j, i])) and over > worst:
                best, side, worst = j * m + i, 1.0, over
            elif under > tol * (1.0 + abs(l[j, i])) and under > worst:
                best, side, worst = j * m + i, -1.0, under
    for j in range(N):
        for c in range(nu):
            k = N * m + j * nu + c
            if active[k]:
                continue
            over, under = U[j, c] - ub[j, c], lb[j, c] - U[j, c]
            if over > tol * (1.0 + abs(ub[j, c])) and over > worst:
                best, side, worst = k, 1.0, over
            elif under > tol * (1.0 + abs(lb[j, c])) and under > worst:
                best, side, worst = k, -1.0, under
    return best, side, worst


@_jit
def stage_active_set(
    A, B, Q, M, R, q, r, Cx, Cu, l, u, lb, ub, d, max_active, eps, K, Lu, X, U, w, w_box
):  # pragma: no cover - compiled
    r"""Solve the multiple-shooting QP by Goldfarb–Idnani steps on its Riccati factors, into X, U, w, w_box.

    The dual active-set method of :func:`controllers.active_set.dual_active_set`, in
    the condensed variables z but with every product by :math:`H^{-1}` made by
    :func:`lq_solve`: from the unconstrained minimiser, while a constraint p is
    violated by s > 0, its response :math:`v_p = H^{-1}n_p` (one LQ solve with its
    normal as the linear term), the active normals' values on it
    :math:`b = N_{\mathcal A}^Tv_p`, :math:`r = G^{-1}b` with the Gram matrix
    :math:`G = N_{\mathcal A}^TH^{-1}N_{\mathcal A}` (kept, one row per add), and the
    step :math:`\Delta z = -t(v_p - V_{\mathcal A}r)`, which lowers s by
    :math:`t(n_p^Tv_p - b^Tr)`; the multipliers move by :math:`-tr` and a full step
    adds p, a partial one drops the active constraint whose multiplier reaches zero.
    Each add costs one LQ solve and O(k·N) for k active constraints.

    Args:
        A..ub: The StageQP's arrays (rows l ≤ C_x x + C_u u ≤ u of shape (N, m), bounds (N, nu)).
        d: Its defects (N, nx), or no rows for none: they enter the unconstrained
            minimiser's LQ solve only (every step after it solves the dynamics without them),
            and X is the states' step with them.
        max_active: Give up with more active constraints than this, or after more than
            4·max_active + 8 steps.
        eps: Tolerance of the result, as :func:`controllers.active_set.dual_active_set`'s:
            stationarity (:func:`reduced_gradient`), violations and active
            constraints' distances to their bounds at most eps.
        K, Lu: Work for the factors, (N, nu, nx) and (N, nu, nu).
        X, U: The solution's trajectory (N, nx), (N, nu): U is the step of the controls.
        w, w_box: Multipliers (N, m), (N, nu), ProxSuite's signs.

    Returns:
        ``(status, steps, n_active)`` as the condensed method's.
    """
    N, nx, nu = B.shape
    m = Cx.shape[1]
    n_rows = N * m
    Pbar = np.empty((d.shape[0], nx, nx))
    if not factorize(A, B, Q, M, R, K, Lu, Pbar):
        return NOT_POSITIVE_DEFINITE, 0, 0
    kff = np.empty((N, nu))
    lq_solve(A, B, K, Lu, q, r, N - 1, kff, X, U, M, Pbar, d)  # the unconstrained minimiser z = −H⁻¹g
    cz = np.empty((N, m))
    row_values(Cx, Cu, X, U, cz)
    Kmax = max_active
    index = np.empty(Kmax, dtype=np.int64)
    sides = np.empty(Kmax)
    mu = np.empty(Kmax)
    VX = np.empty((Kmax, N, nx))  # the active constraints' responses H⁻¹n_a
    VU = np.empty((Kmax, N, nu))
    gram = np.empty((Kmax, Kmax))
    F = np.empty((Kmax, Kmax))
    bvec = np.empty(Kmax)
    rvec = np.empty(Kmax)
    active = np.zeros(n_rows + N * nu, dtype=np.bool_)
    qt = np.zeros((N, nx))
    rt = np.zeros((N, nu))
    PX = np.empty((N, nx))
    PU = np.empty((N, nu))
    DX = np.empty((N, nx))
    DU = np.empty((N, nu))
    k = 0
    steps = 0
    max_steps = 4 * Kmax + 8
    while True:
        p, side, s = _most_violated(cz, l, u, U, lb, ub, active, 1e-12)
        if p < 0:
            break
        if k == Kmax:
            return TOO_MANY_ACTIVE, steps, k
        stage = _set_normal(p, -side, Cx, Cu, qt, rt)  # the LQ's z is −H⁻¹(linear term)
        lq_solve(A, B, K, Lu, qt, rt, stage, kff, PX, PU, M, Pbar, d[:0])
        _set_normal(p, 0.0, Cx, Cu, qt, rt)
        npv = _normal_dot(p, side, Cx, Cu, PX, PU)
        for a in range(k):
            bvec[a] = _normal_dot(index[a], sides[a], Cx, Cu, PX, PU)
        mu_p = 0.0
        while True:  # partial steps (each drops a constraint) until the full step adds p
            steps += 1
            if steps > max_steps:
                return TOO_MANY_ACTIVE, steps, k
            if k and not cholesky(gram[:k, :k], F[:k, :k]):
                return NO_STEP, steps, k  # dependent active normals
            for a in range(k):
                rvec[a] = bvec[a]
            if k:
                forward(F[:k, :k], rvec[:k], rvec[:k])
                backward(F[:k, :k], rvec[:k], rvec[:k])
            dd = npv
            for a in range(k):
                dd -= bvec[a] * rvec[a]
            full = s / dd if dd > 1e-14 * npv else np.inf
            partial, drop = ratio_test(mu, rvec, k)
            step = min(full, partial)
            if step == np.inf:
                return NO_STEP, steps, k  # p cannot be satisfied: the QP is infeasible
            if full < np.inf:
                for j in range(N):
                    for e in range(nx):
                        t = PX[j, e]
                        for a in range(k):
                            t -= rvec[a] * VX[a, j, e]
                        DX[j, e] = t
                    for c in range(nu):
                        t = PU[j, c]
                        for a in range(k):
                            t -= rvec[a] * VU[a, j, c]
                        DU[j, c] = t
                for j in range(N):
                    for e in range(nx):
                        X[j, e] -= step * DX[j, e]
                    for c in range(nu):
                        U[j, c] -= step * DU[j, c]
                row_values(Cx, Cu, X, U, cz)
                s -= step * dd
            for a in range(k):
                mu[a] -= step * rvec[a]
            mu_p += step
            if full <= partial:  # p is satisfied: it joins the active set
                index[k], sides[k], mu[k] = p, side, mu_p
                VX[k] = PX
                VU[k] = PU
                for a in range(k):
                    gram[k, a] = gram[a, k] = bvec[a]
                gram[k, k] = npv
                active[p] = True
                k += 1
                break
            active[index[drop]] = False  # a multiplier reached zero: drop its constraint
            for a in range(drop, k - 1):
                index[a], sides[a], mu[a], bvec[a] = index[a + 1], sides[a + 1], mu[a + 1], bvec[a + 1]
                VX[a] = VX[a + 1]
                VU[a] = VU[a + 1]
            for a in range(drop, k - 1):
                for b in range(k):
                    gram[a, b] = gram[a + 1, b]
            for b in range(drop, k - 1):
                for a in range(k - 1):
                    gram[a, b] = gram[a, b + 1]
            k -= 1
    # The multipliers in ProxSuite's signs, then the check of the result.
    w[:] = 0.0
    w_box[:] = 0.0
    for a in range(k):
        value = sides[a] * max(mu[a], 0.0)
        j = index[a]
        if j < n_rows:
            w[j // m, j % m] = value
        else:
            w_box[(j - n_rows) // nu, (j - n_rows) % nu] = value
    grad = np.empty((N, nu))
    reduced_gradient(A, B, Q, M, R, q, r, Cx, Cu, X, U, w, w_box, grad)
    for j in range(N):  # written so that a NaN fails
        for c in range(nu):
            if not abs(grad[j, c]) <= eps:
                return INEXACT, steps, k
            if not (U[j, c] - ub[j, c] <= eps and lb[j, c] - U[j, c] <= eps):
                return INEXACT, steps, k
        for i in range(m):
            if not (cz[j, i] - u[j, i] <= eps and l[j, i] - cz[j, i] <= eps):
                return INEXACT, steps, k
    for a in range(k):  # complementarity: every active constraint on its bound
        j = index[a]
        if j < n_rows:
            value = cz[j // m, j % m]
            bound = u[j // m, j % m] if sides[a] > 0.0 else l[j // m, j % m]
        else:
            value = U[(j - n_rows) // nu, (j - n_rows) % nu]
            bound = ub[(j - n_rows) // nu, (j - n_rows) % nu] if sides[a] > 0.0 else lb[(j - n_rows) // nu, (j - n_rows) % nu]
        if not abs(value - bound) <= eps:
            return INEXACT, steps, k
    return SOLVED, steps, k


__all__ = ["stage_active_set"]
