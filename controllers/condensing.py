r"""The one compiled condensing (numba): every term's per-knot blocks into the horizon's QP.

The inputs are the block array ``Y`` of :mod:`controllers.terms` (row: residual, its
Jacobian in :math:`x_j`, its Jacobian in :math:`u_{j-1}`) and its layout ``index``
(each term's first row, first knot and size), whatever the terms are. For a cost term of
weight :math:`W = L^TL`, the scaled rows :math:`e = Lr`, :math:`E_x = LJ_x`,
:math:`E_u = LJ_u` of knot j give its Gauss–Newton blocks

.. math::

    G_j = 2E_x^TE_x,\ M_j = 2E_u^TE_x,\ R_j = 2E_u^TE_u,\ h_j = 2E_x^Te,\ r_j = 2E_u^Te,

summed over the terms (:func:`knot_objective`), condensed by the sensitivities
:math:`S_j = \partial x_j/\partial z` (:func:`condensed_objective`); a constraint's row
becomes :math:`J_xS_j\Delta + J_u\Delta_{j-1}` with bounds :math:`l - c_j`,
:math:`u - c_j` (:func:`constraint_rows`). A row that no decision moves (entries all at
most ``FREE_ROW``) is left free (±inf) and out of the violations.

No compiled helpers inside the loops: a call between compiled functions that pass
arrays costs about 80 ns, inlined or not (``docs/design.md``, compiled kernels).
"""

from __future__ import annotations

import numpy as np

from .kernels import FREE_ROW, all_finite, jit, sensitivities, step_bounds, total_and_largest, transposed_product
from .kkt import kkt_residuals


@jit
def cost_value(index, n_costs, L, Y):  # pragma: no cover - compiled
    r""":math:`\Phi = \sum_t\sum_j \|L_tr_{t,j}\|^2` of the cost terms [cost]."""
    total = 0.0
    for t in range(n_costs):
        m = index[2, t]
        for row0 in range(index[0, t], index[0, t + 1], m):
            for a in range(m):
                s = 0.0
                for b in range(m):
                    s += L[t, a, b] * Y[row0 + b, 0]
                total += s * s
    return total


@jit
def knot_objective(index, n_costs, L, Y, G, h, M, R, r):  # pragma: no cover - compiled
    r"""The Gauss–Newton blocks of the module docstring per knot (row j − 1), into G, h, M, R, r.

    With G of shape (0, ...), only h and r (the gradient needs no Hessian).

    Returns:
        True when some :math:`M_j` is not zero (a cost of both a state and a control).
    """
    N, nx = h.shape
    nu = r.shape[1]
    hessian = G.shape[0] == N
    ex = np.empty(nx)
    eu = np.empty(nu)
    cross = False
    for j in range(N):
        for i in range(nx):
            h[j, i] = 0.0
            if hessian:
                for k in range(nx):
                    G[j, i, k] = 0.0
        for a in range(nu):
            r[j, a] = 0.0
            for b in range(nu):
                R[j, a, b] = 0.0
            if hessian:
                for b in range(nx):
                    M[j, a, b] = 0.0
    for t in range(n_costs):
        m = index[2, t]
        row0 = index[0, t]
        for j in range(index[1, t], N):
            for a in range(m):
                e = 0.0
                for b in range(m):
                    e += L[t, a, b] * Y[row0 + b, 0]
                for c in range(nx):
                    w = 0.0
                    for b in range(m):
                        w += L[t, a, b] * Y[row0 + b, 1 + c]
                    ex[c] = w
                control = False
                for c in range(nu):
                    w = 0.0
                    for b in range(m):
                        w += L[t, a, b] * Y[row0 + b, 1 + nx + c]
                    eu[c] = w
                    control = control or w != 0.0
                for c1 in range(nx):
                    if ex[c1] == 0.0:
                        continue
                    h[j, c1] += 2.0 * ex[c1] * e
                    if hessian:
                        for c2 in range(nx):
                            G[j, c1, c2] += 2.0 * ex[c1] * ex[c2]
                if not control:
                    continue
                for c1 in range(nu):
                    if eu[c1] == 0.0:
                        continue
                    r[j, c1] += 2.0 * eu[c1] * e
                    if hessian:
                        for c2 in range(nu):
                            R[j, c1, c2] += 2.0 * eu[c1] * eu[c2]
                        for c2 in range(nx):
                            if ex[c2] != 0.0:
                                M[j, c1, c2] += 2.0 * eu[c1] * ex[c2]
                                cross = True
            row0 += m
    return cross


