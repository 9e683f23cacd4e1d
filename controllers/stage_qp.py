r"""The horizon's QP in multiple-shooting form, as plain data: one block of each kind per stage.

Stage j = 0..N−1 holds the step :math:`u_j` of the controls and the step
:math:`x_{j+1}` of the state it leads to, from :math:`x_0 = 0` (the measured state is
not a decision):

.. math::

    \min \sum_{j=0}^{N-1} \tfrac12x_{j+1}^TQ_jx_{j+1} + u_j^TM_jx_{j+1}
        + \tfrac12u_j^TR_ju_j + q_j^Tx_{j+1} + r_j^Tu_j

    \text{s.t.}\quad x_{j+1} = A_jx_j + B_ju_j + d_j, \quad
    l_j \le C_{x,j}x_{j+1} + C_{u,j}u_j \le u_j, \quad l_{b,j} \le u_j \le u_{b,j} .

The defects :math:`d_j = \phi(\bar x_j, \bar u_j) - \bar x_{j+1}` are those of a
multiple-shooting linearisation point (:mod:`controllers.shooting`); a point that is a
rollout has none (``d`` None), and the QP is then the single-shooting one.

**Defects.** The solvers take d into the Riccati recursion itself
(:func:`controllers.riccati_kernels.lq_solve`: :math:`\bar p \mathrel{+}= \bar P_jd_j`,
:math:`h_u \mathrel{+}= M_jd_j`, closed-loop forward pass), once. The same QP in z alone
is the one without defects whose linear terms and bounds absorb the defects' free
response :math:`s_1 = d_0`, :math:`s_{j+1} = A_js_j + d_j` (the states of z = 0, so
:math:`x_{j+1} = S_{j+1}z + s_{j+1}`): :math:`\tilde q_j = q_j + Q_js_{j+1}`,
:math:`\tilde r_j = r_j + M_js_{j+1}`, :math:`\tilde l_j = l_j - C_{x,j}s_{j+1}`,
:math:`\tilde u_j = u_j - C_{x,j}s_{j+1}` (:meth:`StageQP.folded`, a constant of the
objective dropped): the condensed form's meaning of g, H, C and the residuals. The
solvers do not solve that form: s is an open-loop response, which over a long horizon
grows with the unstable modes of the linearised swing (:math:`|\tilde q|` of 2·10⁵ at
N = 400, ``docs/sparse.md``), and the solution cancels it in rounding.

Eliminating the states, :math:`x_{j+1} = S_{j+1}z` with :math:`z = (u_0..u_{N-1})`,
gives exactly the condensed :class:`~controllers.qp.QP` of
:meth:`HorizonProblem.linearize` (the same H, g, C, bounds), which
:meth:`StageQP.to_condensed` builds for tests and fallbacks (of the folded form when
there are defects); the rows' order there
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
        d: The defects :math:`d_j` (N, nx), or None for none (a rollout's QP).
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
    d: np.ndarray | None = None

    def __post_init__(self) -> None:
        N, nx, nu = self.B.shape
        m = self.Cx.shape[1] if self.Cx.ndim == 3 else -1
        shapes = {
            "A": (N, nx, nx), "Q": (N, nx, nx), "M": (N, nu, nx), "R": (N, nu, nu), "q": (N, nx),
            "r": (N, nu), "Cx": (N, m, nx), "Cu": (N, m, nu), "l": (N, m), "u": (N, m),
            "lb": (N, nu), "ub": (N, nu), "order": (N * m,),
        }  # fmt: skip
        if self.d is not None:
            shapes["d"] = (N, nx)
        for name, shape in shapes.items():
            if getattr(self, name).shape != shape:
                raise ParamsError(f"StageQP.{name}", getattr(self, name).shape, f"must be {shape} for B of shape {self.B.shape}")
        self._g: np.ndarray | None = None
        self._folded: StageQP | None = None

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
        d = self.Cu if self.d is None else self.d
        return all(all_finite(a, b) for a, b in ((self.A, self.B), (self.Q, self.M), (self.R, self.q), (self.r, self.Cx), (self.Cu, d)))

    @property
    def defect(self) -> float:
        r""":math:`\max_j\|d_j\|_\infty`, 0 without defects."""
        return float(np.max(np.abs(self.d))) if self.d is not None and self.d.size else 0.0

    def defects_or_none(self) -> np.ndarray:
        """``d``, or an array of no rows for none: the kernels' form (:func:`controllers.riccati_kernels.lq_solve`)."""
        return np.zeros((0, self.B.shape[1])) if self.d is None else self.d

    def folded(self) -> "StageQP":
        """The same QP in z without defects, their free response in its linear terms and bounds (module docstring); ``self`` without defects."""
        if self.d is None:
            return self
        if self._folded is None:
            s = np.empty(self.q.shape)
            riccati_kernels.affine_rollout(self.A, self.B, np.zeros(self.r.shape), self.d, s)
            cs = np.einsum("jia,ja->ji", self.Cx, s)
            self._folded = StageQP(
                A=self.A, B=self.B, Q=self.Q, M=self.M, R=self.R, q=self.q + np.einsum("jab,jb->ja", self.Q, s),
                r=self.r + np.einsum("jca,ja->jc", self.M, s), Cx=self.Cx, Cu=self.Cu, l=self.l - cs, u=self.u - cs,
                lb=self.lb, ub=self.ub, order=self.order,
            )  # fmt: skip
        return self._folded

    def trajectory(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(X, U)``: the states' steps :math:`x_1..x_N` (N, nx) of the steps z (N·nu,), defects included, and z as (N, nu)."""
        U = np.ascontiguousarray(z, dtype=float).reshape(self.B.shape[0], self.B.shape[2])
        X = np.empty(self.q.shape)
        if self.d is None:
            riccati_kernels.linear_rollout(self.A, self.B, U, X)
        else:
            riccati_kernels.affine_rollout(self.A, self.B, U, self.d, X)
        return X, U

    def _linear_trajectory(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(Sz, U)``: :meth:`trajectory` without the defects' free response."""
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
        r""":math:`Hz + g + C^Tw + w_b` (N·nu,), in O(N) (:func:`controllers.riccati_kernels.reduced_gradient`); of the folded form with defects."""
        return self.folded()._stationarity(z, w, w_box)

    def _stationarity(self, z: np.ndarray, w: np.ndarray | None, w_box: np.ndarray | None) -> np.ndarray:
        """:meth:`stationarity_vector` of these blocks, the defects not read."""
        X, U = self._linear_trajectory(z)
        out = np.empty(U.shape)
        wb = np.zeros(U.shape) if w_box is None else np.asarray(w_box, dtype=float).reshape(U.shape)
        riccati_kernels.reduced_gradient(
            self.A, self.B, self.Q, self.M, self.R, self.q, self.r, self.Cx, self.Cu, X, U, self.stage_multipliers(w), wb, out
        )
        return out.reshape(-1)

    def gradient_dot(self, dX: np.ndarray, z: np.ndarray) -> float:
        r""":math:`\sum_j q_j^T\Delta x_{j+1} + r_j^T\Delta u_j`: the objective's derivative at the point along the step (dX (N, nx), z (N·nu,))."""
        return float(np.sum(self.q * dX) + np.sum(self.r.reshape(-1) * np.asarray(z).reshape(-1)))

    def largest_costate(self, X: np.ndarray, z: np.ndarray, w: np.ndarray | None) -> float:
        r"""The largest multiplier :math:`\|\lambda_j\|_\infty` of the dynamics rows at the solution: states' steps X (N, nx), z, w.

        From stationarity in the states: :math:`\lambda_{N-1} = g_{x,N-1}`,
        :math:`\lambda_j = g_{x,j} + A_{j+1}^T\lambda_{j+1}`, with the stage gradients
        :math:`g_{x,j} = Q_jx_{j+1} + M_j^Tu_j + q_j + C_{x,j}^Tw_j` at its states
        (:func:`controllers.riccati_kernels.stage_gradients`). O(N); for the ℓ1 merit's
        penalty on the defects.
        """
        U = np.asarray(z, dtype=float).reshape(self.r.shape)
        gx, gu = np.empty(X.shape), np.empty(U.shape)
        riccati_kernels.stage_gradients(
            self.Q, self.M, self.R, self.q, self.r, self.Cx, self.Cu, X, U, self.stage_multipliers(w), np.zeros((0, 0)), gx, gu
        )
        lam = np.zeros(X.shape[1])
        largest = 0.0
        for j in range(X.shape[0] - 1, -1, -1):
            lam = gx[j] + (self.A[j + 1].T @ lam if j + 1 < X.shape[0] else 0.0)
            largest = max(largest, float(np.max(np.abs(lam))))
        return largest

    def rows(self, z: np.ndarray) -> np.ndarray:
        """The rows' values Cz at the steps z, in condensed order, (N·m,) (without the defects' part, which the folded bounds hold)."""
        X, U = self._linear_trajectory(z)
        values = np.empty(self.l.shape)
        riccati_kernels.row_values(self.Cx, self.Cu, X, U, values)
        out = np.empty(self.n_in)
        out[self.order] = values.reshape(-1)
        return out

    def objective(self, z: np.ndarray) -> float:
        r""":math:`\tfrac12z^THz + g^Tz`, as :meth:`controllers.qp.QP.objective` of the condensed (folded) form."""
        return float(0.5 * z @ (self.stationarity_vector(z, None, None) - self.g) + self.g @ z)

    def kkt_residuals(
        self, violation: np.ndarray, w: np.ndarray | None, w_box: np.ndarray | None
    ) -> tuple[float, float, float]:
        r"""The NLP's KKT residuals at the linearisation point, as :func:`controllers.kkt.qp_kkt` gives them for the condensed form.

        Stationarity :math:`\|g + C^Tw + w_b\|_\infty` by the adjoint pass, the primal
        residual and the complementarity by
        :func:`controllers.kkt.primal_and_complementarity` at Δ = 0, whose rows'
        residuals are their violations (``violation``, kept for the callers, is not read).
        With defects, g is the NLP's reduced gradient (the adjoint of the stage
        gradients q, r at the point, not the folded form's) and the primal residual
        also counts the largest defect.
        """
        stat = self._stationarity(np.zeros(self.n), w, w_box)
        stationarity = float(np.max(np.abs(stat))) if stat.size else 0.0
        w_rows = np.zeros(0) if w is None else self.stage_multipliers(w).reshape(-1)
        w_bounds = np.zeros(0) if w_box is None else np.asarray(w_box, dtype=float).reshape(-1)
        none = np.zeros(0)
        primal, comp = primal_and_complementarity(
            none, self.l.reshape(-1), self.u.reshape(-1), self.lb.reshape(-1), self.ub.reshape(-1), none, w_rows, w_bounds
        )
        return stationarity, max(primal, self.defect), comp

    def to_condensed(self) -> QP:
        """The same QP with the states eliminated: the condensed :class:`~controllers.qp.QP` (O(N²) memory, O(N³) work).

        Column k of H and of C is the stationarity vector and the rows at the unit step
        :math:`e_k` (less g): the blocks' own products, no second copy of their maths.
        With defects, that of the folded form.
        """
        if self.d is not None:
            return self.folded().to_condensed()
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
