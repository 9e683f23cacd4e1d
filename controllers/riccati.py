r"""A structure-exploiting solver of the multiple-shooting QP: Riccati factors inside a dual active-set method.

:class:`RiccatiSolver` solves a :class:`~controllers.stage_qp.StageQP` in O(N) work per
active constraint: one Riccati factorisation of the stage blocks
(:func:`controllers.riccati_kernels.factorize`), the unconstrained minimiser by one
LQ solve, then Goldfarb and Idnani's dual active-set steps with every product by the
inverse condensed Hessian made on the factors (:func:`controllers.stage_active_set.stage_active_set`).
A warm start's multipliers (the last QP's, shifted) are its guess of the active set
(:func:`working_set`): it starts at the optimum with those constraints as equalities
(those of negative multiplier dropped), so that a call adds only the constraints that
changed. In a long horizon's closed loop the active constraints grow with N, and a cold
start's steps with them: O(N) steps of O(N) each, the N² that ``docs/sparse.md`` measured.
It is the same method as the condensed path's first try
(:func:`controllers.active_set.dual_active_set`), so the two give the same solution
to rounding: it is exact once the active set is found (no tolerance of an iterative
method). When it gives up (H not positive definite, more than ``max_active`` active
constraints, an infeasible QP, or a result that misses ``eps_abs``), a QP of at most
``fallback_max_n`` decisions is condensed (:meth:`StageQP.to_condensed`, O(N²)) and
handed to ``fallback``, a :class:`~controllers.solvers.chain.ChainSolver` whose infeasibility
solving gives the closest feasible step; ``extras["method"]`` says which way it went.
A larger one is reported not found (status ``"gave_up: <reason>"``): the dense
solve of a long horizon's infeasible QP takes seconds to minutes (measured in
``docs/sparse.md``), which no control call can wait for, and the controller's own
fallback (the previous plan, recorded as such) is the answer then.

The signature is the QP backends': plain data in, a :class:`QPResult`
out (a :class:`StageQPResult`, whose residuals are computed on the stage form).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from brachio.exceptions import ParamsError

from .solvers.active_set import SOLVED, STATUS
from .qp import QPResult
from .solvers import ChainSolver, WarmStart
from .stage_active_set import guessed_set, stage_active_set
from .stage_qp import StageQP


@dataclass
class StageQPResult(QPResult):
    r"""A :class:`QPResult` of a :class:`StageQP`: z the controls' steps (N·nu,), w in the condensed rows' order,
    ``states`` the states' steps :math:`\Delta x_1..\Delta x_N` (N, nx) as the solver's closed-loop passes gave them."""

    states: np.ndarray | None = None

    @classmethod
    def of_stages(
        cls, qp: StageQP, U: np.ndarray, w: np.ndarray, w_box: np.ndarray, iterations: int, status: str, extras: dict, X: np.ndarray | None = None
    ) -> "StageQPResult":
        """A found result from stage arrays: controls U (N, nu), the rows' multipliers w (N, m, put in the condensed order), w_box (N, nu), states X (N, nx)."""
        w_rows = np.empty(qp.n_in)
        w_rows[qp.order] = w.reshape(-1)
        return cls(
            qp=qp,  # type: ignore[arg-type]
            found=True,
            z=U.reshape(-1),
            y=np.zeros(0),
            w=w_rows,
            w_box=w_box.reshape(-1),
            iterations=iterations,
            status=status,
            extras=extras,
            states=X,
        )

    def primal_residual(self) -> float:
        r"""Largest violation of the rows and bounds, :math:`\max([Cz - u]_+, [l - Cz]_+, ...)`; ``inf`` without a solution."""
        if not self.found or self.z is None or not np.all(np.isfinite(self.z)):
            return math.inf
        qp: StageQP = self.qp.folded()  # type: ignore[attr-defined]
        cz = qp.rows(self.z)
        l, u = np.empty(qp.n_in), np.empty(qp.n_in)
        l[qp.order], u[qp.order] = qp.l.reshape(-1), qp.u.reshape(-1)
        parts = [0.0]
        if cz.size:
            parts.append(float(np.max(np.maximum(cz - u, l - cz))))
        parts += [float(np.max(qp.lb.reshape(-1) - self.z)), float(np.max(self.z - qp.ub.reshape(-1)))]
        return max(parts)

    def dual_residual(self) -> float:
        r"""Stationarity :math:`\|Hz + g + C^Tw + w_b\|_\infty` by the adjoint pass; ``inf`` without a solution."""
        if not self.found or self.z is None or not np.all(np.isfinite(self.z)):
            return math.inf
        qp: StageQP = self.qp  # type: ignore[assignment]
        return float(np.max(np.abs(qp.stationarity_vector(self.z, self.w, self.w_box))))