@jit
def condensed_objective(index, n_costs, L, Y, A, B, S, H, g):  # pragma: no cover - compiled
    r"""Gauss–Newton :math:`H` and :math:`g = \nabla\Phi` of every cost term, by backward condensing.

    From the blocks of :func:`knot_objective`, with :math:`P_N = G_N`,
    :math:`P_k = G_k + A_k^TP_{k+1}A_k`, :math:`\lambda_N = h_N`,
    :math:`\lambda_k = h_k + A_k^T\lambda_{k+1}`,

    .. math::

        H_{ab} = S_{b+1}[:, a]^T P_{b+1} B_b \ (a \le b) + [a = b]R_{b+1}
            + (M_{b+1}S_{b+1})_{ab} + (M_{a+1}S_{a+1})_{ba}, \qquad
        g_b = B_b^T\lambda_{b+1} + r_{b+1},

    :math:`O(N^2 n_x n_u^2)` work instead of the :math:`O(N^3)` product :math:`E^TE`.
    With H of shape (0, 0), only g (S unused).
    """
    N, nx, nu = B.shape
    hessian = H.shape[0] == N * nu
    G = np.zeros((N if hessian else 0, nx, nx))
    h = np.empty((N, nx))
    M = np.empty((N if hessian else 0, nu, nx))
    R = np.empty((N, nu, nu))
    r = np.empty((N, nu))
    cross = knot_objective(index, n_costs, L, Y, G, h, M, R, r)
    for i in range(H.shape[0]):
        for k in range(H.shape[1]):
            H[i, k] = 0.0
    for j in range(N):
        for a in range(nu):
            g[j * nu + a] = r[j, a]
            if hessian:
                for b in range(nu):
                    H[j * nu + a, j * nu + b] = R[j, a, b]
    if hessian and cross:
        for b in range(N):  # (M_{b+1} S_{b+1}) in block row b, and its transpose
            for a in range(nu):
                for c in range((b + 1) * nu):
                    w = 0.0
                    for i in range(nx):
                        w += M[b, a, i] * S[b, i, c]
                    H[b * nu + a, c] += w
                    H[c, b * nu + a] += w
    P = G[N - 1].copy() if hessian else np.zeros((nx, nx))
    lam = h[N - 1].copy()
    T = np.zeros((nx, nu))
    AP = np.zeros((nx, nx))
    new_lam = np.zeros(nx)
    column = np.empty(N * nu)
    for b in range(N - 1, -1, -1):
        # P, lam are P_{b+1}, λ_{b+1}; T = P_{b+1} B_b.
        for k in range(nu):
            w = 0.0
            for i in range(nx):
                w += B[b, i, k] * lam[i]
            g[b * nu + k] += w
        if b:
            for i in range(nx):
                w = h[b - 1, i]
                for p in range(nx):
                    w += A[b, p, i] * lam[p]
                new_lam[i] = w
        if not hessian:
            for i in range(nx):
                lam[i] = new_lam[i]
            continue
        for i in range(nx):
            for k in range(nu):
                w = 0.0
                for p in range(nx):
                    w += P[i, p] * B[b, p, k]
                T[i, k] = w
        width = (b + 1) * nu
        for k in range(nu):
            # column[c] = (S_b^T T)[c, k], summed over i in order, along contiguous rows of S_b
            for c in range(width):
                column[c] = 0.0
            for i in range(nx):
                t = T[i, k]
                for c in range(width):
                    column[c] += S[b, i, c] * t
            for c in range(width):
                H[c, b * nu + k] += column[c]
            for c in range(b * nu):
                H[b * nu + k, c] += column[c]
        if b:
            # P_b = G_b + A_b^T P_{b+1} A_b, λ_b = h_b + A_b^T λ_{b+1} (knot b is row b − 1).
            transposed_product(A[b], P, AP)
            for i in range(nx):
                lam[i] = new_lam[i]
                for k in range(nx):
                    w = G[b - 1, i, k]
                    for p in range(nx):
                        w += AP[i, p] * A[b, p, k]
                    P[i, k] = w


