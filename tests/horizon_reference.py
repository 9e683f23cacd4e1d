r"""The NumPy reference of the horizon's QP, shared by the tests (``from horizon_reference import ...``).

From each term's own blocks (:meth:`controllers.terms.Term.blocks`, the one form of its
maths) and the sensitivities :math:`S_j`, the rows of the condensed QP are stacked
densely: a cost row is :math:`L(J_xS_j + J_u e_{j-1})` with residual :math:`Lr`, so
:math:`H = 2E^TE`, :math:`g = 2E^Te`; a constraint row is :math:`J_xS_j + J_u e_{j-1}`
with bounds :math:`l - c`, :math:`u - c`, free (±inf) when no entry exceeds
``FREE_ROW``. The compiled condensing is tested against it.
"""

import numpy as np

from brachio.controllers.kernels import FREE_ROW


def _rows(term, data):
    """The term's rows in z, knot-major: (K·m, n) Jacobians and (K·m,) values."""
    S = data.sensitivity
    N, nu = data.us.shape
    r, jx, ju = term.blocks(data)
    K = r.shape[0]
    rows = []
    for k in range(K):
        j = N - K + k
        G = jx[k] @ S[j]
        G[:, j * nu : (j + 1) * nu] += ju[k]
        rows.append(G)
    return np.vstack(rows), r.reshape(-1)


def reference_qp(problem, data):
    """``(H, g, C, l, u, free)`` of ``problem`` at ``data`` by dense NumPy (``problem.linearize`` fills S first)."""
    problem.linearize(data)
    n = data.us.size
    E, e = [np.zeros((0, n))], [np.zeros(0)]
    for term in problem.costs:
        G, r = _rows(term, data)
        K = r.size // term.size
        L = np.kron(np.eye(K), term.sqrt)
        E.append(L @ G)
        e.append(L @ r)
    E, e = np.vstack(E), np.concatenate(e)
    C, l, u = [np.zeros((0, n))], [np.zeros(0)], [np.zeros(0)]
    for constraint in problem.rows_order():
        G, c = _rows(constraint, data)
        K = c.size // constraint.size
        C.append(G)
        l.append(np.tile(constraint.lower, K) - c)
        u.append(np.tile(constraint.upper, K) - c)
    C, l, u = np.vstack(C), np.concatenate(l), np.concatenate(u)
    free = np.abs(C).max(axis=1, initial=0.0) <= FREE_ROW
    l[free], u[free] = -np.inf, np.inf
    return 2.0 * E.T @ E, 2.0 * E.T @ e, C, l, u, free
