r"""The ProxSuite backend (``"proxsuite"``): dense ProxQP, one solver object reused from call to call.

The object is kept across calls, so that its allocations, and the warm starts, carry
over from one solve to the next; it is rebuilt only when the problem's dimensions or
the way of passing the bounds change. ProxSuite has no time limit of its own: the
time limit is checked between the warm attempt and the cold retry, and on return.

ProxSuite's build without AVX (``proxsuite_pywrap``) is used, not the AVX2 one its
package picks on a CPU that has it, so that a solve's bits do not depend on where its
memory lies (:func:`load_proxqp`, ``docs/design.md``); it is slower (``docs/obstacles.md``).
"""

from __future__ import annotations

import importlib
import math
import sys
import types
import warnings
from typing import Any

import numpy as np

from brachio.exceptions import ParamsError

from ..kernels import all_finite, clip_into, row_ranges_reach_bounds
from ..qp import QP, QPResult
from .base import QPSolver, WarmStart, is_warm

PLAIN_BUILD = "proxsuite.proxsuite_pywrap"
"""ProxSuite's build without AVX: its SIMD vectors are 16 bytes, the alignment of every malloc block."""


def load_proxqp() -> types.ModuleType:
    r"""ProxSuite's ``proxqp`` module from its build without AVX, whose solves do not depend on memory addresses.

    ProxSuite's package loads its AVX-512 or AVX2 build when the CPU has it. With the
    AVX2 build (ProxSuite 0.8) the same sequence of QPs, solved by the same sequence of
    calls, is rounded differently in the last bits of z and of the multipliers from one
    process, or one round, to the next, and not when every malloc block is 64-byte
    aligned: the result depends on where malloc put ProxSuite's workspace. Its headers
    show why: the dense LDLT's allocator aligns to ``alignof(max_align_t)`` = 16 bytes
    although the SIMD vector is 32 bytes wide, and the workspace is read through Eigen
    maps declared unaligned, whose vectorised loops start at the first 32-byte boundary,
    0 or 16 bytes into a block as malloc placed it. On the sphere lines such a last bit
    later makes an SQP iteration succeed in one process and fail in another
    (``docs/obstacles.md``). The SSE2 build's vectors are 16 bytes, the alignment every
    malloc block has, and its solves repeat to the bit.

    The package picks its build at import, from ``proxsuite.instructionset``, and two of
    its builds cannot be loaded in one process (their types clash); the import is made
    here with an ``instructionset`` that reports no AVX. When ``proxsuite`` was already
    imported by someone else, its build is kept, with a warning if it is not the plain one.
    """
    if "proxsuite" not in sys.modules:
        stub = types.ModuleType("proxsuite.instructionset")
        stub.has_AVX2 = stub.has_AVX512F = lambda: False
        sys.modules["proxsuite.instructionset"] = stub
        try:
            package = importlib.import_module("proxsuite")
        finally:
            del sys.modules["proxsuite.instructionset"]
        if vars(package).get("instructionset") is stub:  # the real one is imported again when asked for
            delattr(package, "instructionset")
    package = sys.modules["proxsuite"]
    proxqp = package.proxqp
    if not proxqp.__name__.startswith(PLAIN_BUILD + "."):
        warnings.warn(
            f"ProxSuite was imported before brachio's backend and uses {proxqp.__name__}: "
            "its solves can differ in their last bits from one process to another",
            RuntimeWarning,
            stacklevel=2,
        )
    return proxqp


proxqp = load_proxqp()

# ProxSuite takes finite numbers; an absent bound is sent as this one.
_INFINITY = 1e20

_STATUS = {
    proxqp.PROXQP_SOLVED: "solved",
    proxqp.PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE: "closest_feasible",
    proxqp.PROXQP_MAX_ITER_REACHED: "max_iter",
    proxqp.PROXQP_PRIMAL_INFEASIBLE: "primal_infeasible",
    proxqp.PROXQP_DUAL_INFEASIBLE: "dual_infeasible",
    proxqp.PROXQP_NOT_RUN: "not_run",
}
_FOUND = {"solved", "closest_feasible"}
_SOLVED = proxqp.PROXQP_SOLVED
_PROXSUITE_MU_IN = 0.1  # ProxSuite's default_mu_in


def _status(status: Any) -> str:
    """Our name of a ProxSuite status (the common case first: hashing its enum is slow)."""
    if status == _SOLVED:
        return "solved"
    return _STATUS.get(status, str(status))