@jit
def constraint_rows(index, n_costs, lower, upper, Y, S, C, l, u, free):  # pragma: no cover - compiled
    r"""Rows :math:`J_xS_j\Delta + J_u\Delta_{j-1}` with bounds :math:`l - c_j`, :math:`u - c_j`, into C, l, u, ``free``.

    Only the first (j + 1)·nu columns of knot j's rows can be nonzero (S is block lower
    triangular, zero past them); a row of a single unit entry in :math:`J_x` (a state
    limit) is a copy of a row of S.
    """
    N, nx, n = S.shape
    nu = n // N
    offset = index[0, n_costs]
    for t in range(n_costs, index.shape[1] - 1):
        m = index[2, t]
        row = index[0, t]
        for j in range(index[1, t], N):
            width = (j + 1) * nu
            for a in range(m):
                q = row - offset
                unit = -1
                entries = 0
                for c in range(nx + nu):
                    if Y[row, 1 + c] != 0.0:
                        entries += 1
                        unit = c
                if entries == 1 and unit < nx and Y[row, 1 + unit] == 1.0:
                    for z in range(n):
                        C[q, z] = S[j, unit, z]
                else:
                    for z in range(width):
                        C[q, z] = 0.0
                    for c in range(nx):
                        d = Y[row, 1 + c]
                        if d != 0.0:
                            for z in range(width):
                                C[q, z] += d * S[j, c, z]
                    for z in range(width, n):
                        C[q, z] = 0.0
                    for c in range(nu):
                        C[q, j * nu + c] += Y[row, 1 + nx + c]
                moves = False
                for z in range(width):
                    if abs(C[q, z]) > FREE_ROW:
                        moves = True
                        break
                free[q] = not moves
                if moves:
                    l[q] = lower[q] - Y[row, 0]
                    u[q] = upper[q] - Y[row, 0]
                else:
                    l[q] = -np.inf
                    u[q] = np.inf
                row += 1


@jit
def violation(n_costs, index, lower, upper, Y, free, out):  # pragma: no cover - compiled
    r"""Violations :math:`\max(c - u, l - c, 0)` of the constraint rows in the QP's order (0 on rows flagged free)."""
    offset = index[0, n_costs]
    flagged = free.shape[0] == out.shape[0]
    for q in range(out.shape[0]):
        c = Y[offset + q, 0]
        v = max(c - upper[q], lower[q] - c, 0.0)
        if flagged and free[q]:
            v = 0.0
        out[q] = v


@jit
def cost_and_violation(index, n_costs, L, lower, upper, Y, free, rows):  # pragma: no cover - compiled
    r"""``(Φ, Σ violations)``: :func:`cost_value` and, with ``rows``, the sum of :func:`violation` (0 without).

    The ℓ1 merit's two numbers at a line-search trial; the cost alone for a plan's.
    """
    out = np.empty(lower.shape[0] if rows else 0)
    violation(n_costs, index, lower, upper, Y, free, out)
    return cost_value(index, n_costs, L, Y), total_and_largest(out)[0]


@jit
def linearization(index, n_costs, L, lower, upper, Y, A, B, us, lo, hi, S, H, g, C, l, u, free, lb, ub, out, check, w, w_box):  # pragma: no cover
    r"""The QP of :meth:`HorizonProblem.linearize`, its rows' violations (into ``out``) and the NLP's KKT residuals, in one call.

    :func:`sensitivities` into S, :func:`condensed_objective` into H and g (g alone when
    H has shape (0, 0): the KKT test), :func:`constraint_rows` into C, l, u and
    ``free``, the step's box into lb, ub (``lo``, ``hi``: the controls' box),
    :func:`violation`, and the KKT residuals with the multipliers ``w``, ``w_box`` (size
    0: absent) at Δ = 0 (:func:`controllers.kkt.kkt_residuals`). One compiled function
    for both uses, so that it is compiled once. An output array of the wrong shape
    (e.g. size 0, for the KKT test, which keeps none) is replaced by one of its own.

    Returns:
        ``(finite, stationarity, primal, complementarity, cost)``; ``finite``: with ``check``,
        True when H, g and C are finite (True without ``check``); ``cost``: :func:`cost_value`
        of Y, the point's Φ (the SQP's first merit needs it, and the rows are at hand).
    """
    N, nx, nu = B.shape
    n, m = N * nu, lower.shape[0]
    if S.shape[0] != N or S.shape[2] != n:
        S = np.empty((N, nx, n))
    if g.shape[0] != n:
        g = np.empty(n)
    if C.shape[0] != m or C.shape[1] != n:
        C = np.empty((m, n))
    if l.shape[0] != m:
        l, u, free, out = np.empty(m), np.empty(m), np.empty(m, dtype=np.bool_), np.empty(m)
    if lb.shape[0] != n:
        lb, ub = np.empty(n), np.empty(n)
    sensitivities(A, B, S)
    condensed_objective(index, n_costs, L, Y, A, B, S, H, g)
    constraint_rows(index, n_costs, lower, upper, Y, S, C, l, u, free)
    step_bounds(lo, hi, us, lb, ub)
    violation(n_costs, index, lower, upper, Y, free, out)
    finite = not check or (all_finite(H, g) and all_finite(C, g))
    stat, primal, comp = kkt_residuals(H, g, C, l, u, lb, ub, np.empty(0), w, w_box)
    return finite, stat, primal, comp, cost_value(index, n_costs, L, Y)


__all__ = [
    "condensed_objective",
    "constraint_rows",
    "cost_and_violation",
    "cost_value",
    "knot_objective",
    "linearization",
    "violation",
]
