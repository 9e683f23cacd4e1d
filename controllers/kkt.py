r"""The KKT residuals of a QP, written once (compiled): for its results, the horizon's NLP and the solvers.

For the QP of :mod:`controllers.qp` at a point z with multipliers (ProxSuite's signs),

.. math::

    \text{stationarity} = \|Hz + g + A^Ty + C^Tw + w_b\|_\infty, \quad
    \text{primal} = \max(|Az - b|, [Cz - u]_+, [l - Cz]_+, [z - u_b]_+, [l_b - z]_+),

and the complementarity :math:`\max_i |w_i|\,|(Cz)_i - \beta_i|` with :math:`\beta_i` the
bound the multiplier's sign selects (:math:`u_i` for :math:`w_i > 0`, :math:`l_i` for
:math:`w_i < 0`; an infinite bound counts as no slack), and the same for the bounds.

The NLP's KKT residuals at a linearisation point are those of its QP at
:math:`\Delta = 0` (an empty z): the QP's g and C are the exact gradient and constraint
Jacobian there, and :math:`\max(l_i, -u_i, 0)` with :math:`l_i = l - c_i`,
:math:`u_i = u - c_i` is row i's violation :math:`\max(c_i - u, l - c_i, 0)` exactly
(free rows have infinite bounds: violation 0).
"""

from __future__ import annotations

import numpy as np

from .kernels import jit


@jit
def primal_and_complementarity(values, l, u, lb, ub, z, w, w_box):  # pragma: no cover - compiled
    r"""``(primal, complementarity)`` of the rows (values Cz, bounds l, u, multipliers w) and of the bounds on z.

    ``values`` or ``z`` of size 0 stand for zeros; a multiplier vector or bounds whose
    size is not theirs count as absent.
    """
    m = l.shape[0]
    nb = lb.shape[0]
    primal = 0.0
    comp = 0.0
    rows = values.shape[0] == m
    for i in range(m):
        v = values[i] if rows else 0.0
        if v != v:  # NaN: max() would skip it
            primal = np.inf
        primal = max(primal, l[i] - v, v - u[i])
        if w.shape[0] == m:
            wi = w[i]
            if wi != 0.0:
                bound = u[i] if wi > 0.0 else l[i]
                if np.isfinite(bound):
                    comp = max(comp, abs(wi) * abs(v - bound))
    if nb == ub.shape[0]:
        at = z.shape[0] == nb
        for k in range(nb):
            v = z[k] if at else 0.0
            if v != v:
                primal = np.inf
            primal = max(primal, lb[k] - v, v - ub[k])
            if w_box.shape[0] == nb:
                wk = w_box[k]
                bound = ub[k] if wk > 0.0 else lb[k]
                if wk != 0.0 and np.isfinite(bound):
                    comp = max(comp, abs(wk) * abs(v - bound))
    return primal, comp


@jit
def kkt_residuals(H, g, C, l, u, lb, ub, z, w, w_box):  # pragma: no cover - compiled
    r"""``(stationarity, primal, complementarity)`` of the module docstring, without equality rows.

    ``z`` of size 0 is the point Δ = 0 (H unused); ``w``, ``w_box``, ``lb``/``ub`` of
    size 0 count as absent. A NaN makes its residual infinite.
    """
    n = g.shape[0]
    m = C.shape[0]
    r = g.copy()
    at = z.shape[0] == n
    if at:
        for i in range(n):
            for k in range(n):
                r[i] += H[i, k] * z[k]
    if w.shape[0] == m:
        for i in range(m):
            wi = w[i]
            if wi == 0.0:
                continue
            for k in range(n):
                r[k] += C[i, k] * wi
    if w_box.shape[0] == n:
        for k in range(n):
            r[k] += w_box[k]
    stat = 0.0
    for k in range(n):
        a = abs(r[k])
        if a != a:  # NaN: max() would skip it
            stat = np.inf
        stat = max(stat, a)
    values = np.zeros(m if at else 0)
    if at:
        for i in range(m):
            s = 0.0
            for k in range(n):
                s += C[i, k] * z[k]
            values[i] = s
    primal, comp = primal_and_complementarity(values, l, u, lb, ub, z, w, w_box)
    return stat, primal, comp


_EMPTY = np.zeros(0)


def qp_kkt(qp, z, w, w_box, y=None) -> tuple[float, float, float]:
    """:func:`kkt_residuals` of a :class:`~controllers.qp.QP` at ``z`` (None: Δ = 0), equality rows joined to C as l = u = b.

    None for a multiplier counts as zeros.
    """
    C, l, u = qp.C, qp.l, qp.u
    if C is None:
        C, l, u = np.zeros((0, qp.n)), _EMPTY, _EMPTY
    w = _EMPTY if w is None else w
    if qp.A is not None and qp.n_eq:
        C = np.concatenate([qp.A, C])
        l, u = np.concatenate([qp.b, l]), np.concatenate([qp.b, u])
        y = np.zeros(qp.n_eq) if y is None else y
        w = np.concatenate([y, np.zeros(C.shape[0] - qp.n_eq) if w.shape[0] != C.shape[0] - qp.n_eq else w])
    boxed = qp.lb is not None and qp.ub is not None
    lb = qp.lb if boxed else _EMPTY
    ub = qp.ub if boxed else _EMPTY
    if not boxed and (qp.lb is not None or qp.ub is not None):  # one side only
        lb = qp.lb if qp.lb is not None else np.full(qp.n, -np.inf)
        ub = qp.ub if qp.ub is not None else np.full(qp.n, np.inf)
    w_box = _EMPTY if w_box is None or not lb.size else w_box
    return kkt_residuals(qp.H, qp.g, C, l, u, lb, ub, _EMPTY if z is None else z, w, w_box)


__all__ = ["kkt_residuals", "primal_and_complementarity", "qp_kkt"]
