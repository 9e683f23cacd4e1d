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

_jit = numba.njit(cache=True, nogil=True, error_model="numpy")  # no zero-division checks: less code to compile (docs/first-run.md)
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
    # Accumulated in a buffer of its own: a row of S written while other rows of S are
    # read is not vectorised (the compiler cannot rule out aliasing). 34 -> 19 µs at N = 50.
    # Indexed, not through row views of S (some 140 at N = 5): in a compiled loop,
    # 1.65 -> 0.58 µs at N = 5 and 27 -> 20 µs at N = 50, the same numbers.
    acc = np.empty(n)
    for k in range(N):
        c = k * nu
        for i in range(nx):
            for z in range(c):
                acc[z] = 0.0
            if k:
                for m in range(nx):
                    a = A[k, i, m]
                    if a != 0.0:
                        for z in range(c):
                            acc[z] += a * S[k - 1, m, z]
            for z in range(c):
                S[k, i, z] = acc[z]
            for z in range(nu):
                S[k, i, c + z] = B[k, i, z]
            for z in range(c + nu, n):
                S[k, i, z] = 0.0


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
def knot_objective(kind, first, size, L, target, X, Xdot, J, dXdot_dq, us, G, h, R, r):  # pragma: no cover
    r"""The Gauss–Newton blocks of every term at each knot, into G, h (the state's) and R, r (the controls').

    Per knot j (row j − 1 of the knot arrays), from the scaled residuals
    :math:`L_tr_{t,j}` and their Jacobians :math:`J_{x,t}` in :math:`x_j`:
    :math:`G_j = 2\sum_t (L_tJ_{x,t})^T(L_tJ_{x,t})`, :math:`h_j = 2\sum_t (L_tJ_{x,t})^TL_tr_t`;
    and from the torque terms on :math:`u_{j-1}`: :math:`R_j = 2\sum_t L_t^TL_t`,
    :math:`r_j = R_ju_{j-1}`. These are the blocks that both the condensed QP
    (:func:`condensed_objective`) and the multiple-shooting one
    (:mod:`controllers.multiple_shooting`) are made of. With G of shape (0, ...), only
    h, R and r (the gradient needs no G).
    """
    N = us.shape[0]
    nu = us.shape[1]
    nx = h.shape[1]
    nq = nx // 2
    hessian = G.shape[0] == N
    jx = np.zeros((2, nx))
    row = np.zeros(nx)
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
    for t in range(kind.shape[0]):
        m = size[t]
        for j in range(first[t], N):
            if kind[t] == TORQUE:
                for a in range(m):
                    for b in range(m):
                        w = 0.0
                        for c in range(m):
                            w += L[t, c, a] * L[t, c, b]
                        R[j, a, b] += 2.0 * w
                        r[j, a] += 2.0 * w * us[j, b]
                continue
            for b in range(2):
                for col in range(nq):
                    if kind[t] == POSITION:
                        jx[b, col] = J[j, b, col]
                        jx[b, nq + col] = 0.0
                    else:
                        jx[b, col] = dXdot_dq[j, b, col]
                        jx[b, nq + col] = J[j, b, col]
            for a in range(m):
                e = 0.0
                for b in range(2):
                    res = X[j, b] - target[t, b] if kind[t] == POSITION else Xdot[j, b]
                    e += L[t, a, b] * res
                for col in range(nx):
                    row[col] = L[t, a, 0] * jx[0, col] + L[t, a, 1] * jx[1, col]
                for c1 in range(nx):
                    if row[c1] == 0.0:
                        continue
                    h[j, c1] += 2.0 * row[c1] * e
                    if hessian:
                        for c2 in range(nx):
                            G[j, c1, c2] += 2.0 * row[c1] * row[c2]


