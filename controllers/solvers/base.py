r"""What every QP backend shares: the :class:`QPSolver` interface, its limits, and the warm start.

A backend is one class with one method, ``solve(qp, warm) -> QPResult``, as each of
qpsolvers' ``solvers/*_.py`` adapters is one function: it unpacks the
:class:`~brachio.controllers.qp.QP`, calls its method, and fills a
:class:`~brachio.controllers.qp.QPResult` with the multipliers in the signs of
``controllers/qp.py``. It never raises for a solver failure: a QP it cannot solve is
a result with ``found = False`` and a ``status`` that says why.

Every backend takes the same three limits:

- ``eps_abs``, the absolute tolerance of the primal and dual residuals;
- ``max_iter``, an iteration limit, and ``time_limit`` [s], a wall-time limit of one
  ``solve``. Hitting either gives ``found = False`` with status ``"max_iter"`` or
  ``"time_limit"``, so that a QP never runs unbounded. A backend that cannot read a
  clock inside its iterations (ProxSuite, a compiled kernel) checks the time between
  its stages and on return; its iteration limit bounds each stage.
"""

from __future__ import annotations

import abc
import math
import time
from dataclasses import dataclass
from typing import Optional

import numpy as np

from brachio.exceptions import ParamsError

from ..qp import QP, QPResult

MAX_ITER = "max_iter"
TIME_LIMIT = "time_limit"


@dataclass(frozen=True)
class WarmStart:
    """A primal and dual guess for :meth:`QPSolver.solve`; None where there is none.

    Attributes:
        z: Primal guess, shape (n,).
        y: Equality multipliers, shape (p,).
        w: Multipliers of the rows of C, shape (m,).
        w_box: Multipliers of the bounds on z, shape (n,).
    """

    z: Optional[np.ndarray] = None
    y: Optional[np.ndarray] = None
    w: Optional[np.ndarray] = None
    w_box: Optional[np.ndarray] = None

    @property
    def empty(self) -> bool:
        """True when no guess is given at all (the solve is then cold)."""
        return self.z is None and self.y is None and self.w is None and self.w_box is None


def is_warm(warm: WarmStart | None) -> bool:
    """True when ``warm`` carries a guess."""
    return warm is not None and not warm.empty


class QPSolver(abc.ABC):
    """A QP backend: ``solve(qp, warm) -> QPResult``, with the limits of the module docstring.

    Args:
        eps_abs: Absolute tolerance of the primal and dual residuals.
        max_iter: Iteration limit of a solve (what an iteration is depends on the
            method: a ProxSuite iteration, an active-set step).
        time_limit: Wall-time limit of a solve [s]; ``math.inf`` for none.

    Attributes:
        name: The name it is registered under (:mod:`controllers.solvers`).
        eps_abs, max_iter, time_limit: As the arguments; changeable between solves.
    """

    name: str = ""

    def __init__(self, eps_abs: float = 1e-9, max_iter: int = 1000, time_limit: float = math.inf) -> None:
        if not (isinstance(eps_abs, (int, float)) and eps_abs > 0 and math.isfinite(eps_abs)):
            raise ParamsError("eps_abs", eps_abs, "must be a positive number")
        if not (isinstance(max_iter, (int, np.integer)) and not isinstance(max_iter, bool) and max_iter >= 1):
            raise ParamsError("max_iter", max_iter, "must be an integer >= 1")
        if not (isinstance(time_limit, (int, float)) and time_limit > 0):
            raise ParamsError("time_limit", time_limit, "must be > 0 [s] (math.inf for none)")
        self.eps_abs = float(eps_abs)
        self.max_iter = int(max_iter)
        self.time_limit = float(time_limit)

    @abc.abstractmethod
    def solve(self, qp: QP, warm: WarmStart | None = None) -> QPResult:
        """Solve ``qp``, from the guess ``warm`` when the backend uses one.

        Returns:
            The result; ``found`` is False when the QP was not solved (``status`` says
            why: ``"max_iter"``, ``"time_limit"``, ``"primal_infeasible"``, ...).
        """

    def reset(self) -> None:
        """Forget what past solves predict of the next one (nothing, unless a backend says so)."""

    def deadline(self) -> float:
        """The ``time.perf_counter()`` [s] by which a solve started now must end (inf without a time limit)."""
        limit = self.time_limit
        return limit if limit == math.inf else time.perf_counter() + limit

    def over_time(self, qp: QP, deadline: float, iterations: int = 0, **extras) -> QPResult | None:
        """A ``"time_limit"`` result when ``deadline`` has passed, else None."""
        if deadline == math.inf or time.perf_counter() <= deadline:
            return None
        return QPResult(qp, False, iterations=iterations, status=TIME_LIMIT, extras={"method": self.name, **extras})


__all__ = ["MAX_ITER", "QPSolver", "TIME_LIMIT", "WarmStart", "is_warm"]