def _needed_rows(qp: QP) -> np.ndarray | None:
    r"""Indices of the rows of C that can be active within the bounds on z, or None for all.

    Over the box :math:`l_b \le z \le u_b`, row i of Cz ranges over
    :math:`[C_i^+l_b + C_i^-u_b,\ C_i^+u_b + C_i^-l_b]` (:math:`C^\pm` the positive and
    negative parts). A row whose range lies inside :math:`[l_i, u_i]` with a margin
    :math:`10^{-6}(1 + \|C_i\|_1)` (far above what the solver's tolerance lets z stray
    outside the box) holds at every candidate solution: it is redundant, its
    multiplier is 0, and leaving it out changes neither the solution nor its KKT
    conditions. Rows with infinite bounds on both sides are always redundant.
    """
    lb, ub = qp.lb, qp.ub
    if not (np.all(np.isfinite(lb)) and np.all(np.isfinite(ub)) and np.all(lb <= ub)):
        return None
    needed = np.empty(qp.n_in, dtype=np.bool_)
    if row_ranges_reach_bounds(qp.C, qp.l, qp.u, lb, ub, needed) == qp.n_in:
        return None
    return np.flatnonzero(needed)


def _scatter(values: np.ndarray, index: np.ndarray, size: int) -> np.ndarray:
    """A vector of ``size`` zeros with ``values`` at ``index``."""
    out = np.zeros(size)
    out[index] = values
    return out