@_jit
def condensed_objective(kind, first, size, L, target, A, B, S, X, Xdot, J, dXdot_dq, us, H, g):  # pragma: no cover
    r"""Gauss–Newton :math:`H = 2E^TE` and :math:`g = 2E^Te` of every term, by backward condensing.

    Without forming E: from the per-knot blocks of :func:`knot_objective`, with
    :math:`P_N = G_N`, :math:`P_k = G_k + A_k^TP_{k+1}A_k`,
    :math:`\lambda_N = h_N`, :math:`\lambda_k = h_k + A_k^T\lambda_{k+1}`,

    .. math::

        H_{ab} = (\partial x_{b+1}/\partial u_a)^T P_{b+1} B_b \ (a \le b), \qquad
        g_b = B_b^T\lambda_{b+1},

    plus :math:`R_j` on the diagonal blocks and :math:`r_j` in g (the torque
    terms). :math:`O(N^2 n_x n_u^2)` work instead of the :math:`O(N^3)` product
    :math:`E^TE` (measured at N = 50: 0.3 ms for that product alone). With H of shape
    (0, 0), only g (G, P and S unused).
    """
    N, nx, nu = B.shape
    hessian = H.shape[0] == N * nu
    G = np.zeros((N if hessian else 0, nx, nx))
    h = np.empty((N, nx))
    R = np.empty((N, nu, nu))
    r = np.empty((N, nu))
    knot_objective(kind, first, size, L, target, X, Xdot, J, dXdot_dq, us, G, h, R, r)
    for i in range(H.shape[0]):
        for k in range(H.shape[1]):
            H[i, k] = 0.0
    for j in range(N):
        for a in range(nu):
            g[j * nu + a] = r[j, a]
            if hessian:
                for b in range(nu):
                    H[j * nu + a, j * nu + b] = R[j, a, b]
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
            for i in range(nx):
                for k in range(nx):
                    w = 0.0
                    for m in range(nx):
                        w += A[b, m, i] * P[m, k]
                    AP[i, k] = w
            for i in range(nx):
                lam[i] = new_lam[i]
                for k in range(nx):
                    w = G[b - 1, i, k]
                    for p in range(nx):
                        w += AP[i, p] * A[b, p, k]
                    P[i, k] = w


@_jit
def embed_initial_state(A, J, dXdot_dq, dx0, xs, X, Xdot):  # pragma: no cover - compiled
    r"""Move a rollout to the initial state :math:`x_0 + \delta` to first order, in place on xs, X, Xdot.

    :math:`\delta_0 = \delta`, :math:`\delta_{j+1} = A_j\delta_j`, so that
    :math:`x_j \mathrel{+}= \delta_j`, :math:`X_j \mathrel{+}= J_j\delta_{q,j}` and
    :math:`\dot X_j \mathrel{+}= (\partial\dot X/\partial\theta)_j\delta_{q,j} + J_j\delta_{v,j}`
    (knot arrays of X, Ẋ, J hold knots 1..N).
    """
    N, nx, _ = A.shape
    nq = nx // 2
    d = dx0.copy()
    new = np.empty(nx)
    for i in range(nx):
        xs[0, i] += d[i]
    for j in range(N):
        for i in range(nx):
            w = 0.0
            for k in range(nx):
                w += A[j, i, k] * d[k]
            new[i] = w
        for i in range(nx):
            d[i] = new[i]
            xs[j + 1, i] += d[i]
        for b in range(2):
            dX = 0.0
            dV = 0.0
            for c in range(nq):
                dX += J[j, b, c] * d[c]
                dV += dXdot_dq[j, b, c] * d[c] + J[j, b, c] * d[nq + c]
            X[j, b] += dX
            Xdot[j, b] += dV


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
                for z in range(n):
                    value = S[j, col, z]
                    C[row, z] = value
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
def cost_and_violation(kind, first, size, L, target, cols, lower, upper, starts, X, Xdot, us, xs, free):  # pragma: no cover
    r""":math:`\Phi` (:func:`cost_residuals`) and the sum of the rows' violations (:func:`constraint_violation`).

    What a line-search trial needs for the ℓ1 merit :math:`\Phi + \mu\|[c]\|_1`, in one call.

    Returns:
        ``(cost, total violation)``.
    """
    N = us.shape[0]
    rows = 0
    for t in range(kind.shape[0]):
        rows += max(N - first[t], 0) * size[t]
    e = np.empty(rows)
    cost = cost_residuals(kind, first, size, L, target, X, Xdot, us, e)
    violation = np.empty(starts[starts.shape[0] - 1] * N)
    constraint_violation(cols, lower, upper, starts, xs, free, violation)
    return cost, total_and_largest(violation)[0]


@_jit
def kkt_residuals(g, C, l, u, lb, ub, w, w_box, violation):  # pragma: no cover - compiled
    r"""The NLP's KKT residuals at a QP's linearisation point, with the multipliers w, w_box.

    Stationarity :math:`\|g + C^Tw + w_b\|_\infty`; the primal residual and the
    complementarity of :func:`primal_and_complementarity`. ``w``, ``w_box``, ``lb`` or
    ``ub`` of size 0 count as absent.

    Returns:
        ``(stationarity, primal, complementarity)``.
    """
    n = g.shape[0]
    m = C.shape[0]
    r = g.copy()
    if w.shape[0] == m:
        for i in range(m):
            wi = w[i]
            if wi == 0.0:
                continue
            for z in range(n):
                r[z] += C[i, z] * wi
    if w_box.shape[0] == n:
        for z in range(n):
            r[z] += w_box[z]
    stat = 0.0
    for z in range(n):
        stat = max(stat, abs(r[z]))
    primal, comp = primal_and_complementarity(l, u, lb, ub, w, w_box, violation)
    return stat, primal, comp


