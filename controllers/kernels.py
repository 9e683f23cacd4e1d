r"""Compiled kernels (numba) of the horizon that are no term's: sensitivities, the embedding, the step's box, reductions.

The built-in terms' compiled rows are in :mod:`controllers.rows`, the condensing of every term's blocks in
:mod:`controllers.condensing`, the KKT residuals in :mod:`controllers.kkt`. ``jit`` is
the one decorator they all use: compiled once, cached on disk, no zero-division checks
(less code to compile, ``docs/first-run.md``).
"""

from __future__ import annotations

import numba
import numpy as np

# A row whose entries are all at most this in magnitude is constant (no decision moves it).
FREE_ROW = 1e-14

jit = numba.njit(cache=True, nogil=True, error_model="numpy")  # no zero-division checks: less code to compile (docs/first-run.md)



@jit
def transposed_product(A, P, out):  # pragma: no cover - compiled
    r""":math:`A^TP` into ``out``, for square blocks (the step of a Riccati or condensing recursion)."""
    n = A.shape[0]
    for i in range(n):
        for k in range(n):
            w = 0.0
            for m in range(n):
                w += A[m, i] * P[m, k]
            out[i, k] = w

@jit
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


@jit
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


@jit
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


@jit
def clipped_step(us, delta, alpha, lo, hi):  # pragma: no cover - compiled
    r"""The controls :math:`\mathrm{clip}(u + \alpha\Delta, u_{min}, u_{max})`, a new (N, nu) array (``delta`` flat or (N, nu))."""
    N, nu = us.shape
    flat = delta.reshape(-1)
    out = np.empty((N, nu))
    for j in range(N):
        for c in range(nu):
            out[j, c] = min(max(us[j, c] + alpha * flat[j * nu + c], lo[c]), hi[c])
    return out


@jit
def clip_into(source, out, limit):  # pragma: no cover - compiled
    """``out[:] = clip(source, -limit, limit)``: ProxSuite's bounds must be finite numbers."""
    for i in range(source.shape[0]):
        out[i] = min(max(source[i], -limit), limit)


@jit
def total_and_largest(a):  # pragma: no cover - compiled
    r"""``(sum(a), max|a|)`` of a vector (0 and 0 when empty): NumPy's reductions cost 1–2 µs each on a short one."""
    total = 0.0
    largest = 0.0
    for x in a:
        total += x
        largest = max(largest, abs(x))
    return total, largest


@numba.njit(cache=True, nogil=True, error_model="numpy", fastmath={"reassoc"})
def _zero_when_finite(a):  # pragma: no cover - compiled
    r""":math:`\sum_i (a_i - a_i)`: exactly 0 when every entry is finite, NaN otherwise.

    Each term is 0 or NaN, so the order of the sum does not matter: the only fast-math
    flag is reassociation (NaN and inf keep their meaning), which lets the sum be
    vectorised, about 4× faster than a test per entry (``docs/speed.md``).
    """
    s = 0.0
    if a.flags.c_contiguous:
        flat = a.reshape(-1)
        for i in range(flat.size):
            s += flat[i] - flat[i]
    else:
        for x in a.flat:
            s += x - x
    return s


@jit
def all_finite(a, b):  # pragma: no cover - compiled
    """True when every entry of a and b (arrays of any shape) is finite (no NaN, no ±inf)."""
    return _zero_when_finite(a) == 0.0 and _zero_when_finite(b) == 0.0


__all__ = [
    "FREE_ROW",
    "all_finite",
    "clip_into",
    "clipped_step",
    "embed_initial_state",
    "jit",
    "row_ranges_reach_bounds",
    "sensitivities",
    "step_bounds",
    "total_and_largest",
]
