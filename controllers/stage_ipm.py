r"""An interior-point solver of the multiple-shooting QP, O(N) per iteration, with soft rows built in.

:class:`StageIPMSolver` solves a :class:`~controllers.stage_qp.StageQP` by the
primal-dual method of :mod:`controllers.stage_ipm_kernels`: each Newton step is one
Riccati factorisation of the stage blocks with the barrier weights folded into the
stage cost, so an iteration costs O(N) whatever the number of active constraints
(the dual active set of :mod:`controllers.riccati` costs an LQ solve and O(k·N) per
constraint it adds, and k grows with N).

With ``soft=True`` it solves the ℓ1 exact-penalty (elastic) form of
:mod:`controllers.soft` directly: one slack :math:`s_i \ge 0` of cost
:math:`\rho s_i` per row, :math:`l - s \le Cz \le u + s`, the torque box hard. That QP
is always feasible, and when the hard QP is feasible with multipliers below ρ its
solution is the hard one (s = 0): a long horizon's infeasible linearisation is
planned through, not given up.

The method stops at a tolerance (stationarity, primal residuals and relative
complementarity at most ``eps_abs``·``TIGHTEN``), so its solution equals the exact
one to about that tolerance times the QP's conditioning (tested to 1e-8 against the
condensed active set). A solve that stalls short of it (rounding under the huge
barrier weights of a long horizon's active rows) is kept when its stationarity and
primal residuals are at most ``accept`` (status ``"solved_inaccurate"``,
``extras["residual"]`` the largest residual, complementarity included).
"""

from __future__ import annotations

import math

import numpy as np

from brachio.exceptions import ParamsError

from .riccati import StageQPResult
from .solvers import WarmStart
from .stage_ipm_kernels import ACCEPTED, MAX_ITER, NOT_FINITE, NOT_POSITIVE_DEFINITE, SOLVED, stage_ipm
from .stage_qp import StageQP
from .soft import DEFAULT_PENALTY

STATUS = {SOLVED: "solved", ACCEPTED: "solved_inaccurate", NOT_POSITIVE_DEFINITE: "not_positive_definite", MAX_ITER: "max_iter", NOT_FINITE: "not_finite"}

TIGHTEN = 1e-2
"""The method's target residual is ``eps_abs`` times this: the plans then equal the exact ones to 1e-8."""


class StageIPMSolver:
    r"""Solve :class:`StageQP` s by Mehrotra's predictor-corrector interior-point method on Riccati factors.

    Args:
        eps_abs: Tolerance of stationarity and primal residuals.
        soft: Solve the elastic form (soft rows, hard torque box).
        penalty: ρ of the soft rows [cost per unit of violation].
        max_iter: Newton iterations before the solve is reported not found.
        accept: Largest stationarity and primal residual of a stalled solve still reported found.
        mu0: The start's complementarity :math:`\lambda t` of each inequality.
    """

    def __init__(
        self,
        eps_abs: float = 1e-9,
        soft: bool = False,
        penalty: float = DEFAULT_PENALTY,
        max_iter: int = 60,
        accept: float = 1e-6,
        mu0: float = 1.0,
    ) -> None:
        for name, value in (("eps_abs", eps_abs), ("penalty", penalty), ("accept", accept), ("mu0", mu0)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ParamsError(name, value, "must be a positive, finite number")
        if not (isinstance(max_iter, (int, np.integer)) and max_iter >= 1):
            raise ParamsError("max_iter", max_iter, "must be an integer >= 1")
        if not isinstance(soft, (bool, np.bool_)):
            raise ParamsError("soft", soft, "must be True or False")
        self.eps_abs, self.soft, self.penalty = float(eps_abs), bool(soft), float(penalty)
        self.max_iter, self.accept, self.mu0 = int(max_iter), float(accept), float(mu0)

    def reset(self) -> None:
        """Nothing to forget: every solve starts afresh (an interior-point start is not warm)."""

    def solve(self, qp: StageQP, warm: WarmStart | None = None) -> StageQPResult:
        """Solve ``qp`` (``warm`` is accepted for the backends' signature and not used).

        Returns:
            A :class:`StageQPResult`: ``extras["method"]`` ``"interior_point"``,
            ``extras["soft"]`` True when some slack is above ``eps_abs`` (the hard QP
            had no solution to that tolerance) and ``extras["slack"]`` the slacks in the
            condensed rows' order. Never raises for a solver failure.
        """
        N, nx, nu = qp.B.shape
        m = qp.l.shape[1]
        X, U = np.empty((N, nx)), np.empty((N, nu))
        S, w = np.empty((N, m)), np.empty((N, m + nu))
        status, iterations, residual = stage_ipm(
            qp.A, qp.B, qp.Q, qp.M, qp.R, qp.q, qp.r, qp.Cx, qp.Cu, qp.l, qp.u, qp.lb, qp.ub, qp.defects_or_none(),
            self.soft, self.penalty, self.mu0, TIGHTEN * self.eps_abs, self.accept, self.max_iter, X, U, S, w,
        )  # fmt: skip
        if status not in (SOLVED, ACCEPTED):
            return StageQPResult(qp=qp, found=False, iterations=iterations, status=STATUS[status], extras={"method": "interior_point", "residual": residual})  # type: ignore[arg-type]
        slack = np.empty(qp.n_in)
        slack[qp.order] = S.reshape(-1)
        soft = bool(slack.size and np.max(slack) > self.eps_abs)
        extras = {"method": "interior_point", "soft": soft, "slack": slack, "residual": residual}
        return StageQPResult.of_stages(qp, U, w[:, :m], w[:, m:], iterations, STATUS[status], extras, X)

__all__ = ["StageIPMSolver"]
