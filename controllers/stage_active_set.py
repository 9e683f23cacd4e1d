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
from .riccati_kernels import factorize, lq_solve, reduced_gradient, row_values
from .stage_gram import add_normal, gram_dot, half_response

_jit = numba.njit(cache=True, nogil=True)


@_jit
def guessed_set(w, order, w_box, tol):  # pragma: no cover - compiled
    """The constraints and sides (+1 upper, −1 lower: ProxSuite's signs) of the multipliers above ``tol`` in magnitude: the rows'
    ``w`` in the condensed order (``order`` their stage numbers' places; or empty), then the bounds' ``w_box`` (or empty)."""
    n_rows = order.shape[0]
    index = np.empty(w.shape[0] + w_box.shape[0], dtype=np.int64)
    side = np.empty(index.shape[0])
    k = 0
    for row in range(w.shape[0]):  # empty, or one a row
        value = w[order[row]]
        if abs(value) > tol:
            index[k], side[k] = row, 1.0 if value > 0.0 else -1.0
            k += 1
    for bound in range(w_box.shape[0]):
        if abs(w_box[bound]) > tol:
            index[k], side[k] = n_rows + bound, 1.0 if w_box[bound] > 0.0 else -1.0
            k += 1
    return index[:k], side[:k]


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
def _violation(index, side, cz, l, u, U, lb, ub):  # pragma: no cover - compiled
    r"""How far the current point is past constraint ``index``'s side (+1 upper, −1 lower): :math:`\pm(n^Tz - \text{bound})`; nan for an infinite bound."""
    N, m = cz.shape
    nu = U.shape[1]
    if index < N * m:
        j, i = index // m, index % m
        value, bound = cz[j, i], (u[j, i] if side > 0.0 else l[j, i])
    else:
        k = index - N * m
        j, c = k // nu, k % nu
        value, bound = U[j, c], (ub[j, c] if side > 0.0 else lb[j, c])
    if not np.isfinite(bound):
        return np.nan
    return side * (value - bound)


@_jit
def _move(A, B, K, Lu, M, Pbar, d0, Cx, Cu, index, sides, coef, n, kff, qt, rt, DX, DU):  # pragma: no cover - compiled
    r"""The step :math:`H^{-1}\sum_{a<n} c_a\tilde n_a` of n signed normals (:math:`\tilde n_a = \pm n_a`: ``index``, ``sides``;
    :math:`c_a`: ``coef``) by one LQ solve without the defects (``d0`` no rows), into DX, DU."""
    last = 0
    for a in range(n):
        last = max(last, add_normal(index[a], -coef[a] * sides[a], Cx, Cu, qt, rt))  # the LQ's z is −H⁻¹(linear term)
    lq_solve(A, B, K, Lu, qt, rt, last, kff, DX, DU, M, Pbar, d0)
    for j in range(last + 1):  # the linear terms back to zero
        qt[j] = 0.0
        rt[j] = 0.0


@_jit
def _remove(drop, k, index, sides, mu, bvec, coef, stage, Y, gram):  # pragma: no cover - compiled
    """Remove active constraint ``drop`` of k from the working arrays (the Gram matrix's row and column too)."""
    for a in range(drop, k - 1):
        index[a], sides[a], mu[a], bvec[a], stage[a] = index[a + 1], sides[a + 1], mu[a + 1], bvec[a + 1], stage[a + 1]
        coef[a] = coef[a + 1]
        Y[a] = Y[a + 1]
    for a in range(drop, k - 1):
        for b in range(k):
            gram[a, b] = gram[a + 1, b]
    for b in range(drop, k - 1):
        for a in range(k - 1):
            gram[a, b] = gram[a, b + 1]


