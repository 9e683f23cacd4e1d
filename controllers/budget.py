r"""The time budget of a control call, and what a QP of a given size costs on this machine.

A controller meant for real time must answer within its control interval, whatever
the input. :class:`~brachio.controllers.nmpc.NMPC` gives each call a budget
(``NMPCSettings.time_budget``, by default the control interval) and keeps to it in
three ways:

- **between SQP iterations** it stops when the budget is spent, with the plan it has
  (its last iterate, whose torques are within their box; status ``"time_budget"``),
  and a line search out of time keeps the last accepted iterate;
- **before a QP** it asks :meth:`QPTimes.fits` whether a QP of that size can still
  fit: when not even the fastest solve of that size seen so far fits in the time
  left, the QP is not started (after the first QP of the call: the plan so far;
  before it: the fallback, recorded). A size not timed yet is taken to cost
  :meth:`QPTimes.prior`, about one ProxSuite iteration, so that a horizon far too
  long for its budget (N = 200: 0.1 s an iteration) is met by the fallback at once;
- **inside a QP** it relies on the solver's iteration limits (ProxSuite's
  ``max_iter`` outer and ``max_iter_in`` inner iterations; it has no time limit)
  and on the QPs being feasible: with the soft state limits
  (:mod:`brachio.controllers.soft`), a QP whose hard form is infeasible is found so
  in a few iterations and replaced by its always-feasible ℓ1 form, where ProxSuite's
  closest-feasible search had run an infeasible QP of the paper's size for 2.5 million
  inner iterations (97 s) before giving up (``docs/hostile-inputs.md``).

Within the budget nothing changes: a call that finishes early gives the same plan as
without one. A call that reaches it depends on the machine's speed, as any real-time
controller's does; ``time_budget = math.inf`` turns the budget off.
"""

from __future__ import annotations

import math
import time


class QPTimes:
    """Learns the cheapest solve of each QP size on this machine, to tell whether a QP still fits."""

    def __init__(self, prior=None) -> None:
        """``prior(n, m)`` [s] replaces :meth:`prior` when given (the multiple-shooting QPs cost O(N), not O(n³))."""
        self._fastest: dict[tuple[int, int], float] = {}
        if prior is not None:
            self.prior = prior  # type: ignore[method-assign]

    @staticmethod
    def prior(n: int, m: int) -> float:
        r"""What one solve of a size not timed yet is taken to cost [s]: :math:`4\cdot10^{-10} n^2 (n + m)`.

        About one ProxSuite iteration (its factorisation) on this project's machine:
        measured 0.1 s at n = 400, m = 1200 (N = 200), 10–30 ms at n = 200, 2 ms at
        n = 60; the model gives 0.1 s, 13 ms and 0.35 ms.
        """
        return 4e-10 * n * n * (n + m)

    def fastest(self, n: int, m: int) -> float:
        """The fastest timed solve of ``n`` variables and ``m`` rows [s]; :meth:`prior` before the first."""
        return self._fastest.get((n, m), self.prior(n, m))

    def record(self, n: int, m: int, elapsed: float, deadline: "Deadline | None" = None) -> None:
        """Learn from one solve that took ``elapsed`` [s] (wall time, an upper bound on its CPU time).

        Only a solve faster than the fastest of its size so far changes what is known. The
        first of a size is charged at most what ``deadline``'s own clock has counted since it
        began (:meth:`Deadline.spent`, the call's CPU time so far, which holds the solve's), so
        that one solve held up past the budget by other processes (wall time, no CPU) does not
        refuse its size for the rest of a run; the CPU clock is read only then (a system call).
        """
        fastest = self._fastest.get((n, m))
        if fastest is None:
            self._fastest[(n, m)] = elapsed if deadline is None else min(elapsed, deadline.spent())
        elif elapsed < fastest:
            self._fastest[(n, m)] = elapsed

    def fits(self, n: int, m: int, remaining: "float | Deadline", budget: float = math.inf) -> bool:
        """True when the fastest solve of that size seen so far takes less than ``remaining`` [s]
        (a number, or what is left of a :class:`Deadline`) and than the whole ``budget`` [s]
        (a QP that could never fit is not started, even untimed)."""
        fastest = self._fastest.get((n, m))
        if fastest is None:
            fastest = self.prior(n, m)
        if not fastest < budget:
            return False
        return remaining.allows(fastest) if isinstance(remaining, Deadline) else fastest < remaining


CLOCKS = {"cpu": time.thread_time, "wall": time.perf_counter}
"""How a budget is counted: the calling thread's CPU time, or wall time."""


class Deadline:
    """A budget [s] counted from now on a clock of :data:`CLOCKS`.

    ``"cpu"`` (the NMPC's default) counts the work of the calling thread only, so that
    other processes on a shared machine (seen here: calls of 0.3 ms stretched past
    70 ms by five concurrent jobs on two cores) do not change which plan a call
    returns; on a controller pinned to its own core the two clocks agree. ``"wall"``
    counts elapsed time.
    """

    def __init__(self, budget: float, clock: str = "cpu") -> None:
        self.budget = float(budget)
        self._now = CLOCKS[clock]
        finite = not math.isinf(self.budget)
        self.end = self._now() + self.budget if finite else math.inf
        self._wall_end = time.perf_counter() + self.budget if finite else math.inf

    def remaining(self) -> float:
        """Seconds left, ≤ 0 once past; inf for an infinite budget."""
        return math.inf if math.isinf(self.budget) else self.end - self._now()

    def allows(self, seconds: float) -> bool:
        """True when more than ``seconds`` [s] are left: ``seconds < remaining()``.

        The wall clock is read first: a thread's CPU time never runs ahead of the
        time elapsed, so when ``seconds`` fit in what is left by the wall clock they fit
        in what is left of the budget. Only when they do not is the budget's own clock
        read: the answer is the same, and a CPU clock read is a system call (about
        2 µs here, against 0.06 µs for the wall clock).
        """
        return seconds < self._wall_end - time.perf_counter() or seconds < self.remaining()

    def spent(self) -> float:
        """Seconds counted on the budget's clock since the deadline began; inf for an infinite budget
        (whose clock is not read)."""
        return math.inf if math.isinf(self.budget) else self.budget - self.remaining()

    def expired(self) -> bool:
        """True once the budget is spent."""
        return self.remaining() <= 0.0


__all__ = ["CLOCKS", "Deadline", "QPTimes"]
