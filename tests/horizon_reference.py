r"""The NumPy reference of the horizon's QP, shared by the tests (``from horizon_reference import ...``).

From each term's own blocks (:meth:`controllers.terms.Term.blocks`, the one form of its
maths) and the sensitivities :math:`S_j`, the rows of the condensed QP are stacked
densely: a cost row is :math:`L(J_xS_j + J_u e_{j-1})` with residual :math:`Lr`, so
:math:`H = 2E^TE`, :math:`g = 2E^Te`; a constraint row is :math:`J_xS_j + J_u e_{j-1}`
with bounds :math:`l - c`, :math:`u - c`, free (±inf) when no entry exceeds
``FREE_ROW``. The compiled condensing is tested against it.
"""

import numpy as np

from brachio.controllers import CostTerm
from brachio.controllers.kernels import FREE_ROW


class HandPlusTorque(CostTerm):
    """A test cost of state and control at once, :math:`r_j = X_j + u_{j-1}` (or :math:`\\dot X_j + u_{j-1}`
    with ``velocity``), written in NumPy as a new term would be: its blocks have a cross term M."""

    name = "mixed"

    def __init__(self, weight, velocity: bool = False) -> None:
        super().__init__(weight)
        self.velocity = velocity

    def fill(self, data, out, start, jacobians):
        hand = data.frame("swing_hand")
        N, nq = data.horizon, data.nq
        rows = out[start : start + 2 * N]
        rows[:, 0] = ((hand.Xdot if self.velocity else hand.X) + data.us).reshape(-1)
        if jacobians:
            rows[:, 1:] = 0.0
            block = rows.reshape(N, 2, -1)
            if self.velocity:
                block[:, :, 1 : 1 + nq], block[:, :, 1 + nq : 1 + 2 * nq] = hand.dXdot_dq, hand.J
            else:
                block[:, :, 1 : 1 + nq] = hand.J
            block[:, :, 1 + 2 * nq :] = np.eye(2)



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