@_jit
def _warm_start(
    A, B, K, Lu, M, Pbar, d0, Cx, Cu, l, u, lb, ub, X, U, cz, start, start_side, index, sides, mu, stage, Y, gram, F, rvec, bvec, kff, qt, rt, DX, DU
):  # pragma: no cover - compiled
    r"""Start from the guessed working set: the minimiser with its constraints as equalities, those of negative multiplier dropped.

    With :math:`\tilde N` the guessed constraints' signed normals and s their violations at the
    unconstrained minimiser :math:`z_0`, the multipliers solve :math:`G\mu = s`
    (:math:`G = \tilde N^TH^{-1}\tilde N`, :mod:`controllers.stage_gram`); while some
    :math:`\mu_a < 0` their constraints leave (all at once: a round costs a Cholesky factor
    of G) and μ is solved again. The point
    :math:`z = z_0 - H^{-1}\tilde N\mu` (one LQ solve) then meets the rest as equalities with
    μ ≥ 0: the optimum of the QP with those constraints alone, the dual-feasible pair the
    Goldfarb–Idnani steps start from. Moves X, U, cz there; returns how many are active (0: a
    cold start, when the normals are dependent or none is left).
    """
    Kmax = index.shape[0]
    k = 0
    for g in range(start.shape[0]):
        if k == Kmax:
            break
        s = _violation(start[g], start_side[g], cz, l, u, U, lb, ub)
        if np.isnan(s):
            continue
        index[k], sides[k], bvec[k] = start[g], start_side[g], s
        stage[k] = half_response(A, B, K, Lu, start[g], start_side[g], Cx, Cu, Y[k])
        for a in range(k + 1):
            gram[k, a] = gram[a, k] = gram_dot(Y[a], stage[a], Y[k], stage[k])
        k += 1
    while k:
        if not cholesky(gram[:k, :k], F[:k, :k]):
            return 0
        for a in range(k):
            rvec[a] = bvec[a]
        forward(F[:k, :k], rvec[:k], rvec[:k])
        backward(F[:k, :k], rvec[:k], rvec[:k])
        negative = False
        for a in range(k - 1, -1, -1):  # from the end, so that removing one moves none still to test
            if rvec[a] < 0.0:
                negative = True
                _remove(a, k, index, sides, rvec, bvec, mu, stage, Y, gram)
                k -= 1
        if not negative:
            break
    if k == 0:
        return 0
    for a in range(k):
        mu[a] = rvec[a]
    _move(A, B, K, Lu, M, Pbar, d0, Cx, Cu, index, sides, mu, k, kff, qt, rt, DX, DU)
    for j in range(X.shape[0]):
        for e in range(X.shape[1]):
            X[j, e] -= DX[j, e]
        for c in range(U.shape[1]):
            U[j, c] -= DU[j, c]
    row_values(Cx, Cu, X, U, cz)
    return k