@_jit
def primal_and_complementarity(l, u, lb, ub, w, w_box, violation):  # pragma: no cover - compiled
    r"""The primal and complementarity residuals of the NLP's KKT conditions at a linearisation point.

    The primal residual is the largest of ``violation`` (the rows') and of the bounds'
    :math:`\max(l_b, -u_b, 0)` at Δ = 0; the complementarity is
    :math:`\max_i |w_i|\,s_i`, with :math:`s_i` the slack at Δ = 0 of the side the
    multiplier's sign selects (:math:`u_i` for :math:`w_i > 0`, :math:`l_i` for
    :math:`w_i < 0`; infinite bounds count as slack 0), for the rows (l, u, w) and the
    bounds (lb, ub, w_box). A multiplier vector whose size is not its bounds' counts
    as absent. Written once for the condensed QP (:func:`kkt_residuals`) and the
    multiple-shooting one (:meth:`controllers.stage_qp.StageQP.kkt_residuals`).

    Returns:
        ``(primal, complementarity)``.
    """
    comp = 0.0
    if w.shape[0] == l.shape[0]:
        for i in range(l.shape[0]):
            wi = w[i]
            if wi == 0.0:
                continue
            bound = u[i] if wi > 0.0 else l[i]
            if np.isfinite(bound):
                comp = max(comp, abs(wi) * abs(bound))
    nb = lb.shape[0]
    if w_box.shape[0] == nb:
        for z in range(nb):
            wz = w_box[z]
            bound = ub[z] if wz > 0.0 else lb[z]
            if wz != 0.0 and np.isfinite(bound):
                comp = max(comp, abs(wz) * abs(bound))
    primal = 0.0
    for i in range(violation.shape[0]):
        primal = max(primal, violation[i])
    if nb == ub.shape[0]:
        for z in range(nb):
            primal = max(primal, lb[z], -ub[z])
    return primal, comp


@_jit
def linearization(
    kind, first, size, L, target, cols, lower, upper, starts, A, B, X, Xdot, J, dXdot_dq, us, xs, lo, hi,
    S, H, g, C, l, u, free, lb, ub, violation,
):  # pragma: no cover - compiled
    r"""The QP of :meth:`HorizonProblem.linearize` at a rollout with derivatives, and its rows' violations, in one call.

    :func:`sensitivities` into S, :func:`condensed_objective` into H and g (g alone
    when H has shape (0, 0)), :func:`constraint_rows` into C, l, u and ``free``,
    :func:`step_bounds` into lb, ub, and :func:`constraint_violation` (free rows 0) into
    ``violation``: one dispatch instead of five, as a linearisation is made at every
    SQP iteration. ``lo``, ``hi``: the controls' box (nu,).
    """  # fmt: skip
    sensitivities(A, B, S)
    condensed_objective(kind, first, size, L, target, A, B, S, X, Xdot, J, dXdot_dq, us, H, g)
    constraint_rows(cols, lower, upper, starts, S, xs, C, l, u, free)
    step_bounds(lo, hi, us, lb, ub)
    constraint_violation(cols, lower, upper, starts, xs, free, violation)


@_jit
def rollout_kkt(kind, first, size, L, target, cols, lower, upper, starts, A, B, X, Xdot, J, dXdot_dq, us, xs, lo, hi, w, w_box):  # pragma: no cover
    r"""The NLP's KKT residuals at a rollout with derivatives, in one call: :func:`kkt_residuals` of its QP.

    :func:`linearization` (g without H) on arrays of its own, then :func:`kkt_residuals`,
    so that the SQP's convergence test at a new iterate costs one dispatch; the QP is
    built only when the test fails. ``w``, ``w_box`` of size 0 count as absent.

    Returns:
        ``(stationarity, primal, complementarity)``, bit for bit those of
        :func:`kkt_residuals` on the QP of :meth:`HorizonProblem.linearize` and its violations.
    """
    N, nx, nu = B.shape
    n = N * nu
    m = starts[starts.shape[0] - 1] * N  # rows: N per entry of cols
    S = np.empty((N, nx, n))
    g = np.empty(n)
    C = np.empty((m, n))
    l = np.empty(m)
    u = np.empty(m)
    free = np.empty(m, dtype=np.bool_)
    lb = np.empty(n)
    ub = np.empty(n)
    violation = np.empty(m)
    linearization(
        kind, first, size, L, target, cols, lower, upper, starts, A, B, X, Xdot, J, dXdot_dq, us, xs, lo, hi,
        S, np.empty((0, 0)), g, C, l, u, free, lb, ub, violation,
    )  # fmt: skip
    return kkt_residuals(g, C, l, u, lb, ub, w, w_box, violation)


