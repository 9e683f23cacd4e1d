r"""A dual active-set method for strictly convex QPs with few active constraints (numba).

Goldfarb and Idnani's method (*A numerically stable dual method for solving strictly
convex quadratic programs*, Math. Programming 27, 1983) solves

.. math::

    \min_z \tfrac12 z^THz + g^Tz \quad \text{s.t.} \quad l \le Cz \le u, \quad
    l_b \le z \le u_b

with H positive definite, from the unconstrained minimiser :math:`z = -H^{-1}g`. Every
constraint is a signed normal :math:`n_j^Tz \le b_j` (:math:`n_j = a_j, b_j = u_j` for an
upper bound, :math:`n_j = -a_j, b_j = -l_j` for a lower one). The method keeps a set
:math:`\mathcal A` of active constraints with multipliers :math:`\mu_j \ge 0` and the
stationarity :math:`Hz + g + \sum_{\mathcal A}\mu_jn_j = 0`; while a constraint p is
violated, by :math:`s = n_p^Tz - b_p > 0`, it raises :math:`\mu_p` by t, moving

.. math::

    \Delta z = -tH^{-1}(n_p - N_{\mathcal A}r), \qquad \Delta\mu_{\mathcal A} = -tr,
    \qquad r = (N_{\mathcal A}^TH^{-1}N_{\mathcal A})^{-1}N_{\mathcal A}^TH^{-1}n_p,

which keeps the active constraints active and lowers s by :math:`t\|d\|^2`, with
:math:`d = L^{-1}(n_p - N_{\mathcal A}r)` and :math:`H = LL^T`. The full step
:math:`t = s/\|d\|^2` adds p to :math:`\mathcal A`; when an active multiplier would
reach zero first, the step stops there and drops that constraint. When no constraint is
violated, z solves the QP: stationarity, feasibility, :math:`\mu \ge 0` and
complementarity all hold.

Each step costs two triangular solves with L and one product with C: on the NMPC's
QPs (one to three active rows among a hundred at N = 50) the whole solve is a few
steps after one Cholesky factorisation. The method gives up when H is not positive
definite, with more than ``max_active`` active constraints, on a step with no bound
(an infeasible QP), past its step limit, or with a result that misses the tolerance;
the ``"chain"`` backend (:mod:`controllers.solvers.chain`) then hands the QP to ProxSuite.

:class:`ActiveSetSolver` is the backend ``"active_set"``: the kernel
:func:`dual_active_set` behind the :class:`~controllers.solvers.base.QPSolver`
interface.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from brachio.exceptions import ParamsError

from ..kkt import kkt_residuals
from ..qp import QP, QPResult
from .base import MAX_ITER, QPSolver, WarmStart

_jit = numba.njit(cache=True, nogil=True, error_model="numpy")  # no zero-division checks: less code to compile (docs/first-run.md)
_EMPTY = np.zeros(0)

SOLVED, NOT_POSITIVE_DEFINITE, TOO_MANY_ACTIVE, NO_STEP, INEXACT, STEP_LIMIT = 0, 1, 2, 3, 4, 5
STATUS = {
    SOLVED: "solved",
    NOT_POSITIVE_DEFINITE: "not_positive_definite",
    TOO_MANY_ACTIVE: "too_many_active",
    NO_STEP: "no_step",
    INEXACT: "inexact",
    STEP_LIMIT: MAX_ITER,
}


@_jit
def cholesky(H, L):  # pragma: no cover - compiled
    r"""The lower factor of :math:`H = LL^T` into L (only its lower triangle is written).

    Returns False when a pivot is at most :math:`10^{-12}` times H's largest diagonal
    entry (H not positive definite, or not finite).
    """
    n = H.shape[0]
    scale = 0.0
    for i in range(n):
        scale = max(scale, abs(H[i, i]))
    threshold = 1e-12 * scale
    for j in range(n):
        d = H[j, j]
        for k in range(j):
            d -= L[j, k] * L[j, k]
        if not d > threshold:  # also catches NaN
            return False
        d = np.sqrt(d)
        L[j, j] = d
        for i in range(j + 1, n):
            s = H[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / d
    return True


@_jit
def forward(L, b, y):  # pragma: no cover - compiled
    """Solve :math:`Ly = b` (L lower triangular); y may be b."""
    n = b.shape[0]
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * y[k]
        y[i] = s / L[i, i]


@_jit
def backward(L, y, x):  # pragma: no cover - compiled
    """Solve :math:`L^Tx = y` (L lower triangular); x may be y."""
    n = y.shape[0]
    for i in range(n - 1, -1, -1):
        s = y[i]
        for k in range(i + 1, n):
            s -= L[k, i] * x[k]
        x[i] = s / L[i, i]


@_jit
def _most_violated(C, l, u, lb, ub, cz, z, active, tol):  # pragma: no cover - compiled
    """The inactive constraint violated most (index, side +1 upper / −1 lower, violation), or index −1."""
    m = C.shape[0]
    best, side, worst = -1, 0.0, 0.0
    for j in range(m):
        if active[j]:
            continue
        over, under = cz[j] - u[j], l[j] - cz[j]
        if over > tol * (1.0 + abs(u[j])) and over > worst:
            best, side, worst = j, 1.0, over
        elif under > tol * (1.0 + abs(l[j])) and under > worst:
            best, side, worst = j, -1.0, under
    for i in range(lb.shape[0]):
        if active[m + i]:
            continue
        over, under = z[i] - ub[i], lb[i] - z[i]
        if over > tol * (1.0 + abs(ub[i])) and over > worst:
            best, side, worst = m + i, 1.0, over
        elif under > tol * (1.0 + abs(lb[i])) and under > worst:
            best, side, worst = m + i, -1.0, under
    return best, side, worst


@_jit
def ratio_test(mu, r, k):  # pragma: no cover - compiled
    r"""The dual step's ratio test: the largest t with :math:`\mu_a - tr_a \ge 0` for the k active, and the a that bounds it.

    Returns:
        ``(t, a)``, or ``(inf, -1)`` when no :math:`r_a` is positive.
    """
    partial, drop = np.inf, -1
    for a in range(k):
        if r[a] > 0.0 and mu[a] / r[a] < partial:
            partial, drop = mu[a] / r[a], a
    return partial, drop


@_jit
def dual_active_set(H, g, C, l, u, lb, ub, max_active, max_steps, eps, L, z, w, w_box):  # pragma: no cover - compiled
    r"""Solve the QP of the module docstring by Goldfarb–Idnani steps, into z, w, w_box.

    Args:
        H, g: Objective, (n, n) positive definite and (n,).
        C, l, u: Rows (m, n) and their bounds (m,) (±inf where absent).
        lb, ub: Bounds on z (n,), or both of size 0 for none.
        max_active: Give up with more active constraints than this, or after more than
            4·max_active + 8 steps (adds and drops: a guard against cycling).
        max_steps: Give up (:data:`STEP_LIMIT`) after more steps than this, when it is
            below 4·max_active + 8.
        eps: Tolerance of the result, as a solver's absolute tolerance: the stationarity
            residual :math:`\|Hz + g + C^Tw + w_b\|_\infty`, every violation and the
            complementarity (:func:`controllers.kkt.kkt_residuals`) must be at most eps (constraints
            are added while violated by more than :math:`10^{-12}(1 + |b|)`).
        L: (n, n) work array, the Cholesky factor of H on return.
        z, w, w_box: The solution and multipliers (ProxSuite's signs: positive on an
            upper bound, negative on a lower one), (n,), (m,), (n,) or (0,).

    Returns:
        ``(status, steps, n_active)``: status :data:`SOLVED` (0) or the reason it gave
        up (:data:`STATUS`), the steps taken and the active constraints at the end.
    """
    n = g.shape[0]
    m = C.shape[0]
    nb = lb.shape[0]
    if not cholesky(H, L):
        return NOT_POSITIVE_DEFINITE, 0, 0
    for i in range(n):
        z[i] = -g[i]
    forward(L, z, z)
    backward(L, z, z)
    cz = np.empty(m)
    for j in range(m):
        s = 0.0
        for k in range(n):
            s += C[j, k] * z[k]
        cz[j] = s
    K = max_active
    index = np.empty(K, dtype=np.int64)  # the active constraints, their sides and multipliers
    sides = np.empty(K)
    mu = np.empty(K)
    Y = np.empty((K, n))  # row a: L^{-1} n_a
    active = np.zeros(m + nb, dtype=np.bool_)
    # The k×k Gram matrix and its factor live in flat buffers, viewed as C-contiguous
    # k×k arrays: slices M[:k, :k] would compile a second copy of each triangular kernel.
    M_flat = np.empty(K * K)
    F_flat = np.empty(K * K)
    r = np.empty(K)
    normal = np.empty(n)
    yp = np.empty(n)
    d = np.empty(n)
    k = 0
    steps = 0
    cycle_guard = 4 * K + 8
    while True:
        p, side, s = _most_violated(C, l, u, lb, ub, cz, z, active, 1e-12)
        if p < 0:
            break
        if k == K:
            return TOO_MANY_ACTIVE, steps, k
        for i in range(n):
            normal[i] = side * C[p, i] if p < m else 0.0
        if p >= m:
            normal[p - m] = side
        forward(L, normal, yp)
        yy = 0.0
        for i in range(n):
            yy += yp[i] * yp[i]
        mu_p = 0.0
        while True:  # partial steps (each drops a constraint) until the full step adds p
            steps += 1
            if steps > cycle_guard:
                return TOO_MANY_ACTIVE, steps, k
            if steps > max_steps:
                return STEP_LIMIT, steps, k
            # r = (Y Yᵀ)⁻¹ Y y_p by Cholesky of the k×k Gram matrix, then d = y_p − Yᵀr.
            M = M_flat[: k * k].reshape((k, k))
            F = F_flat[: k * k].reshape((k, k))
            for a in range(k):
                t = 0.0
                for i in range(n):
                    t += Y[a, i] * yp[i]
                r[a] = t
                for b in range(a + 1):
                    t = 0.0
                    for i in range(n):
                        t += Y[a, i] * Y[b, i]
                    M[a, b] = t
            if k and not cholesky(M, F):
                return (
                    NO_STEP,
                    steps,
                    k,
                )  # dependent active normals: leave it to ProxSuite
            if k:
                forward(F, r[:k], r[:k])
                backward(F, r[:k], r[:k])
            dd = 0.0
            for i in range(n):
                t = yp[i]
                for a in range(k):
                    t -= Y[a, i] * r[a]
                d[i] = t
                dd += t * t
            full = s / dd if dd > 1e-14 * yy else np.inf
            partial, drop = ratio_test(mu, r, k)
            step = min(full, partial)
            if step == np.inf:
                return NO_STEP, steps, k  # p cannot be satisfied: the QP is infeasible
            if full < np.inf:
                backward(L, d, d)  # Δz = −step·L⁻ᵀd
                for i in range(n):
                    z[i] -= step * d[i]
                for j in range(m):
                    t = 0.0
                    for i in range(n):
                        t += C[j, i] * d[i]
                    cz[j] -= step * t
                s -= step * dd
            for a in range(k):
                mu[a] -= step * r[a]
            mu_p += step
            if full <= partial:  # p is satisfied: it joins the active set
                index[k], sides[k], mu[k] = p, side, mu_p
                for i in range(n):  # rows copied entry by entry: an array assignment compiles numba's string code (its error message)
                    Y[k, i] = yp[i]
                active[p] = True
                k += 1
                break
            active[index[drop]] = False  # a multiplier reached zero: drop its constraint
            for a in range(drop, k - 1):
                index[a], sides[a], mu[a] = index[a + 1], sides[a + 1], mu[a + 1]
                for i in range(n):
                    Y[a, i] = Y[a + 1, i]
            k -= 1
    # The multipliers in ProxSuite's signs, then the check of the result.
    w[:] = 0.0
    w_box[:] = 0.0
    for a in range(k):
        value = sides[a] * max(mu[a], 0.0)
        if index[a] < m:
            w[index[a]] = value
        else:
            w_box[index[a] - m] = value
    # The KKT conditions, each residual at most eps (controllers.kkt, the one KKT residual;
    # a NaN fails): stationarity, feasibility, and every active constraint on its bound.
    stat, primal, comp = kkt_residuals(H, g, C, l, u, lb, ub, z, w, w_box)
    if not (stat <= eps and primal <= eps and comp <= eps):
        return INEXACT, steps, k
    return SOLVED, steps, k


class ActiveSetSolver(QPSolver):
    r"""The dual active-set method as a backend (``"active_set"``): cold solves, exact to ``eps_abs``.

    Equality rows :math:`Az = b` join the rows of C with :math:`l = u = b` (their
    multipliers are then ``y``). A warm start is ignored: the method starts from the
    unconstrained minimiser, which is what makes it exact and quick when few
    constraints are active. An iteration is an add or a drop of a constraint.

    Args:
        eps_abs, max_iter, time_limit: As :class:`~controllers.solvers.base.QPSolver`;
            the compiled steps cannot read a clock, so the time limit is checked on return.
        max_active: Most active constraints before it gives up (status
            ``"too_many_active"``); None for n, the most linearly independent
            normals there can be (the method never adds a dependent one).

    The result's ``extras``: ``"method"`` (``"unconstrained"`` with no active
    constraint and 0 iterations, else ``"active_set"``) and ``"active"`` (their count).
    """

    name = "active_set"

    def __init__(self, eps_abs: float = 1e-9, max_iter: int = 1000, time_limit: float = math.inf, max_active: int | None = None) -> None:
        super().__init__(eps_abs, max_iter, time_limit)
        if max_active is not None and not (isinstance(max_active, (int, np.integer)) and max_active >= 0):
            raise ParamsError("max_active", max_active, "must be an integer >= 0, or None")
        self.max_active = None if max_active is None else int(max_active)
        self._work = np.empty((0, 0))  # the Cholesky factor

    def solve(self, qp: QP, warm: WarmStart | None = None) -> QPResult:
        """Solve ``qp`` from its unconstrained minimiser (``warm`` is ignored)."""
        deadline = self.deadline()
        n, m, p = qp.n, qp.n_in, qp.n_eq
        if self._work.shape != (n, n):
            self._work = np.empty((n, n))
        C = qp.C if m else np.zeros((0, n))
        l = qp.l if m else _EMPTY
        u = qp.u if m else _EMPTY
        if p:
            C, l, u = np.vstack([C, qp.A]), np.concatenate([l, qp.b]), np.concatenate([u, qp.b])
        box = qp.lb is not None or qp.ub is not None
        lb = _EMPTY if not box else (np.full(n, -np.inf) if qp.lb is None else qp.lb)
        ub = _EMPTY if not box else (np.full(n, np.inf) if qp.ub is None else qp.ub)
        z, w, w_box = np.empty(n), np.empty(m + p), np.empty(n if box else 0)
        max_active = n if self.max_active is None else self.max_active
        status, steps, active = dual_active_set(
            qp.H, qp.g, C, l, u, lb, ub, max_active, self.max_iter, self.eps_abs, self._work, z, w, w_box
        )
        method = "active_set" if active else "unconstrained"
        late = self.over_time(qp, deadline, steps, active=active)
        if late is not None:
            return late
        if status != SOLVED:
            return QPResult(qp, False, iterations=steps, status=STATUS[status], extras={"method": method, "active": active})
        return QPResult(
            qp=qp,
            found=True,
            z=z,
            y=w[m:],
            w=w[:m],
            w_box=w_box if box else None,
            iterations=steps,
            status="solved",
            extras={"method": method, "active": active},
        )


__all__ = ["ActiveSetSolver", "SOLVED", "STATUS", "backward", "cholesky", "dual_active_set", "forward"]
