r"""The DAQP backend (``"daqp"``): Arnström, Bemporad and Axehill's dual active-set solver.

DAQP (PyPI ``daqp``, *A dual active-set solver for embedded quadratic programming
using recursive LDLᵀ updates*, IEEE TAC 2022) solves

.. math::

    \min_z \tfrac12 z^THz + f^Tz \quad\text{s.t.}\quad l_b \le z \le u_b, \quad
    b_l \le Az \le b_u,

the simple bounds given as the first entries of :math:`b_l, b_u`. The adapter passes
the QP's bounds on z there, then the rows of C, then the equality rows (sense 5). Its
multipliers ``lam`` are in the QP's signs (positive on an upper bound). Like the
``"active_set"`` backend it starts cold from the unconstrained minimiser; a warm start
is passed as DAQP's ``primal_start`` and ``dual_start``.
"""

from __future__ import annotations

import math

import daqp
import numpy as np

from ..qp import QP, QPResult
from .base import MAX_ITER, TIME_LIMIT, QPSolver, WarmStart, is_warm

_INFINITY = 1e30  # DAQP_INF: a bound at or beyond it is absent
_STATUS = {1: "solved", 2: "solved", -1: "primal_infeasible", -2: "cycling", -3: "dual_infeasible",
           -4: MAX_ITER, -5: "not_convex", -6: "overdetermined", -7: TIME_LIMIT}
_EQUALITY = 5


class DAQPSolver(QPSolver):
    """DAQP behind the :class:`~controllers.solvers.base.QPSolver` interface.

    Args:
        eps_abs: DAQP's primal tolerance (its dual tolerance stays at its default, 1e-12).
        max_iter: DAQP's ``iter_limit`` (an iteration adds or removes a constraint).
        time_limit: DAQP's ``time_limit`` [s] where its build reads a clock; checked on
            return as well.

    The result's ``extras``: ``"method"`` (``"daqp"``), ``"active"`` (nonzero
    multipliers) and DAQP's ``"solve_time"`` [s].
    """

    name = "daqp"

    def solve(self, qp: QP, warm: WarmStart | None = None) -> QPResult:
        """Solve ``qp``; ``warm.z`` and the multipliers become DAQP's primal and dual start."""
        deadline = self.deadline()
        n, m, p = qp.n, qp.n_in, qp.n_eq
        box = qp.lb is not None or qp.ub is not None
        ms = n if box else 0
        lower = np.full(ms + m + p, -_INFINITY)
        upper = np.full(ms + m + p, _INFINITY)
        if qp.lb is not None:
            np.maximum(qp.lb, -_INFINITY, out=lower[:ms])
        if qp.ub is not None:
            np.minimum(qp.ub, _INFINITY, out=upper[:ms])
        if m:
            np.maximum(qp.l, -_INFINITY, out=lower[ms : ms + m])
            np.minimum(qp.u, _INFINITY, out=upper[ms : ms + m])
        rows = [qp.C] if m else []
        if p:
            lower[ms + m :] = upper[ms + m :] = qp.b
            rows.append(qp.A)
        A = np.vstack(rows) if rows else np.zeros((0, n))
        sense = np.zeros(ms + m + p, dtype=np.int32)
        sense[ms + m :] = _EQUALITY
        options = {"primal_tol": self.eps_abs, "iter_limit": self.max_iter}
        if self.time_limit < math.inf:
            options["time_limit"] = self.time_limit
        if is_warm(warm):
            if warm.z is not None:
                options["primal_start"] = np.ascontiguousarray(warm.z, dtype=float)
            dual = np.zeros(ms + m + p)
            for start, stop, guess in ((0, ms, warm.w_box), (ms, ms + m, warm.w), (ms + m, ms + m + p, warm.y)):
                if guess is not None and stop > start:
                    dual[start:stop] = guess
            options["dual_start"] = dual
        try:
            z, _, exitflag, info = daqp.solve(qp.H, qp.g, A, upper, lower, sense, **options)
        except Exception as error:  # noqa: BLE001 - a solver error is a failed result
            return QPResult(qp, False, status=f"error: {error}", extras={"method": self.name})
        iterations = int(info["iterations"])
        lam = np.asarray(info["lam"], dtype=float)
        active = int(np.count_nonzero(lam))
        late = self.over_time(qp, deadline, iterations, active=active)
        if late is not None:
            return late
        status = _STATUS.get(int(exitflag), f"exitflag {int(exitflag)}")
        z = np.asarray(z, dtype=float)
        found = status == "solved" and bool(np.all(np.isfinite(z)))
        return QPResult(
            qp=qp,
            found=found,
            z=z,
            y=lam[ms + m :],
            w=lam[ms : ms + m],
            w_box=lam[:ms] if box else None,
            iterations=iterations,
            status=status if found or status != "solved" else "non_finite",
            extras={"method": self.name, "active": active, "solve_time": float(info["solve_time"])},
        )


__all__ = ["DAQPSolver"]
