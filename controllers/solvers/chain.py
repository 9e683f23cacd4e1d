r"""The default backend (``"chain"``): the dual active-set method first, ProxSuite when it gives up.

Measured on the NMPC's closed loops (``docs/qp-solvers.md``): nearly all of the paper's
QPs have no active constraint, and at N = 50 most have one to three of some 220 rows
and bounds; the dual active-set method (:mod:`controllers.solvers.active_set`) solves
those exactly in a few steps, several times faster than ProxSuite. A QP goes to
ProxSuite (:mod:`controllers.solvers.proxsuite`) when

- it has a warm start or equality rows (the method starts from the unconstrained
  minimiser and takes inequality rows only, here);
- the last QP that went to ProxSuite had more than ``active_set_max`` active
  constraints (a crowded QP predicts a crowded next one): then the method is not tried;
- the method gives up: H not positive definite, more than ``active_set_max`` active
  constraints, a step without bound (an infeasible QP, which ProxSuite's
  infeasibility solving handles), its step limit, or a result that misses ``eps_abs``.

ProxSuite gets what remains of the time limit.
"""

from __future__ import annotations

import math
import time

from brachio.exceptions import ParamsError

from ..qp import QP, QPResult
from .active_set import ActiveSetSolver
from .base import QPSolver, WarmStart
from .proxsuite import ProxSuiteSolver


class ChainSolver(QPSolver):
    """Active set first, ProxSuite when it gives up (module docstring).

    Args:
        eps_abs, max_iter, time_limit: As :class:`~controllers.solvers.base.QPSolver`,
            for both stages (the time limit for the two together).
        active_set_max: Most active constraints the dual active-set method handles
            before it leaves the QP to ProxSuite.
        **proxsuite: Further arguments of :class:`~controllers.solvers.proxsuite.ProxSuiteSolver`.

    Attributes:
        active_set: The first stage.
        proxsuite: The second stage (one ProxSuite object, reused).
    """

    name = "chain"

    def __init__(
        self, eps_abs: float = 1e-9, max_iter: int = 1000, time_limit: float = math.inf, active_set_max: int = 10, **proxsuite
    ) -> None:
        if not (isinstance(active_set_max, int) and active_set_max >= 0):
            raise ParamsError("active_set_max", active_set_max, "must be an integer >= 0")
        self.active_set = ActiveSetSolver(eps_abs, max_iter, time_limit, max_active=active_set_max)
        self.proxsuite = ProxSuiteSolver(eps_abs, max_iter, time_limit, **proxsuite)
        super().__init__(eps_abs, max_iter, time_limit)
        self._last_active = 0  # active constraints of the last QP ProxSuite solved

    def __setattr__(self, name: str, value) -> None:
        """Setting a limit sets it for both stages too."""
        super().__setattr__(name, value)
        if name in ("eps_abs", "max_iter"):
            setattr(self.active_set, name, value)
            setattr(self.proxsuite, name, value)

    def reset(self) -> None:
        """Forget what past solves predict of the next QP (the active-set method's go-ahead); keeps ProxSuite's object."""
        self._last_active = 0

    def solve(self, qp: QP, warm: WarmStart | None = None) -> QPResult:
        """Solve ``qp`` by the first stage that succeeds (module docstring)."""
        deadline = self.deadline()
        stage = self.active_set
        if self._last_active <= stage.max_active and (warm is None or warm.empty) and not qp.n_eq:
            stage.time_limit = self.time_limit
            result = stage.solve(qp)
            if result.found:
                return result
            late = self.over_time(qp, deadline, result.iterations)
            if late is not None:
                return late
        stage = self.proxsuite
        stage.time_limit = self.time_limit if deadline == math.inf else max(deadline - time.perf_counter(), 1e-9)
        result = stage.solve(qp, warm)
        self._last_active = result.extras.get("active", self._last_active)
        return result


__all__ = ["ChainSolver"]
