r"""Compiled kernels (numba) of the condensed horizon: sensitivities, cost rows, constraint rows, KKT.

These are the loops of :meth:`HorizonProblem.linearize` for the built-in terms of
eq. (20) and the limits of eq. (8)–(9), in one compiled call each instead of a few
NumPy calls per term (about 1 µs each, whatever their size: most of a linearisation
of the paper's 10-variable QP). :class:`HorizonProblem` uses them when every term has a
compiled form (:meth:`CostTerm.compiled`, :meth:`Constraint.compiled`); the terms'
own NumPy methods stay the reference they are tested against, and the path of any
other term.

The cost terms are packed as arrays, one entry per term ``t``:

- ``kind[t]``: ``POSITION`` (:math:`r_j = X_j - X_{ref}`, ∂r/∂θ = J), ``VELOCITY``
  (:math:`r_j = \dot X_j`, ∂r/∂x = [∂Ẋ/∂θ, J]) or ``TORQUE`` (:math:`r_j = u_{j-1}`);
- ``first[t]``: first knot covered (0, or N − 1 for a terminal term), as a row of the
  arrays of knots 1..N;
- ``L[t]``: the weight's square root, :math:`W = L^TL`, zero-padded to (m, m);
  ``size[t]``: the residual's size;
- ``target[t]``: :math:`X_{ref}` of a position term.

The constraints (rows of states) as ``cols``, ``lower``, ``upper`` (one entry per row of
a knot) and ``starts`` (where each constraint's rows begin): the QP's rows are
constraint-major, then knot-major, as the NumPy path stacks them.
"""

from __future__ import annotations

import numba
import numpy as np

POSITION, VELOCITY, TORQUE = 0, 1, 2
# A row whose entries are all at most this in magnitude is constant (no decision moves it).
FREE_ROW = 1e-14

_jit = numba.njit(cache=True, nogil=True)
# No compiled helpers inside the loops: a call between compiled functions that pass
# arrays costs about 80 ns, inlined or not (measured: the paper's cost took 2.8 µs
# through a per-row helper, 0.7 µs written out).


@_jit
def sensitivities(A, B, S):  # pragma: no cover - compiled
    r""":math:`S_1 = [B_0, 0..]`, :math:`S_{k+1} = A_kS_k + [0.., B_k, 0..]`, into S (N, nx, N·nu).

    Only the first (k+1)·nu columns of :math:`S_{k+1}` can be nonzero; the rest are zeroed.
    """
    N, nx, nu = B.shape
    n = N * nu
    for k in range(N):
        c = k * nu
        for i in range(nx):
            row = S[k, i]
            for z in range(c):
                row[z] = 0.0
            if k:
                for m in range(nx):
                    a = A[k, i, m]
                    if a != 0.0:
                        previous = S[k - 1, m]
                        for z in range(c):
                            row[z] += a * previous[z]
            for z in range(nu):
                row[c + z] = B[k, i, z]
            for z in range(c + nu, n):
                row[z] = 0.0


@_jit
def cost_residuals(kind, first, size, L, target, X, Xdot, us, e):  # pragma: no cover - compiled
    r"""Scaled residuals :math:`e = L_tr_{t,j}` of every term into e (the rows' order of :func:`cost_rows`).

    Returns:
        :math:`\Phi = e^Te = \sum_t\sum_j \|L_tr_{t,j}\|^2` [cost].
    """
    N = us.shape[0]
    row = 0
    total = 0.0
    for t in range(kind.shape[0]):
        for j in range(first[t], N):
            for a in range(size[t]):
                s = 0.0
                if kind[t] == TORQUE:
                    for b in range(us.shape[1]):
                        s += L[t, a, b] * us[j, b]
                elif kind[t] == POSITION:
                    for b in range(2):
                        s += L[t, a, b] * (X[j, b] - target[t, b])
                else:
                    for b in range(2):
                        s += L[t, a, b] * Xdot[j, b]
                e[row] = s
                total += s * s
                row += 1
    return total


@_jit
def cost_rows(kind, first, size, L, target, S, X, Xdot, J, dXdot_dq, us, E, e):  # pragma: no cover
    r"""Gauss–Newton rows :math:`E = L\,\partial r/\partial z`, :math:`e = Lr` of every term, into E, e.

    A term of the state at knot row j has :math:`\partial r/\partial z = J_x S_j`; the
    torque term has L in the column block of :math:`u_j`. Rows are term-major, then
    knot-major, then the residual's rows, as :meth:`CostTerm.gauss_newton` stacks them.
    """
    cost_residuals(kind, first, size, L, target, X, Xdot, us, e)
    N, nx, n = S.shape
    nq = nx // 2
    nu = us.shape[1]
    row = 0
    for t in range(kind.shape[0]):
        m = size[t]
        for j in range(first[t], N):
            for a in range(m):
                out = E[row + a]
                for z in range(n):
                    out[z] = 0.0
                if kind[t] == TORQUE:
                    for b in range(m):
                        out[j * nu + b] = L[t, a, b]
                    continue
                width = (j + 1) * nu
                for col in range(nx):
                    w = 0.0
                    for b in range(2):
                        if kind[t] == POSITION:
                            d = J[j, b, col] if col < nq else 0.0
                        elif col < nq:
                            d = dXdot_dq[j, b, col]
                        else:
                            d = J[j, b, col - nq]
                        w += L[t, a, b] * d
                    if w != 0.0:
                        sensitivity = S[j, col]
                        for z in range(width):
                            out[z] += w * sensitivity[z]
            row += m