class ProxSuiteSolver(QPSolver):
    r"""Dense ProxQP behind the :class:`~controllers.solvers.base.QPSolver` interface.

    Two ways to pass the bounds ``lb ≤ z ≤ ub``, chosen per call:

    - **cold** (no guess given): as ProxSuite's own box constraints, from its
      equality-constrained initial guess (the unconstrained minimiser). Measured on the
      paper's closed-loop QPs, most are solved in 1 iteration this way, against 5–8
      from a zero warm start;
    - **warm** (a primal or dual guess given): as extra rows of C, because with box
      constraints ProxSuite refuses a full dual guess and can crash on a partial one
      (``docs/design.md``). A warm attempt gets at most ``warm_max_iter`` iterations
      before a cold retry.

    Args:
        eps_abs, max_iter, time_limit: As :class:`~controllers.solvers.base.QPSolver`
            (``eps_abs`` bounds the duality gap too, which ProxSuite checks).
        infeasibility_solving: Ask ProxSuite for the closest primal-feasible solution
            of an infeasible QP (status ``"closest_feasible"``) instead of failing:
            linearised state bounds can be infeasible when the state is already at
            them and the torque cannot stop it in time.
        warm_max_iter: Iteration limit of a warm-started attempt, before the cold
            retry (warm solves of the NMPC's QPs take 1–30 iterations; a stalled one
            runs to any limit).
        mu_in: ProxSuite's initial proximal parameter of the inequalities
            (``default_mu_in``, ProxSuite's default 0.1). Measured on the NMPC's QPs at
            N = 50: 1e-4 takes 11 iterations at the median where 0.1 takes 17.
        drop_redundant_rows: Leave out of ProxSuite's problem the rows of C that no z
            within the bounds ``lb ≤ z ≤ ub`` can bring near their limits (an exact
            presolve, see :func:`_needed_rows`); their multipliers are reported as 0.
        presolve_min_rows: Presolve only QPs with at least this many rows of C. Measured
            on the NMPC: at N = 50 (300 rows, about 60 % redundant) it halves the QP
            time; at the paper's N = 5 (30 rows) its products cost more than ProxSuite
            saves.

    The result's ``extras``: ``"method"`` (``"proxsuite"``), ``"active"`` (nonzero
    multipliers), ``"pri_res"`` and ``"dua_res"`` (ProxSuite's residuals).

    Attributes:
        retry_cold: After a failed warm-started solve, retry once from scratch.
    """

    name = "proxsuite"

    def __init__(
        self,
        eps_abs: float = 1e-9,
        max_iter: int = 1000,
        time_limit: float = math.inf,
        infeasibility_solving: bool = True,
        warm_max_iter: int = 40,
        mu_in: float = 1e-4,
        drop_redundant_rows: bool = True,
        presolve_min_rows: int = 100,
    ) -> None:
        super().__init__(eps_abs, max_iter, time_limit)
        if not (int(warm_max_iter) >= 1):
            raise ParamsError("warm_max_iter", warm_max_iter, "must be >= 1")
        if not (mu_in > 0 and math.isfinite(mu_in)):
            raise ParamsError("mu_in", mu_in, "must be > 0")
        self.warm_max_iter = int(warm_max_iter)
        self.max_iter_in = 1500  # ProxSuite's inner iterations per outer one (its default)
        self.mu_in = float(mu_in)
        self.infeasibility_solving = bool(infeasibility_solving)
        self.retry_cold = True
        self.drop_redundant_rows = bool(drop_redundant_rows)
        self.presolve_min_rows = int(presolve_min_rows)
        self._solver: Any = None
        self._layout: tuple | None = None

    def _setup(self, n: int, n_eq: int, n_in: int, native_box: bool, mu_in: float | None = None) -> Any:
        solver = proxqp.dense.QP(n, n_eq, n_in, True) if native_box else proxqp.dense.QP(n, n_eq, n_in)
        settings = solver.settings
        settings.eps_abs = self.eps_abs
        settings.eps_rel = 0.0
        settings.max_iter = self.max_iter
        settings.max_iter_in = self.max_iter_in
        settings.verbose = False
        settings.default_mu_in = self.mu_in if mu_in is None else mu_in
        settings.primal_infeasibility_solving = self.infeasibility_solving
        # Primal and dual residuals alone let ProxSuite stop with a multiplier on an
        # inactive row (z off its bound by 1e-4 on a 2-variable QP, reported "solved"):
        # the duality gap check enforces complementarity too.
        settings.check_duality_gap = True
        settings.eps_duality_gap_abs = self.eps_abs
        settings.eps_duality_gap_rel = 0.0
        return solver

    def _buffers(self, n: int, slots: int, bound_rows: bool) -> None:
        """ProxSuite's C, l, u (and dual guess), kept while the layout holds.

        With the bounds as rows, they are the last n rows of C: an identity block
        written once.
        """
        n_in = slots + (n if bound_rows else 0)
        self._C = np.zeros((n_in, n))
        if bound_rows:
            self._C[slots:] = np.eye(n)
        self._l = np.empty(n_in)
        self._u = np.empty(n_in)
        self._z_guess = np.zeros(n_in)
        self._lb = np.empty(n)
        self._ub = np.empty(n)

    def solve(self, qp: QP, warm: WarmStart | None = None) -> QPResult:
        """Solve ``qp`` cold, or warm-started from ``warm`` (zeros where a guess is None).

        A warm-started attempt gets at most ``warm_max_iter`` iterations: a stale guess
        can stall ProxSuite's proximal iterations for hundreds of them (seen as
        ``max_iter`` on a QP that a fresh object solves in 20), so past that limit the
        QP is solved again from scratch with ``max_iter`` (when ``retry_cold``).

        Returns:
            The result; ``found`` is False when ProxSuite did not solve the QP or
            returned non-finite numbers. Never raises for a solver failure.
        """
        deadline = self.deadline()
        n, n_eq = qp.n, qp.n_eq
        n_rows = qp.n_in
        bounded = qp.lb is not None or qp.ub is not None
        z0 = y0 = w0 = w_box0 = None
        if is_warm(warm):
            z0, y0, w0, w_box0 = warm.z, warm.y, warm.w, warm.w_box
        warm = is_warm(warm)
        native_box = bounded and not warm
        bound_rows = bounded and warm
        rows_C, rows_l, rows_u = qp.C, qp.l, qp.u
        keep = None
        if (
            n_rows >= max(1, self.presolve_min_rows)
            and self.drop_redundant_rows
            and qp.lb is not None
            and qp.ub is not None
        ):
            keep = _needed_rows(qp)
            if keep is not None:
                rows_l, rows_u = rows_l[keep], rows_u[keep]
        m = 0 if rows_C is None else (rows_C.shape[0] if keep is None else keep.size)
        # Row slots: after a presolve, pad up to the current object's rows (zero rows,
        # no bounds) while that stays within 2m + 4, so that ProxSuite updates its
        # object instead of building a new one whenever the count of kept rows moves.
        slots = m
        layout = self._layout
        same_kind = layout is not None and layout[:2] == (n, n_eq) and layout[3:] == (native_box, bound_rows)
        if keep is not None and same_kind and m <= layout[2] <= 2 * m + 4:
            slots = layout[2]
        new_layout = (n, n_eq, slots, native_box, bound_rows)
        if layout != new_layout:
            self._buffers(n, slots, bound_rows)
        C, l, u = self._C, self._l, self._u
        if m:
            if keep is None:
                C[:m] = rows_C
            else:  # the kept rows, gathered straight into ProxSuite's buffer
                np.take(rows_C, keep, axis=0, out=C[:m])
            clip_into(rows_l, l[:m], _INFINITY)
            clip_into(rows_u, u[:m], _INFINITY)
        if slots > m:
            C[m:slots] = 0.0
            l[m:slots] = -_INFINITY
            u[m:slots] = _INFINITY
        lb, ub = self._lb, self._ub
        if bounded:
            if qp.lb is None:
                lb[:] = -_INFINITY
            else:
                clip_into(qp.lb, lb, _INFINITY)
            if qp.ub is None:
                ub[:] = _INFINITY
            else:
                clip_into(qp.ub, ub, _INFINITY)
            if bound_rows:
                l[slots:] = lb
                u[slots:] = ub
        n_in = C.shape[0]
        if not n_in:
            C = l = u = None
        box_args = (lb, ub) if native_box else ()
        try:
            solver = self._solver
            if layout != new_layout:
                solver = self._solver = self._setup(n, n_eq, n_in, native_box)
                self._layout = new_layout
                solver.init(qp.H, qp.g, qp.A, qp.b, C, l, u, *box_args)
            else:
                solver.update(qp.H, qp.g, qp.A, qp.b, C, l, u, *box_args, update_preconditioner=False)
            settings = solver.settings
            settings.max_iter_in = self.max_iter_in
            if warm:
                z_guess = self._z_guess
                z_guess[:] = 0.0
                if w0 is not None and m:
                    z_guess[:m] = w0 if keep is None else w0[keep]
                if w_box0 is not None and bound_rows:
                    z_guess[slots:] = w_box0
                settings.initial_guess = proxqp.InitialGuess.WARM_START
                settings.max_iter = min(self.warm_max_iter, self.max_iter) if self.retry_cold else self.max_iter
                solver.solve(
                    np.zeros(n) if z0 is None else z0, np.zeros(n_eq) if y0 is None else y0, z_guess
                )
            else:
                settings.initial_guess = proxqp.InitialGuess.EQUALITY_CONSTRAINED_INITIAL_GUESS
                settings.max_iter = self.max_iter
                solver.solve()
            results = solver.results
            info = results.info
            status = _status(info.status)
            iterations = int(info.iter)
            if status not in _FOUND and self.retry_cold and self.over_time(qp, deadline) is None:
                # Retry once from a new solver object, the cold initial guess and
                # ProxSuite's own mu_in (seen: 2 of 5000 reach-preset QPs stalled with
                # 1e-4 in a reused object and were solved this way); the next call
                # builds a fresh object with mu_in again.
                solver = self._solver = self._setup(n, n_eq, n_in, native_box, mu_in=_PROXSUITE_MU_IN)
                self._layout = None
                solver.init(qp.H, qp.g, qp.A, qp.b, C, l, u, *box_args)
                solver.solve()
                results = solver.results
                info = results.info
                status = _status(info.status)
                iterations += int(info.iter)
        except Exception as error:  # noqa: BLE001 - a solver error is a failed result
            self._layout = None
            return QPResult(qp, False, status=f"error: {error}")
        z = np.array(results.x)  # copies: ProxSuite reuses its buffers at the next solve
        dual = np.array(results.z)
        finite = all_finite(z, dual)
        if not finite:
            status = "non_finite"
        active = int(np.count_nonzero(dual)) if finite else n_in + n
        late = self.over_time(qp, deadline, iterations, active=active)
        if late is not None:
            return late
        if native_box:  # ProxSuite's z: the rows' multipliers, then the box's
            w_box = dual[n_in:]
            dual = dual[:n_in]
        else:
            w_box = dual[slots:] if bound_rows else None
        return QPResult(
            qp=qp,
            found=status in _FOUND and finite,
            z=z,
            y=np.array(results.y),
            w=dual[:m] if keep is None else _scatter(dual[:m], keep, n_rows),
            w_box=w_box if bounded else None,
            iterations=iterations,
            status=status,
            extras={"method": "proxsuite", "active": active, "pri_res": info.pri_res, "dua_res": info.dua_res},
        )


__all__ = ["PLAIN_BUILD", "ProxSuiteSolver", "load_proxqp"]