@_jit
def stage_active_set(
    A, B, Q, M, R, q, r, Cx, Cu, l, u, lb, ub, d, max_active, eps, K, Lu, X, U, w, w_box, start, start_side
):  # pragma: no cover - compiled
    r"""Solve the multiple-shooting QP by Goldfarb–Idnani steps on its Riccati factors, into X, U, w, w_box.

    The dual active-set method of :func:`controllers.active_set.dual_active_set`, in
    the condensed variables z but with every product by :math:`H^{-1}` made on the Riccati
    factors: from the unconstrained minimiser (or the warm start's point, :func:`_warm_start`),
    while a constraint p is violated by s > 0, the products of its normal with the active
    ones' :math:`b = N_{\mathcal A}^TH^{-1}n_p` and :math:`n_p^TH^{-1}n_p` (half an LQ solve
    and dot products, :mod:`controllers.stage_gram`), :math:`r = G^{-1}b` with the Gram matrix
    :math:`G = N_{\mathcal A}^TH^{-1}N_{\mathcal A}` (kept, one row per add), and the
    step :math:`\Delta z = -tH^{-1}(n_p - N_{\mathcal A}r)`, which lowers s by
    :math:`t(n_p^TH^{-1}n_p - b^Tr)`; the multipliers move by :math:`-tr` and a full step
    adds p, a partial one drops the active constraint whose multiplier reaches zero. The
    steps made while adding p are summed and taken at once when p joins (one LQ solve).
    Each add costs one LQ solve, half of one, and O(k·N·nu) for k active constraints.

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
        start, start_side: A guess of the active set (constraint numbers as above, and sides
            +1 upper, −1 lower; empty for a cold start), e.g. the last QP's shifted. Only the
            work depends on it: the method ends at the QP's unique solution from any start.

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
    stage = np.empty(Kmax, dtype=np.int64)
    Y = np.empty((Kmax, N, nu))  # the active constraints' half responses (controllers/stage_gram.py)
    YP = np.empty((N, nu))
    gram = np.empty((Kmax, Kmax))
    F = np.empty((Kmax, Kmax))
    bvec = np.empty(Kmax)
    rvec = np.empty(Kmax)
    active = np.zeros(n_rows + N * nu, dtype=np.bool_)
    qt = np.zeros((N, nx))
    rt = np.zeros((N, nu))
    DX = np.empty((N, nx))
    DU = np.empty((N, nu))
    coef = np.empty(Kmax)
    d_index, d_side, d_coef = np.empty(Kmax, dtype=np.int64), np.empty(Kmax), np.empty(Kmax)  # dropped while adding one
    t_index, t_side, t_coef = np.empty(2 * Kmax + 1, dtype=np.int64), np.empty(2 * Kmax + 1), np.empty(2 * Kmax + 1)
    k = 0
    if start.shape[0] and Kmax:
        k = _warm_start(
            A, B, K, Lu, M, Pbar, d[:0], Cx, Cu, l, u, lb, ub, X, U, cz, start, start_side, index, sides, mu, stage, Y, gram, F, rvec, bvec, kff, qt, rt, DX, DU
        )  # fmt: skip
        for a in range(k):
            active[index[a]] = True
    steps = 0
    max_steps = 4 * Kmax + 8
    while True:
        p, side, s = _most_violated(cz, l, u, U, lb, ub, active, 1e-12)
        if p < 0:
            break
        if k == Kmax:
            return TOO_MANY_ACTIVE, steps, k
        stage_p = half_response(A, B, K, Lu, p, side, Cx, Cu, YP)
        npv = gram_dot(YP, stage_p, YP, stage_p)
        for a in range(k):
            bvec[a] = gram_dot(Y[a], stage[a], YP, stage_p)
        # The primal moves once p is added, by the partial steps' sum (one LQ solve):
        # Δz = −H⁻¹(c_p ñ_p − Σ c_a ñ_a), c_p = Σ t, c_a = Σ t·r_a over the steps, dropped ones' too.
        mu_p = c_p = 0.0
        n_dropped = 0
        for a in range(k):
            coef[a] = 0.0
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
                c_p += step
                for a in range(k):
                    coef[a] += step * rvec[a]
                s -= step * dd
            for a in range(k):
                mu[a] -= step * rvec[a]
            mu_p += step
            if full <= partial:  # p is satisfied: it joins the active set
                n = 0
                for a in range(k):
                    t_index[n], t_side[n], t_coef[n] = index[a], sides[a], -coef[a]
                    n += 1
                for a in range(n_dropped):
                    t_index[n], t_side[n], t_coef[n] = d_index[a], d_side[a], -d_coef[a]
                    n += 1
                t_index[n], t_side[n], t_coef[n] = p, side, c_p
                _move(A, B, K, Lu, M, Pbar, d[:0], Cx, Cu, t_index, t_side, t_coef, n + 1, kff, qt, rt, DX, DU)
                for j in range(N):
                    for e in range(nx):
                        X[j, e] -= DX[j, e]
                    for c in range(nu):
                        U[j, c] -= DU[j, c]
                row_values(Cx, Cu, X, U, cz)
                index[k], sides[k], mu[k], stage[k] = p, side, mu_p, stage_p
                Y[k, : stage_p + 1] = YP[: stage_p + 1]
                for a in range(k):
                    gram[k, a] = gram[a, k] = bvec[a]
                gram[k, k] = npv
                active[p] = True
                k += 1
                break
            active[index[drop]] = False  # a multiplier reached zero: drop its constraint
            d_index[n_dropped], d_side[n_dropped], d_coef[n_dropped] = index[drop], sides[drop], coef[drop]
            n_dropped += 1
            _remove(drop, k, index, sides, mu, bvec, coef, stage, Y, gram)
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


__all__ = ["guessed_set", "stage_active_set"]