@_jit
def constraint_rows(cols, lower, upper, starts, S, xs, C, lo, hi, free):  # pragma: no cover
    r"""Rows :math:`S_j[c]\Delta` with bounds :math:`l - x_j[c] \le \cdot \le u - x_j[c]`, into C, lo, hi.

    A row that no decision moves (all entries at most ``FREE_ROW``) is flagged in
    ``free`` and left unbounded (±inf), as :meth:`HorizonProblem.linearize` explains.
    """
    N, _, n = S.shape
    row = 0
    for c in range(starts.shape[0] - 1):
        for j in range(N):
            for i in range(starts[c], starts[c + 1]):
                col = cols[i]
                x = xs[j + 1, col]
                moves = False
                sensitivity = S[j, col]
                out = C[row]
                for z in range(n):
                    value = sensitivity[z]
                    out[z] = value
                    if abs(value) > FREE_ROW:
                        moves = True
                free[row] = not moves
                if moves:
                    lo[row] = lower[i] - x
                    hi[row] = upper[i] - x
                else:
                    lo[row] = -np.inf
                    hi[row] = np.inf
                row += 1


@_jit
def constraint_violation(cols, lower, upper, starts, xs, free, out):  # pragma: no cover - compiled
    r"""Violations :math:`\max(x_j[c] - u, l - x_j[c], 0)` in the QP's row order (0 on free rows)."""
    N = xs.shape[0] - 1
    row = 0
    for c in range(starts.shape[0] - 1):
        for j in range(N):
            for i in range(starts[c], starts[c + 1]):
                x = xs[j + 1, cols[i]]
                v = max(x - upper[i], lower[i] - x, 0.0)
                if free.shape[0] == out.shape[0] and free[row]:
                    v = 0.0
                out[row] = v
                row += 1


@_jit
def kkt_residuals(g, C, l, u, lb, ub, w, w_box):  # pragma: no cover - compiled
    r"""Stationarity :math:`\|g + C^Tw + w_b\|_\infty` and complementarity :math:`\max|w_i|\,s_i`.

    The slack :math:`s_i` of a row is that of the side its multiplier's sign selects
    (upper for :math:`w_i > 0`); infinite bounds count as slack 0. ``w`` or ``w_box``
    of size 0 count as zeros.

    Returns:
        ``(stationarity, complementarity)``.
    """
    n = g.shape[0]
    m = C.shape[0]
    r = g.copy()
    comp = 0.0
    if w.shape[0] == m:
        for i in range(m):
            wi = w[i]
            if wi == 0.0:
                continue
            row = C[i]
            for z in range(n):
                r[z] += row[z] * wi
            bound = u[i] if wi > 0.0 else l[i]
            if np.isfinite(bound):
                comp = max(comp, abs(wi) * abs(bound))
    if w_box.shape[0] == n:
        for z in range(n):
            wz = w_box[z]
            r[z] += wz
            bound = ub[z] if wz > 0.0 else lb[z]
            if wz != 0.0 and np.isfinite(bound):
                comp = max(comp, abs(wz) * abs(bound))
    stat = 0.0
    for z in range(n):
        stat = max(stat, abs(r[z]))
    return stat, comp


@_jit
def clip_into(source, out, limit):  # pragma: no cover - compiled
    """``out[:] = clip(source, -limit, limit)``: ProxSuite's bounds must be finite numbers."""
    for i in range(source.shape[0]):
        out[i] = min(max(source[i], -limit), limit)


@_jit
def all_finite(a, b):  # pragma: no cover - compiled
    """True when every entry of a and b is finite (no NaN, no ±inf)."""
    for i in range(a.shape[0]):
        if not np.isfinite(a[i]):
            return False
    for i in range(b.shape[0]):
        if not np.isfinite(b[i]):
            return False
    return True


__all__ = [
    "FREE_ROW",
    "all_finite",
    "clip_into",
    "POSITION",
    "TORQUE",
    "VELOCITY",
    "constraint_rows",
    "constraint_violation",
    "cost_rows",
    "cost_residuals",
    "kkt_residuals",
    "sensitivities",
]