@numba.njit(cache=True, nogil=True, fastmath=True, error_model="numpy")  # reassociated sums: vectorised; the margin dwarfs their rounding
def row_ranges_reach_bounds(C, l, u, lb, ub, needed):  # pragma: no cover - compiled
    r"""Flag the rows of C whose range over the box :math:`l_b \le z \le u_b` reaches a bound.

    Row i of Cz ranges over :math:`[C_i^+l_b + C_i^-u_b,\ C_i^+u_b + C_i^-l_b]`; it is
    flagged when that range comes within :math:`10^{-6}(1 + \|C_i\|_1)` of
    :math:`l_i` or :math:`u_i` (see ``controllers.qp._needed_rows``).

    Returns:
        The number of rows flagged.
    """
    m, n = C.shape
    count = 0
    for i in range(m):
        high = 0.0
        low = 0.0
        norm = 0.0
        row = C[i]
        for z in range(n):  # branch-free: with lb <= ub, max and min pick the side of c's sign
            c = row[z]
            high += max(c * ub[z], c * lb[z])
            low += min(c * ub[z], c * lb[z])
            norm += abs(c)
        margin = 1e-6 * (1.0 + norm)
        flag = high > u[i] - margin or low < l[i] + margin
        needed[i] = flag
        count += flag
    return count


@_jit
def step_bounds(lo, hi, us, lb, ub):  # pragma: no cover - compiled
    r"""Bounds of the step Δ of the controls, :math:`u_{min} - u_j \le \Delta_j \le u_{max} - u_j`, into lb, ub (N·nu,).

    The upper bound is never below the lower one: an iterate a rounding error outside
    the box must not make the QP's box infeasible.
    """
    N, nu = us.shape
    for j in range(N):
        for c in range(nu):
            low = lo[c] - us[j, c]
            lb[j * nu + c] = low
            ub[j * nu + c] = max(hi[c] - us[j, c], low)


@_jit
def clipped_step(us, delta, alpha, lo, hi):  # pragma: no cover - compiled
    r"""The controls :math:`\mathrm{clip}(u + \alpha\Delta, u_{min}, u_{max})`, a new (N, nu) array (``delta`` flat or (N, nu))."""
    N, nu = us.shape
    flat = delta.reshape(-1)
    out = np.empty((N, nu))
    for j in range(N):
        for c in range(nu):
            out[j, c] = min(max(us[j, c] + alpha * flat[j * nu + c], lo[c]), hi[c])
    return out


@_jit
def clip_into(source, out, limit):  # pragma: no cover - compiled
    """``out[:] = clip(source, -limit, limit)``: ProxSuite's bounds must be finite numbers."""
    for i in range(source.shape[0]):
        out[i] = min(max(source[i], -limit), limit)


@_jit
def total_and_largest(a):  # pragma: no cover - compiled
    r"""``(sum(a), max|a|)`` of a vector (0 and 0 when empty): NumPy's reductions cost 1–2 µs each on a short one."""
    total = 0.0
    largest = 0.0
    for x in a:
        total += x
        largest = max(largest, abs(x))
    return total, largest


@_jit
def all_finite(a, b):  # pragma: no cover - compiled
    """True when every entry of a and b (arrays of any shape) is finite (no NaN, no ±inf)."""
    for x in a.flat:
        if not np.isfinite(x):
            return False
    for x in b.flat:
        if not np.isfinite(x):
            return False
    return True


__all__ = [
    "FREE_ROW",
    "all_finite",
    "clip_into",
    "clipped_step",
    "condensed_objective",
    "knot_objective",
    "POSITION",
    "TORQUE",
    "VELOCITY",
    "constraint_rows",
    "constraint_violation",
    "cost_and_violation",
    "cost_residuals",
    "embed_initial_state",
    "kkt_residuals",
    "linearization",
    "primal_and_complementarity",
    "rollout_kkt",
    "row_ranges_reach_bounds",
    "sensitivities",
    "step_bounds",
    "total_and_largest",
]
