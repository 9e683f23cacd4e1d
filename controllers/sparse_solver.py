r"""The NMPC's solver of multiple-shooting QPs: the exact Riccati active set first, the interior point when it gives up.

:class:`SparseSolver` tries :class:`~controllers.riccati.RiccatiSolver` (exact once its
active set is found, O(N) per active constraint) with room for ``active_max``
active constraints, and hands a QP it gives up on (more active constraints, or an
infeasible QP) to :class:`~controllers.stage_ipm.StageIPMSolver`, whose iterations
cost O(N) whatever the number of active constraints; with ``soft`` the latter solves
the ℓ1 exact-penalty form, so every QP gets a plan. An interior-point solve of a hard
(slack-free) QP that stalled short of its tolerance is redone by the active set when
the QP is small (``POLISH_MAX_N``), so that the plans stay those of the condensed path
to 1e-8. No QP goes to a dense solver.
Measured in ``docs/sparse.md``: on the multiple-shooting QPs of the closed loop (N = 50
to 400, some 10 to 60 active constraints) the active set with room for 100 takes 1–5 ms
where the interior point takes 15–20 iterations of about 1 ms at N = 400; the interior
point is for the infeasible or crowded QPs.
"""

from __future__ import annotations

import math

import numpy as np

from brachio.exceptions import ParamsError

from .budget import Deadline, QPTimes
from .qp import QPResult
from .riccati import RiccatiSolver
from .soft import DEFAULT_PENALTY
from .solvers import WarmStart
from .stage_ipm import StageIPMSolver
from .stage_qp import StageQP

ACTIVE_MAX = 100
"""Active constraints the Riccati active set may take before the interior point takes over
(N = 400 RTI from paper-1: 30 ms CPU at the median with 40, 9–11 ms with 100, docs/sparse.md)."""

POLISH_MAX_N = 200
"""Largest QP (N·nu decisions) whose interior-point solve, when it stalls short of its
tolerance (status ``"solved_inaccurate"``), is redone exactly by the active set with
room for ``POLISH_ACTIVE`` constraints (at most a few milliseconds at that size)."""
POLISH_ACTIVE = 100


def stage_prior(n: int, m: int) -> float:
    r"""What a multiple-shooting QP of ``n`` controls and ``m`` rows not timed yet is taken to cost [s]: :math:`2\cdot10^{-7}(n + m)`.

    About one Riccati active-set solve with few active constraints (O(N)), for
    :class:`~controllers.budget.QPTimes`: the dense model's :math:`n^2(n + m)` would
    refuse the long horizons this solver is for.
    """
    return 2e-7 * (n + m)


class StageQPTimes(QPTimes):
    """:class:`~controllers.budget.QPTimes` of the multiple-shooting QPs: :func:`stage_prior` before the first solve,
    and a size refused is tried again in time.

    The cost of one of these QPs depends on the QP far more than on its size (at N = 400:
    3 ms by the active set, 30 ms by the interior point from a hard start), so the first
    solve timed is a poor bound, and the base class, which never times a size again once
    it refuses it, then met every later call with the fallback (249 of 250 measured,
    ``docs/sparse.md``). Here each refusal halves the time kept for that size: after a
    slow solve, a few calls fall back, then one is tried, and its time is learnt.
    """

    def __init__(self) -> None:
        super().__init__(prior=stage_prior)

    def fits(self, n: int, m: int, remaining: "float | Deadline", budget: float = math.inf) -> bool:
        """As :meth:`QPTimes.fits`; when not, the size's kept time is halved."""
        if super().fits(n, m, remaining, budget):
            return True
        self._fastest[(n, m)] = 0.5 * self.fastest(n, m)
        return False


class SparseSolver:
    """Riccati active set, then the interior point (module docstring).

    Args:
        eps_abs: Tolerance of both.
        soft: The interior point solves the elastic form (soft rows).
        penalty: ρ of the soft rows.
        active_max: The active set's limit (0: every QP with an active constraint goes
            to the interior point).

    Attributes:
        active_set, interior_point: The two stages; polish: the active set with room for ``POLISH_ACTIVE``.
    """

    def __init__(self, eps_abs: float = 1e-9, soft: bool = False, penalty: float = DEFAULT_PENALTY, active_max: int = ACTIVE_MAX) -> None:
        if not (isinstance(active_max, (int, np.integer)) and active_max >= 0):
            raise ParamsError("active_max", active_max, "must be an integer >= 0")
        self.active_set = RiccatiSolver(eps_abs=eps_abs, max_active=int(active_max), fallback_max_n=0)
        self.interior_point = StageIPMSolver(eps_abs=eps_abs, soft=soft, penalty=penalty)
        self.polish = RiccatiSolver(eps_abs=eps_abs, max_active=POLISH_ACTIVE, fallback_max_n=0)

    @property
    def eps_abs(self) -> float:
        """The tolerance (both stages')."""
        return self.interior_point.eps_abs

    @eps_abs.setter
    def eps_abs(self, value: float) -> None:
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise ParamsError("eps_abs", value, "must be a positive, finite number")
        self.active_set.eps_abs = self.interior_point.eps_abs = self.polish.eps_abs = float(value)

    def reset(self) -> None:
        """Forget what past solves predict of the next QP."""
        self.active_set.reset()

    def warm_up(self, qp: StageQP) -> None:
        """Load both stages' compiled kernels (numba's cache) for the array types of ``qp``, before a timed loop."""
        self.active_set.solve(qp)
        self.interior_point.solve(qp)

    def solve(self, qp: StageQP, warm: WarmStart | None = None) -> QPResult:
        """Solve ``qp``: ``extras["method"]`` says which stage did (``"riccati_active_set"``, ``"interior_point"``),
        ``extras["gave_up"]`` why the active set did not, ``extras["soft"]`` whether a slack is used."""
        result = self.active_set.solve(qp, warm)
        if result.found:
            return result
        reason = result.status
        result = self.interior_point.solve(qp, warm)
        result.extras["gave_up"] = reason
        if result.status == "solved_inaccurate" and not result.extras.get("soft") and qp.n <= POLISH_MAX_N:
            exact = self.polish.solve(qp)  # the interior point stalled short of 1e-8: the exact solution, affordable
            if exact.found:
                exact.extras["gave_up"] = reason
                return exact
        return result


__all__ = ["ACTIVE_MAX", "POLISH_ACTIVE", "POLISH_MAX_N", "SparseSolver", "StageQPTimes", "stage_prior"]
