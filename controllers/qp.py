r"""Quadratic programs as plain data, their results, and the ProxSuite adapter.

A :class:`QP` is

.. math::

    \min_z \tfrac12 z^T H z + g^T z \quad \text{s.t.} \quad
    A z = b, \quad l \le C z \le u, \quad l_b \le z \le u_b,

every constraint block optional. A :class:`QPResult` holds a solution and the
multipliers of each block, with the sign convention of ProxSuite: the Lagrangian is
:math:`\tfrac12 z^THz + g^Tz + y^T(Az - b) + w^TCz + w_b^Tz`, so a multiplier is
positive on an active upper bound and negative on an active lower bound.

:class:`ProxQPSolver` keeps one ``proxsuite.proxqp.dense.QP`` object across calls, so
that its allocations, and the warm starts, carry over from one solve to the next.
This module knows nothing of robots or horizons.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Optional

import numpy as np
from proxsuite import proxqp

from brachio.exceptions import ParamsError

from .active_set import SOLVED, dual_active_set
from .kernels import all_finite, clip_into, row_ranges_reach_bounds

# ProxSuite takes finite numbers; an absent bound is sent as this one.
_INFINITY = 1e20
_EMPTY = np.zeros(0)


@dataclass
class QP:
    """A convex QP in the form of the module docstring.

    Attributes:
        H: Hessian, symmetric positive semidefinite, shape (n, n).
        g: Linear term, shape (n,).
        C: Inequality matrix, shape (m, n), or None.
        l, u: Inequality bounds, shape (m,); ±inf where absent.
        lb, ub: Bounds on z, shape (n,), or None; ±inf where absent.
        A, b: Equality constraints, shapes (p, n) and (p,), or None.
    """

    H: np.ndarray
    g: np.ndarray
    C: Optional[np.ndarray] = None
    l: Optional[np.ndarray] = None
    u: Optional[np.ndarray] = None
    lb: Optional[np.ndarray] = None
    ub: Optional[np.ndarray] = None
    A: Optional[np.ndarray] = None
    b: Optional[np.ndarray] = None

    def __post_init__(self) -> None:
        n = self.g.shape[0]
        if self.H.shape != (n, n):
            raise ParamsError("QP.H", self.H.shape, f"must be ({n}, {n}) to match g")
        for name, matrix, lo, hi in (("C", self.C, self.l, self.u), ("A", self.A, self.b, self.b)):
            if matrix is None:
                continue
            if matrix.ndim != 2 or matrix.shape[1] != n:
                raise ParamsError(f"QP.{name}", matrix.shape, f"must have {n} columns")
            for vector in (lo, hi):
                if vector is None or vector.shape != (matrix.shape[0],):
                    raise ParamsError(f"QP.{name}", matrix.shape, "needs bounds with one entry per row")
        for name in ("lb", "ub"):
            vector = getattr(self, name)
            if vector is not None and vector.shape != (n,):
                raise ParamsError(f"QP.{name}", vector.shape, f"must have shape ({n},)")

    @classmethod
    def _of_shapes_known(cls, H, g, C, l, u, lb, ub) -> "QP":
        """A QP whose shapes its builder guarantees (:meth:`HorizonProblem.linearize`), without the checks (1 µs)."""
        qp = object.__new__(cls)
        qp.__dict__.update(H=H, g=g, C=C, l=l, u=u, lb=lb, ub=ub, A=None, b=None)
        return qp

    @property
    def n(self) -> int:
        """Number of variables."""
        return self.g.shape[0]

    @property
    def n_in(self) -> int:
        """Number of inequality rows of C."""
        return 0 if self.C is None else self.C.shape[0]

    @property
    def n_eq(self) -> int:
        """Number of equality rows."""
        return 0 if self.A is None else self.A.shape[0]

    def objective(self, z: np.ndarray) -> float:
        r""":math:`\tfrac12 z^THz + g^Tz`."""
        return float(0.5 * z @ self.H @ z + self.g @ z)

    def save(self, path) -> None:
        """Write the QP to a ``.npz`` file (atomically, :func:`brachio.io.save_npz`), to replay a failing solve."""
        from brachio.io import save_npz

        save_npz(path, {k: v for k, v in self.__dict__.items() if v is not None})

    @classmethod
    def load(cls, path) -> "QP":
        """Read a QP written by :meth:`save` (a damaged file is a :class:`~brachio.exceptions.FileFormatError`)."""
        from brachio.io import load_npz

        return cls(**load_npz(path)[0])


@dataclass
class QPResult:
    """A QP's solution and multipliers, as qpsolvers' ``Solution``.

    Attributes:
        qp: The problem solved.
        found: True when the solver reports a solution (solved, or the closest
            primal-feasible solution of an infeasible QP, see ``status``).
        z: Primal solution, shape (n,), or None.
        y: Equality multipliers, shape (p,).
        w: Inequality multipliers of the rows of C, shape (m,).
        w_box: Multipliers of the bounds on z, shape (n,).
        iterations: Solver iterations.
        status: The solver's status, e.g. ``"solved"``, ``"closest_feasible"``,
            ``"max_iter"``, ``"primal_infeasible"``, ``"not_run"``.
        extras: Solver-specific figures (run time [s], residuals, ...).
    """

    qp: QP
    found: bool
    z: Optional[np.ndarray] = None
    y: Optional[np.ndarray] = None
    w: Optional[np.ndarray] = None
    w_box: Optional[np.ndarray] = None
    iterations: int = 0
    status: str = "not_run"
    extras: dict[str, Any] = field(default_factory=dict)

    def primal_residual(self) -> float:
        r"""Largest constraint violation, :math:`\max(|Az-b|, [Cz-u]_+, [l-Cz]_+, ...)`.

        Returns ``inf`` when there is no solution.
        """
        if not self.found or self.z is None or not np.all(np.isfinite(self.z)):
            return math.inf
        qp, z = self.qp, self.z
        residual = 0.0
        if qp.A is not None and qp.n_eq:
            residual = max(residual, float(np.max(np.abs(qp.A @ z - qp.b))))
        if qp.C is not None and qp.n_in:
            cz = qp.C @ z
            residual = max(residual, float(np.max(np.maximum(cz - qp.u, qp.l - cz))))
        if qp.lb is not None:
            residual = max(residual, float(np.max(qp.lb - z)))
        if qp.ub is not None:
            residual = max(residual, float(np.max(z - qp.ub)))
        return max(residual, 0.0)

    def dual_residual(self) -> float:
        r"""Stationarity :math:`\|Hz + g + A^Ty + C^Tw + w_b\|_\infty`; ``inf`` without a solution."""
        if not self.found or self.z is None or not np.all(np.isfinite(self.z)):
            return math.inf
        qp = self.qp
        r = qp.H @ self.z + qp.g
        if qp.A is not None and qp.n_eq and self.y is not None:
            r = r + qp.A.T @ self.y
        if qp.C is not None and qp.n_in and self.w is not None:
            r = r + qp.C.T @ self.w
        if self.w_box is not None:
            r = r + self.w_box
        return float(np.max(np.abs(r))) if r.size else 0.0

    def is_optimal(self, eps_abs: float) -> bool:
        """True when both residuals are below ``eps_abs``."""
        return self.primal_residual() <= eps_abs and self.dual_residual() <= eps_abs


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


class ProxQPSolver:
    r"""Dense ProxQP, one solver object reused from call to call.

    Two ways to pass the bounds ``lb ≤ z ≤ ub``, chosen per call:

    - **cold** (no guess given): as ProxSuite's own box constraints, from its
      equality-constrained initial guess (the unconstrained minimiser). Measured on the
      paper's closed-loop QPs, most are solved in 1 iteration this way, against 5–8
      from a zero warm start;
    - **warm** (a primal or dual guess given): as extra rows of C, because with box
      constraints ProxSuite refuses a full dual guess and can crash on a partial one
      (``DESIGN.md``). A warm attempt gets at most ``warm_max_iter`` iterations before a
      cold retry.

    The ProxSuite object is rebuilt only when the problem's dimensions or the way of
    passing the bounds change.

    Args:
        eps_abs: Absolute tolerance of the primal and dual residuals (and of the
            duality gap, which ProxSuite checks too).
        max_iter: Iteration limit.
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
        active_set_max: Most active constraints the dual active-set method handles
            before it leaves the QP to ProxSuite (below).
        active_set_first: Try the dual active-set method first (below); False sends
            every QP to ProxSuite.

    **Active set first.** A cold QP without equality rows is first solved by a dual
    active-set method (Goldfarb–Idnani, :func:`controllers.active_set.dual_active_set`):
    from the unconstrained minimiser :math:`Hz = -g` (Cholesky), each step adds the most
    violated constraint and drops any whose multiplier would turn negative, until z is
    feasible; the result is then the QP's exact solution (its stationarity,
    violations and complementarity are checked against ``eps_abs``), with ``extras["method"]``
    ``"unconstrained"`` (no active constraint, 0 iterations) or ``"active_set"``
    (``iterations`` its steps). It gives up, and the QP goes to ProxSuite, when H is
    not positive definite, when more than ``active_set_max`` constraints would be
    active, or when a step has no bound (an infeasible QP, which ProxSuite's
    infeasibility solving handles). It is tried while the last QP that went to
    ProxSuite had at most ``active_set_max`` active constraints. Measured on the NMPC's
    closed loops: 91–100 % of the paper's QPs have none active; at N = 50, 96 % have one
    to three (of some 220 rows and bounds), and the method solves each of those in a
    few steps, in 0.1–0.3 ms against ProxSuite's 0.7–0.9 ms, with violations of
    1e-17 where ProxSuite's reach 1e-9.

    Attributes:
        retry_cold: After a failed warm-started solve, retry once from scratch.
        active_set_first: As the argument (changeable between solves).
    """

    def __init__(
        self,
        eps_abs: float = 1e-9,
        max_iter: int = 1000,
        infeasibility_solving: bool = True,
        warm_max_iter: int = 40,
        mu_in: float = 1e-4,
        drop_redundant_rows: bool = True,
        presolve_min_rows: int = 100,
        active_set_max: int = 10,
        active_set_first: bool = True,
    ) -> None:
        if not (eps_abs > 0):
            raise ParamsError("eps_abs", eps_abs, "must be > 0")
        if not (int(warm_max_iter) >= 1):
            raise ParamsError("warm_max_iter", warm_max_iter, "must be >= 1")
        if not (isinstance(active_set_max, (int, np.integer)) and active_set_max >= 0):
            raise ParamsError("active_set_max", active_set_max, "must be an integer >= 0")
        if not (mu_in > 0 and math.isfinite(mu_in)):
            raise ParamsError("mu_in", mu_in, "must be > 0")
        self.eps_abs = float(eps_abs)
        self.max_iter = int(max_iter)
        self.max_iter_in = 1500  # ProxSuite's inner iterations per outer one (its default)
        self.warm_max_iter = int(warm_max_iter)
        self.mu_in = float(mu_in)
        self.infeasibility_solving = bool(infeasibility_solving)
        self.retry_cold = True
        self.drop_redundant_rows = bool(drop_redundant_rows)
        self.presolve_min_rows = int(presolve_min_rows)
        self.active_set_first = bool(active_set_first)
        self.active_set_max = int(active_set_max)
        self._last_active = 0  # active constraints of the last QP ProxSuite solved
        self._work = np.empty((0, 0))  # Cholesky factor of the active-set try
        self._solver: Any = None
        self._layout: tuple | None = None

    def reset(self) -> None:
        """Forget what past solves predict of the next QP (the active-set method's go-ahead); keeps ProxSuite's object."""
        self._last_active = 0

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

    def solve(
        self,
        qp: QP,
        z0: np.ndarray | None = None,
        y0: np.ndarray | None = None,
        w0: np.ndarray | None = None,
        w_box0: np.ndarray | None = None,
    ) -> QPResult:
        """Solve ``qp`` cold, or warm-started from the given primal and dual guesses (zeros where None).

        A warm-started attempt gets at most ``warm_max_iter`` iterations: a stale guess
        can stall ProxSuite's proximal iterations for hundreds of them (seen as
        ``max_iter`` on a QP that a fresh object solves in 20), so past that limit the
        QP is solved again from scratch with ``max_iter`` (when ``retry_cold``).

        Returns:
            The result; ``found`` is False when ProxSuite did not solve the QP or
            returned non-finite numbers. Never raises for a solver failure.
        """
        n, n_eq = qp.n, qp.n_eq
        n_rows = qp.n_in
        bounded = qp.lb is not None or qp.ub is not None
        warm = z0 is not None or y0 is not None or w0 is not None or w_box0 is not None
        if self.active_set_first and self._last_active <= self.active_set_max and not warm and not n_eq:
            result = self._active_set(qp)
            if result is not None:
                return result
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
            if status not in _FOUND and self.retry_cold:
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
        self._last_active = int(np.count_nonzero(dual)) if finite else n_in + n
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
            extras={"method": "proxsuite", "pri_res": info.pri_res, "dua_res": info.dua_res},
        )

    def _active_set(self, qp: QP) -> QPResult | None:
        """The QP's result by the dual active-set method, or None when it gives up (see the class)."""
        n, m = qp.n, qp.n_in
        if self._work.shape != (n, n):
            self._work = np.empty((n, n))
        z, w = np.empty(n), np.empty(m)
        C = qp.C if qp.C is not None else np.zeros((0, n))
        l = qp.l if qp.C is not None else _EMPTY
        u = qp.u if qp.C is not None else _EMPTY
        box = qp.lb is not None or qp.ub is not None
        lb = _EMPTY if not box else (np.full(n, -np.inf) if qp.lb is None else qp.lb)
        ub = _EMPTY if not box else (np.full(n, np.inf) if qp.ub is None else qp.ub)
        w_box = np.empty(n if box else 0)
        status, steps, active = dual_active_set(
            qp.H, qp.g, C, l, u, lb, ub, self.active_set_max, self.eps_abs, self._work, z, w, w_box
        )
        if status != SOLVED:
            return None
        return QPResult(
            qp=qp,
            found=True,
            z=z,
            y=np.zeros(qp.n_eq),
            w=w,
            w_box=w_box if box else None,
            iterations=steps,
            status="solved",
            extras={"method": "active_set" if active else "unconstrained", "active": active},
        )