def working_set(qp: StageQP, warm: WarmStart | None, tol: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The active set that ``warm``'s multipliers guess, in the numbering of :func:`stage_active_set`: the constraints
    and sides (+1 upper, −1 lower: ProxSuite's signs) of the multipliers above ``tol`` in magnitude; empty without any
    (a cold start).

    Multipliers of the wrong size are no guess (a QP of another horizon). ``tol`` keeps an interior point's
    multipliers of the inactive rows (tiny, but none zero) out of the guess."""
    N, nu = qp.lb.shape
    w = warm.w if warm is not None and warm.w is not None and np.shape(warm.w) == (qp.n_in,) else _NONE
    w_box = warm.w_box if warm is not None and warm.w_box is not None and np.shape(warm.w_box) == (N * nu,) else _NONE
    return guessed_set(np.ascontiguousarray(w, dtype=float), qp.order, np.ascontiguousarray(w_box, dtype=float), float(tol))


_NONE = np.zeros(0)


class RiccatiSolver:
    """Solve :class:`StageQP` s by the method of the module docstring.

    Args:
        eps_abs: Tolerance of the result: stationarity, violations and the active
            constraints' distances to their bounds.
        max_active: Most active constraints before the QP goes to ``fallback``. Each
            costs an LQ solve and O(k·N); at a hundred active the method still beats
            condensing at N ≥ 100 (see ``docs/sparse.md``).
        fallback_max_n: Largest QP (decisions N·nu) handed to ``fallback`` when the
            method gives up (100: the N = 50 QPs, whose dense solve takes milliseconds).

    Attributes:
        fallback: The :class:`~controllers.solvers.chain.ChainSolver` of the condensed form, for the QPs given up.
    """

    def __init__(self, eps_abs: float = 1e-9, max_active: int = 100, fallback_max_n: int = 100) -> None:
        if not (eps_abs > 0):
            raise ParamsError("eps_abs", eps_abs, "must be > 0")
        if not (isinstance(max_active, (int, np.integer)) and max_active >= 0):
            raise ParamsError("max_active", max_active, "must be an integer >= 0")
        self.max_active = int(max_active)
        if not (isinstance(fallback_max_n, (int, np.integer)) and fallback_max_n >= 0):
            raise ParamsError("fallback_max_n", fallback_max_n, "must be an integer >= 0")
        self.fallback_max_n = int(fallback_max_n)
        self.fallback = ChainSolver(eps_abs=eps_abs)
        self.eps_abs = float(eps_abs)

    @property
    def eps_abs(self) -> float:
        """The tolerance (the fallback's too)."""
        return self._eps_abs

    @eps_abs.setter
    def eps_abs(self, value: float) -> None:
        self._eps_abs = float(value)
        self.fallback.eps_abs = float(value)

    def reset(self) -> None:
        """Forget what past solves predict of the next QP (the fallback's active-set go-ahead)."""
        self.fallback.reset()

    def solve(self, qp: StageQP, warm: WarmStart | None = None) -> QPResult:
        """Solve ``qp``. The warm start's multipliers are the method's guess of the active set
        (:func:`working_set`: only the work depends on it, not the solution); it is passed to the fallback too.

        Returns:
            A :class:`StageQPResult` (``extras["method"]``: ``"riccati_active_set"``),
            or the fallback's result on the condensed form (``extras["method"]``
            ``"proxsuite"`` etc., and ``extras["gave_up"]`` the reason). Never raises
            for a solver failure.
        """
        N, nx, nu = qp.B.shape
        m = qp.l.shape[1]
        K, Lu = np.empty((N, nu, nx)), np.empty((N, nu, nu))
        X, U = np.empty((N, nx)), np.empty((N, nu))
        w, w_box = np.empty((N, m)), np.empty((N, nu))
        start, start_side = working_set(qp, warm, self._eps_abs)
        status, steps, active = stage_active_set(
            qp.A, qp.B, qp.Q, qp.M, qp.R, qp.q, qp.r, qp.Cx, qp.Cu, qp.l, qp.u, qp.lb, qp.ub, qp.defects_or_none(),
            self.max_active, self._eps_abs, K, Lu, X, U, w, w_box, start, start_side,
        )  # fmt: skip
        if status != SOLVED and qp.n > self.fallback_max_n:
            return StageQPResult(qp=qp, found=False, iterations=steps, status=f"gave_up: {STATUS[status]}", extras={"active": active})  # type: ignore[arg-type]
        if status != SOLVED:
            result = self.fallback.solve(qp.to_condensed(), warm)
            result.extras["gave_up"] = STATUS[status]
            return result
        return StageQPResult.of_stages(qp, U, w, w_box, steps, "solved", {"method": "riccati_active_set", "active": active}, X)


__all__ = ["RiccatiSolver", "StageQPResult", "working_set"]
