r"""The horizon's QP in multiple-shooting form, as plain data: one block of each kind per stage.

Stage j = 0..N−1 holds the step :math:`u_j` of the controls and the step
:math:`x_{j+1}` of the state it leads to, from :math:`x_0 = 0` (the measured state is
not a decision):

.. math::

    \min \sum_{j=0}^{N-1} \tfrac12x_{j+1}^TQ_jx_{j+1} + u_j^TM_jx_{j+1}
        + \tfrac12u_j^TR_ju_j + q_j^Tx_{j+1} + r_j^Tu_j

    \text{s.t.}\quad x_{j+1} = A_jx_j + B_ju_j, \quad
    l_j \le C_{x,j}x_{j+1} + C_{u,j}u_j \le u_j, \quad l_{b,j} \le u_j \le u_{b,j} .

Eliminating the states, :math:`x_{j+1} = S_{j+1}z` with :math:`z = (u_0..u_{N-1})`,
gives exactly the condensed :class:`~controllers.qp.QP` of
:meth:`HorizonProblem.linearize` (the same H, g, C, bounds), which
:meth:`StageQP.to_condensed` builds for tests and fallbacks; the rows' order there
(constraint-major, then knot-major) is kept in ``order``, and every multiplier
``w`` a :class:`StageQP` takes or returns is in that condensed order, so that the
two forms' results compare entry by entry. Its storage and every operation on it
(:mod:`controllers.riccati_kernels`) are O(N).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from brachio.exceptions import ParamsError

from . import riccati_kernels
from .kernels import all_finite
from .kkt import primal_and_complementarity
from .qp import QP


@dataclass
class StageQP:
    """A multiple-shooting QP in the form of the module docstring.

    Attributes:
        A, B: Dynamics, shapes (N, nx, nx) and (N, nx, nu).
        Q, M, R: Objective blocks, (N, nx, nx), (N, nu, nx), (N, nu, nu).
        q, r: Linear terms, (N, nx) and (N, nu).
        Cx, Cu: Rows per stage, (N, m, nx) and (N, m, nu).
        l, u: Their bounds, (N, m); ±inf where absent.
        lb, ub: Bounds of the controls' steps, (N, nu).
        order: Index in the condensed QP's rows of stage row (j, i), at j·m + i, (N·m,).
    """

    A: np.ndarray
    B: np.ndarray
    Q: np.ndarray
    M: np.ndarray
    R: np.ndarray
    q: np.ndarray
    r: np.ndarray
    Cx: np.ndarray
    Cu: np.ndarray
    l: np.ndarray
    u: np.ndarray
    lb: np.ndarray
    ub: np.ndarray
    order: np.ndarray

    def __post_init__(self) -> None:
        N, nx, nu = self.B.shape
        m = self.Cx.shape[1] if self.Cx.ndim == 3 else -1
        shapes = {
            "A": (N, nx, nx), "Q": (N, nx, nx), "M": (N, nu, nx), "R": (N, nu, nu), "q": (N, nx),
            "r": (N, nu), "Cx": (N, m, nx), "Cu": (N, m, nu), "l": (N, m), "u": (N, m),
            "lb": (N, nu), "ub": (N, nu), "order": (N * m,),
        }  # fmt: skip
        for name, shape in shapes.items():
            if getattr(self, name).shape != shape:
                raise ParamsError(f"StageQP.{name}", getattr(self, name).shape, f"must be {shape} for B of shape {self.B.shape}")
        self._g: np.ndarray | None = None

    @property
    def horizon(self) -> int:
        """N, the number of stages."""
        return self.B.shape[0]

    @property
    def n(self) -> int:
        """Number of decisions of the condensed form, N·nu."""
        return self.B.shape[0] * self.B.shape[2]

    @property
    def n_in(self) -> int:
        """Number of rows, N·m."""
        return self.order.shape[0]

    @property
    def g(self) -> np.ndarray:
        r"""The condensed QP's linear term, :math:`g = \sum_j S_{j+1}^Tq_j + r_j` (N·nu,), by one adjoint pass."""
        if self._g is None:
            self._g = self.stationarity_vector(np.zeros(self.n), None, None)
        return self._g

    def finite(self) -> bool:
        """True when every block is finite (the bounds may be infinite)."""
        return all(all_finite(a, b) for a, b in ((self.A, self.B), (self.Q, self.M), (self.R, self.q), (self.r, self.Cx), (self.Cu, self.Cu)))

    def trajectory(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(X, U)``: the states :math:`x_1..x_N` (N, nx) of the steps z (N·nu,), and z as (N, nu)."""
        U = np.ascontiguousarray(z, dtype=float).reshape(self.B.shape[0], self.B.shape[2])
        X = np.empty(self.q.shape)
        riccati_kernels.linear_rollout(self.A, self.B, U, X)
        return X, U

    def stage_multipliers(self, w: np.ndarray | None) -> np.ndarray:
        """Multipliers of the rows in condensed order (or None for zeros) as an (N, m) array of stages."""
        if w is None:
            return np.zeros(self.l.shape)
        return np.asarray(w, dtype=float)[self.order].reshape(self.l.shape)

    def stationarity_vector(self, z: np.ndarray, w: np.ndarray | None, w_box: np.ndarray | None) -> np.ndarray:
        r""":math:`Hz + g + C^Tw + w_b` (N·nu,), in O(N) (:func:`controllers.riccati_kernels.reduced_gradient`)."""
        X, U = self.trajectory(z)
        out = np.empty(U.shape)
        wb = np.zeros(U.shape) if w_box is None else np.asarray(w_box, dtype=float).reshape(U.shape)
        riccati_kernels.reduced_gradient(
            self.A, self.B, self.Q, self.M, self.R, self.q, self.r, self.Cx, self.Cu, X, U, self.stage_multipliers(w), wb, out
        )
        return out.reshape(-1)

    def rows(self, z: np.ndarray) -> np.ndarray:
        """The rows' values Cz at the steps z, in condensed order, (N·m,)."""
        X, U = self.trajectory(z)
        values = np.empty(self.l.shape)
        riccati_kernels.row_values(self.Cx, self.Cu, X, U, values)
        out = np.empty(self.n_in)
        out[self.order] = values.reshape(-1)
        return out

    def objective(self, z: np.ndarray) -> float:
        r""":math:`\tfrac12z^THz + g^Tz`, as :meth:`controllers.qp.QP.objective` of the condensed form."""
        return float(0.5 * z @ (self.stationarity_vector(z, None, None) - self.g) + self.g @ z)

    def kkt_residuals(
        self, violation: np.ndarray, w: np.ndarray | None, w_box: np.ndarray | None
    ) -> tuple[float, float, float]:
        r"""The NLP's KKT residuals at the linearisation point, as :func:`controllers.kkt.qp_kkt` gives them for the condensed form.

        Stationarity :math:`\|g + C^Tw + w_b\|_\infty` by the adjoint pass, the primal
        residual and the complementarity by
        :func:`controllers.kkt.primal_and_complementarity` at Δ = 0, whose rows'
        residuals are their violations (``violation``, kept for the callers, is not read).
        """
        stat = self.stationarity_vector(np.zeros(self.n), w, w_box)
        stationarity = float(np.max(np.abs(stat))) if stat.size else 0.0
        w_rows = np.zeros(0) if w is None else self.stage_multipliers(w).reshape(-1)
        w_bounds = np.zeros(0) if w_box is None else np.asarray(w_box, dtype=float).reshape(-1)
        none = np.zeros(0)
        primal, comp = primal_and_complementarity(
            none, self.l.reshape(-1), self.u.reshape(-1), self.lb.reshape(-1), self.ub.reshape(-1), none, w_rows, w_bounds
        )
        return stationarity, primal, comp

    def to_condensed(self) -> QP:
        """The same QP with the states eliminated: the condensed :class:`~controllers.qp.QP` (O(N²) memory, O(N³) work).

        Column k of H and of C is the stationarity vector and the rows at the unit step
        :math:`e_k` (less g): the blocks' own products, no second copy of their maths.
        """
        n = self.n
        g = self.g
        H = np.empty((n, n))
        C = np.empty((self.n_in, n))
        unit = np.zeros(n)
        for k in range(n):
            unit[k] = 1.0
            H[:, k] = self.stationarity_vector(unit, None, None) - g
            C[:, k] = self.rows(unit)
            unit[k] = 0.0
        H = 0.5 * (H + H.T)
        l, u = np.empty(self.n_in), np.empty(self.n_in)
        l[self.order], u[self.order] = self.l.reshape(-1), self.u.reshape(-1)
        return QP(H=H, g=g.copy(), C=C, l=l, u=u, lb=self.lb.reshape(-1).copy(), ub=self.ub.reshape(-1).copy())


__all__ = ["StageQP"]
