r"""The horizon problem of eq. (10)–(14), condensed, and its QP linearisation.

Over N knots of step T, from the measured state :math:`x_0`,

.. math::

    \min_{u_0..u_{N-1}} \Phi = \sum_{\text{terms}} \sum_j r_j^TWr_j
    \quad\text{s.t.}\quad x_{j+1} = F(x_j, u_j) \ \text{(Euler, eq. 19, or RK4)},
    \quad l \le c(x_j, u_{j-1}) \le u .

**Dense condensed, not multiple shooting.** The states are eliminated: the decision
variables are the N·nu torques :math:`z = (u_0, ..., u_{N-1})` and every state is a
function of them, :math:`x_j(z)`. The QP is then dense but small (10 variables for the
paper's N = 5, 100 for N = 50) and has no equality rows, which suits ProxSuite's dense
backend; multiple shooting would give N·(nx + nu) = 40 (N = 5) to 400 (N = 50)
variables and N·nx dynamics equalities, with no sparse advantage at these sizes and a
larger Python assembly cost. Condensing costs :math:`O(N^2)` small products, done by
the recursion on the sensitivities :math:`S_j = \partial x_j/\partial z`:

.. math::

    S_1 = [B_0, 0, ..., 0], \qquad
    S_{j+1} = A_j S_j + [0, ..., B_j, ..., 0],

with :math:`A_j = \partial F/\partial x`, :math:`B_j = \partial F/\partial u` from
Pinocchio's analytic ABA derivatives (:meth:`brachio.Robot.euler_step_derivatives`).
The costs give their Gauss–Newton pairs and the constraints their rows in the step
:math:`\Delta` of z from these :math:`S_j` (``costs.py``, ``constraints.py``).

Rows that no decision can change (:math:`\partial c/\partial z = 0`, e.g. the angles
at knot 1, :math:`\theta_1 = \theta_0 + T\dot\theta_0` under Euler) are left free in
the QP and out of the violation measure: they are constants of the problem, and an
already-violated one would only make every QP infeasible.

This module builds QPs; it never calls a solver.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Optional

import numpy as np

from brachio.exceptions import ParamsError
from brachio.robot import Robot

from . import kernels
from .constraints import Constraint
from .costs import CostTerm
from .qp import QP

if TYPE_CHECKING:  # pragma: no cover
    from .stage_qp import StageQP

INTEGRATORS = ("euler", "rk4")
_EMPTY = np.zeros(0)
_NO_ROWS = np.zeros(0, dtype=bool)


def qp_kkt_residuals(
    qp: QP, violation: np.ndarray, w: np.ndarray | None, w_box: np.ndarray | None
) -> tuple[float, float, float]:
    r"""The NLP's KKT residuals ``(stationarity, primal, complementarity)`` at the linearisation point of ``qp``.

    ``qp.g`` and ``qp.C`` are the exact gradient and constraint Jacobian there, so
    stationarity is :math:`\|\nabla\Phi + C^Tw + w_b\|_\infty`; the primal residual is
    the largest of ``violation`` (the rows' violations) and the torque box's; the
    complementarity is :math:`\max_i |w_i|` times the slack of the bound its sign
    selects (infinite bounds count as 0). None for a multiplier counts as zeros.
    (:func:`controllers.kernels.kkt_residuals`: one compiled call, so that an iterate
    can be tested with the last multipliers and again with new ones.)
    """
    lb = _EMPTY if qp.lb is None or qp.ub is None else qp.lb
    ub = _EMPTY if qp.lb is None or qp.ub is None else qp.ub
    C = qp.C if qp.C is not None else np.zeros((0, qp.n))
    l = qp.l if qp.l is not None else _EMPTY
    u = qp.u if qp.u is not None else _EMPTY
    return kernels.kkt_residuals(
        qp.g, C, l, u, lb, ub, _EMPTY if w is None else w, _EMPTY if w_box is None or not lb.size else w_box, violation
    )


@dataclass
class HorizonData:
    """A rollout of the horizon and its derivatives (from ``rollout(..., derivatives=True)`` or :meth:`HorizonProblem.linearize`).

    Knot arrays cover j = 1..N (index j − 1) unless said otherwise.

    Attributes:
        x0: Initial state (θ, θ̇) [rad, rad/s], shape (nx,).
        us: Controls :math:`u_0..u_{N-1}` [N·m], shape (N, nu).
        xs: States :math:`x_0..x_N`, shape (N+1, nx).
        X: Hand positions (x, y) [m], shape (N, 2).
        Xdot: Hand velocities [m/s], shape (N, 2).
        J: Hand Jacobians ∂X/∂θ [m/rad], shape (N, 2, nq).
        dXdot_dq: ∂Ẋ/∂θ [m/(rad·s)], shape (N, 2, nq).
        A, B: Step Jacobians at knots 0..N−1, shapes (N, nx, nx), (N, nx, nu).
        sensitivity: :math:`S_j = \\partial x_j/\\partial z`, shape (N, nx, N·nu).
        free_rows: Rows of the QP's C that no decision can change (bool, (m,)).
        violation: Violations of the QP's rows at this point, in their order, 0 on
            the free rows (as :meth:`HorizonProblem.violation` gives them), (m,).
        linearized: True once the derivatives are filled.
    """

    x0: np.ndarray
    us: np.ndarray
    xs: np.ndarray
    X: np.ndarray
    Xdot: np.ndarray
    J: Optional[np.ndarray] = None
    dXdot_dq: Optional[np.ndarray] = None
    A: Optional[np.ndarray] = None
    B: Optional[np.ndarray] = None
    sensitivity: Optional[np.ndarray] = None
    free_rows: Optional[np.ndarray] = None
    violation: Optional[np.ndarray] = None
    linearized: bool = False

    @property
    def horizon(self) -> int:
        """N."""
        return self.us.shape[0]

    @property
    def nx(self) -> int:
        """State dimension."""
        return self.xs.shape[1]

    @property
    def nq(self) -> int:
        """Number of joint angles."""
        return self.xs.shape[1] // 2


@dataclass(frozen=True)
class _Packed:
    """The terms of a problem as the arrays of :mod:`controllers.kernels` (see there)."""

    kind: np.ndarray
    first: np.ndarray
    size: np.ndarray
    L: np.ndarray
    target: np.ndarray
    n_cost_rows: int
    cols: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    starts: np.ndarray
    n_rows: int


def _pack(horizon: int, nu: int, costs: list, rows: list) -> _Packed:
    """Pack compiled cost tuples ``(kind, terminal, L, target)`` and row tuples ``(cols, lower, upper)``."""
    T = len(costs)
    m = max([2, nu] + [c[2].shape[0] for c in costs])
    kind = np.array([c[0] for c in costs], dtype=np.int64)
    first = np.array([horizon - 1 if c[1] else 0 for c in costs], dtype=np.int64)
    size = np.array([c[2].shape[0] for c in costs], dtype=np.int64)
    L = np.zeros((T, m, m))
    target = np.zeros((T, 2))
    for t, (_, _, sqrt, goal) in enumerate(costs):
        L[t, : sqrt.shape[0], : sqrt.shape[1]] = sqrt
        if goal is not None:
            target[t] = goal
    widths = [r[0].size for r in rows]
    return _Packed(
        kind=kind,
        first=first,
        size=size,
        L=L,
        target=target,
        n_cost_rows=int(sum((horizon - f) * z for f, z in zip(first, size))),
        cols=np.concatenate([r[0] for r in rows]).astype(np.int64) if rows else np.zeros(0, dtype=np.int64),
        lower=np.concatenate([r[1] for r in rows]) if rows else np.zeros(0),
        upper=np.concatenate([r[2] for r in rows]) if rows else np.zeros(0),
        starts=np.concatenate([[0], np.cumsum(widths)]).astype(np.int64),
        n_rows=horizon * int(sum(widths)),
    )


@dataclass
class HorizonProblem:
    """Costs, constraints and prediction model of one horizon, all changeable in place.

    Attributes:
        robot: The prediction model (may differ from the plant).
        horizon: N, number of knots.
        dt: Prediction step T [s].
        costs: The cost terms (eq. 20, plus any terminal term).
        constraints: The constraints (eq. 8–9 and the speed limit).
        integrator: ``"euler"`` (eq. 19) or ``"rk4"``.
    """

    robot: Robot
    horizon: int
    dt: float
    costs: list[CostTerm] = field(default_factory=list)
    constraints: list[Constraint] = field(default_factory=list)
    integrator: str = "euler"

    def __post_init__(self) -> None:
        if not (isinstance(self.horizon, (int, np.integer)) and self.horizon >= 1):
            raise ParamsError("horizon", self.horizon, "must be an integer >= 1")
        if not (np.isfinite(self.dt) and self.dt > 0):
            raise ParamsError("dt", self.dt, "must be > 0 [s]")
        if self.integrator not in INTEGRATORS:
            raise ParamsError("integrator", self.integrator, f"must be one of {INTEGRATORS}")

    @property
    def nu(self) -> int:
        """Number of controls per knot."""
        return self.robot.nu

    def compiled(self) -> _Packed | None:
        """The terms packed for :mod:`controllers.kernels`, or None when a cost term has no compiled form.

        Constraints without a compiled form (:meth:`extra_constraints`, an obstacle's
        clearance say) do not turn the kernels off: their rows are appended to the
        compiled ones from their own methods. Terms are immutable, so the packing is
        redone only when the lists of terms or the horizon change (a few comparisons, as
        it runs at every rollout's cost and linearisation).
        """
        return self._packing()[0]

    def extra_constraints(self) -> list[Constraint]:
        """The non-box constraints without a compiled form, in their order: their rows
        follow the compiled constraints' rows in the QP (:meth:`rows_order`)."""
        return self._packing()[1]

    def rows_order(self) -> list[Constraint]:
        """The non-box constraints in the order of the QP's rows: those with a compiled
        form first, then the others, each in the order of :attr:`constraints`."""
        extras = self.extra_constraints()
        return [c for c in self.constraints if not c.box and c not in extras] + extras

    def _packing(self) -> tuple[_Packed | None, list[Constraint]]:
        key = (self.horizon, self.nu)
        cached = self.__dict__.get("_packed")
        if cached is not None and cached[0] == key and cached[1] == self.costs and cached[2] == self.constraints:
            return cached[3], cached[4]
        costs = [term.compiled() for term in self.costs]
        forms = [(c, c.compiled()) for c in self.constraints if not c.box]
        rows = [form for _, form in forms if form is not None]
        extras = [c for c, form in forms if form is None]
        packed = None
        if not any(c is None for c in costs):
            packed = _pack(self.horizon, self.nu, costs, rows)
        # Shallow copies of the lists: an appended or removed term shows as a difference.
        self.__dict__["_packed"] = (key, list(self.costs), list(self.constraints), packed, extras)
        return packed, extras

    def set_target(self, target) -> None:
        """Give every cost term that has a target (the hand's position) the new ``target`` [m].

        The terms are replaced, not changed: the problem owns the change.
        """
        self.costs = [term.replaced(target=target) if hasattr(term, "_set_target") else term for term in self.costs]

    def replace_term(self, old: CostTerm | Constraint, new: CostTerm | Constraint) -> None:
        """Put ``new`` in the place of ``old`` among the costs or the constraints.

        Raises:
            ParamsError: ``old`` is not a term of this problem.
        """
        for terms in (self.costs, self.constraints):
            for i, term in enumerate(terms):
                if term is old:
                    terms[i] = new
                    return
        raise ParamsError("term", repr(old), "is not a term of this problem")

    # Values -------------------------------------------------------------------------

    def rollout(self, x0: np.ndarray, us: np.ndarray, derivatives: bool = False) -> HorizonData:
        """Integrate the prediction model from ``x0`` under ``us`` (K, nu): the horizon's N knots, or any K.

        With ``derivatives``, also fill the step and hand Jacobians (``A``, ``B``,
        ``J``, ``dXdot_dq``) on the way, so that :meth:`linearize` need not integrate
        again: the NMPC's line search asks for them at its first, usually accepted, trial.
        Costs, violations and QPs are those of N knots.
        """
        robot, dt = self.robot, self.dt
        us = np.asarray(us, dtype=float).reshape(-1, robot.nu)
        x0 = np.asarray(x0, dtype=float)
        if derivatives:
            data = HorizonData(x0=x0.copy(), us=us, xs=None, X=None, Xdot=None)  # type: ignore[arg-type]
            self._derivatives(data)
            return data
        rollout = robot.euler_rollout if self.integrator == "euler" else robot.rk4_rollout
        xs, X, Xdot = rollout(x0, us, dt)
        return HorizonData(x0=xs[0].copy(), us=us, xs=xs, X=X, Xdot=Xdot)

    def _derivatives(self, data: HorizonData) -> None:
        """Fill the rollout of ``data`` and its step and hand Jacobians, from ``data.x0`` and ``data.us``."""
        robot = self.robot
        rollout = robot.euler_rollout_derivatives if self.integrator == "euler" else robot.rk4_rollout_derivatives
        data.xs, data.A, data.B, data.X, data.Xdot, data.J, data.dXdot_dq = rollout(data.x0, data.us, self.dt)

    def embed(self, data: HorizonData, x0: np.ndarray) -> HorizonData:
        r"""The rollout ``data`` (with derivatives) moved to the initial state ``x0``, to first order.

        With :math:`\delta = x_0 - ` ``data.x0`` and :math:`\Phi_j = A_{j-1}\cdots A_0`,
        the states become :math:`x_j + \Phi_j\delta` and the hand's position and
        velocity move with their Jacobians (:func:`controllers.kernels.embed_initial_state`);
        the controls and every derivative are shared with ``data``. A QP built at the
        result (:meth:`linearize`) is the QP at ``data`` with the initial state as a
        parameter: the *initial value embedding* of the real-time iteration (Diehl,
        Bock and Schlöder, 2005), which lets the NMPC linearise at a plan prepared before
        the state is measured. Its values are exact when ``x0`` is ``data.x0``.
        """
        if data.A is None or data.J is None:
            self._derivatives(data)
        xs, X, Xdot = data.xs.copy(), data.X.copy(), data.Xdot.copy()
        x0 = np.asarray(x0, dtype=float)
        kernels.embed_initial_state(data.A, data.J, data.dXdot_dq, x0 - data.x0, xs, X, Xdot)
        return HorizonData(
            x0=xs[0].copy(), us=data.us, xs=xs, X=X, Xdot=Xdot, J=data.J, dXdot_dq=data.dXdot_dq, A=data.A, B=data.B
        )

    def cost(self, data: HorizonData) -> float:
        r""":math:`\Phi` of eq. (20) (plus terminal terms) [cost]."""
        packed = self.compiled()
        if packed is not None:
            e = np.empty(packed.n_cost_rows)
            return kernels.cost_residuals(
                packed.kind, packed.first, packed.size, packed.L, packed.target, data.X, data.Xdot, data.us, e
            )
        total = 0.0
        for term in self.costs:
            total += term.value(data)
        return total

    def violation(self, data: HorizonData, free_rows: np.ndarray | None = None) -> np.ndarray:
        """Violations of the non-box rows, in the QP's row order, shape (m,).

        Rows flagged in ``free_rows`` (from a linearisation) count as zero.
        """
        packed, extras = self._packing()
        if packed is not None:
            v = np.empty(packed.n_rows)
            free = free_rows if free_rows is not None else _NO_ROWS
            kernels.constraint_violation(packed.cols, packed.lower, packed.upper, packed.starts, data.xs, free[: packed.n_rows], v)
            if not extras:
                return v
            return np.concatenate([v, self._extra_violation(data, extras, free_rows, packed.n_rows)])
        parts = [c.violation(data).reshape(-1) for c in self.rows_order()]
        v = np.concatenate(parts) if len(parts) > 1 else (parts[0] if parts else np.zeros(0))
        if free_rows is not None and free_rows.shape == v.shape:
            v[free_rows] = 0.0
        return v

    def cost_and_violation(self, data: HorizonData, free_rows: np.ndarray | None = None) -> tuple[float, float]:
        r"""``(Φ, Σ violations)``: :meth:`cost` and the sum of :meth:`violation`, in one compiled call.

        The two numbers of the ℓ1 merit function :math:`\Phi + \mu\|[c]\|_1` at a
        line-search trial (:func:`controllers.kernels.cost_and_violation`).
        """
        packed, extras = self._packing()
        if packed is None:
            return self.cost(data), kernels.total_and_largest(self.violation(data, free_rows))[0]
        if extras:
            cost, total = self.cost_and_violation_compiled(packed, data, free_rows)
            extra = self._extra_violation(data, extras, free_rows, packed.n_rows)
            return cost, total + kernels.total_and_largest(extra)[0]
        return self.cost_and_violation_compiled(packed, data, free_rows)

    def cost_and_violation_compiled(self, packed: _Packed, data: HorizonData, free_rows: np.ndarray | None):
        """:meth:`cost_and_violation` of the compiled terms alone."""
        free = free_rows[: packed.n_rows] if free_rows is not None else _NO_ROWS
        return kernels.cost_and_violation(
            packed.kind, packed.first, packed.size, packed.L, packed.target,
            packed.cols, packed.lower, packed.upper, packed.starts,
            data.X, data.Xdot, data.us, data.xs, free,
        )  # fmt: skip

    def kkt_residuals(
        self, data: HorizonData, w: np.ndarray | None, w_box: np.ndarray | None
    ) -> tuple[float, float, float]:
        r"""The NLP's KKT residuals at ``data`` (with derivatives) and multipliers ``w``, ``w_box``.

        ``(stationarity, primal, complementarity)`` as :func:`controllers.nmpc.kkt_at`
        gives them for :meth:`linearize`'s QP and :meth:`violation` at the same point,
        bit for bit, in one compiled call (:func:`controllers.kernels.rollout_kkt`)
        that does not keep the QP (when a term has no compiled form, by
        :meth:`linearize`).
        """
        packed, extras = self._packing()
        if packed is None or extras:  # the QP with rows of the terms' own methods
            qp = self.linearize(data)
            return qp_kkt_residuals(qp, self.violation(data, data.free_rows), w, w_box)
        if data.A is None or data.J is None:
            self._derivatives(data)
        lo, hi = self.control_bounds()
        w = _EMPTY if w is None else w
        w_box = _EMPTY if w_box is None else w_box
        return kernels.rollout_kkt(
            packed.kind, packed.first, packed.size, packed.L, packed.target,
            packed.cols, packed.lower, packed.upper, packed.starts,
            data.A, data.B, data.X, data.Xdot, data.J, data.dXdot_dq, data.us, data.xs, lo, hi, w, w_box,
        )  # fmt: skip

    # Linearisation ------------------------------------------------------------------

    def linearize(self, data: HorizonData) -> QP:
        r"""The QP in the step :math:`\Delta` of the controls at the rollout ``data``.

        Fills ``data``'s derivatives (recomputing the rollout on the way, which the
        step derivatives give for free, unless :meth:`rollout` already filled them)
        and returns

        .. math::

            \min_\Delta \tfrac12\Delta^TH\Delta + g^T\Delta \ \ \text{s.t.}\ \
            l - c \le C\Delta \le u - c, \ \ u_{min} - z \le \Delta \le u_{max} - z,

        where :math:`g = \nabla\Phi(z)` exactly and :math:`H` is Gauss–Newton: the
        scaled residual rows :math:`(E, e)` of every cost term give :math:`H = 2E^TE`,
        :math:`g = 2E^Te`. With every term compiled, H and g come from the per-knot
        Gauss–Newton terms by backward condensing
        (:func:`controllers.kernels.condensed_objective`), without forming E, and
        the whole QP in one compiled call (:func:`controllers.kernels.linearization`);
        otherwise E is stacked from the terms' own rows. Also fills ``data.sensitivity``,
        ``data.free_rows`` and ``data.violation`` (the rows' violations there).
        """
        N, nu = self.horizon, self.nu
        if data.A is None or data.J is None:
            self._derivatives(data)
        A, B = data.A, data.B
        nx = A.shape[1]
        n = N * nu
        # Sensitivities S_j = ∂x_j/∂z, by the recursion of the module docstring; the
        # invariant: S[k] holds ∂x_{k+1}/∂(u_0..u_k), zero in the later columns. S is
        # block lower triangular: only its first (k+1)·nu columns are ever computed.
        S = np.empty((N, nx, n))
        data.sensitivity = S
        data.linearized = True
        lo, hi = self.control_bounds()
        lb, ub = np.empty(n), np.empty(n)  # the box at the iterate, never infeasible (kernels.step_bounds)
        packed = self.compiled()
        if packed is not None:
            # Every term compiled: H and g by backward condensing, the constraint rows,
            # the box and the rows' violations in one call.
            m = packed.n_rows
            H, g = np.empty((n, n)), np.empty(n)
            C, l, u = np.empty((m, n)), np.empty(m), np.empty(m)
            data.free_rows, data.violation = np.empty(m, dtype=np.bool_), np.empty(m)
            kernels.linearization(
                packed.kind, packed.first, packed.size, packed.L, packed.target,
                packed.cols, packed.lower, packed.upper, packed.starts,
                A, B, data.X, data.Xdot, data.J, data.dXdot_dq, data.us, data.xs, lo, hi,
                S, H, g, C, l, u, data.free_rows, lb, ub, data.violation,
            )  # fmt: skip
            extras = self.extra_constraints()
            if extras:  # the rows of constraints without a compiled form, from their own methods
                C_e, l_e, u_e, free_e = self._rows_of(extras, data)
                violation_e = self._extra_violation(data, extras, None, 0)
                violation_e[free_e] = 0.0
                C, l, u = np.concatenate([C, C_e]), np.concatenate([l, l_e]), np.concatenate([u, u_e])
                data.free_rows = np.concatenate([data.free_rows, free_e])
                data.violation = np.concatenate([data.violation, violation_e])
            return QP._of_shapes_known(H, g, C, l, u, lb, ub)
        kernels.sensitivities(A, B, S)
        E, e = self._cost_rows(data)
        C, l, u, data.free_rows = self._constraint_rows(data)
        data.violation = self.violation(data, data.free_rows)
        H = E.T @ E
        H *= 2.0
        g = 2.0 * (e @ E)
        kernels.step_bounds(lo, hi, data.us, lb, ub)
        return QP(H=H, g=g, C=C, l=l, u=u, lb=lb, ub=ub)  # rows of the terms' own methods: their shapes are checked

    def linearize_stages(self, data: HorizonData) -> "StageQP":
        r"""The same QP as :meth:`linearize` in multiple-shooting form, states kept: a :class:`~controllers.stage_qp.StageQP`.

        Built in O(N) from the same per-knot blocks, before condensing
        (:func:`controllers.multiple_shooting.stage_qp`); fills ``data.free_rows``
        and ``data.violation`` too.
        """
        from .multiple_shooting import stage_qp

        return stage_qp(self, data)

    def _cost_rows(self, data: HorizonData) -> tuple[np.ndarray, np.ndarray]:
        """Stacked Gauss–Newton rows (E, e) of the terms, each by its own NumPy method."""
        n = data.us.size
        rows, residuals = [], []
        for term in self.costs:
            E_term, e_term = term.gauss_newton(data)
            rows.append(E_term)
            residuals.append(e_term)
        if not rows:
            return np.zeros((0, n)), np.zeros(0)
        return np.concatenate(rows), np.concatenate(residuals)

    def _constraint_rows(self, data: HorizonData):
        """Stacked QP rows (C, l, u) of the non-box constraints and their free rows, by NumPy."""
        return self._rows_of(self.rows_order(), data)

    @staticmethod
    def _rows_of(constraints: list[Constraint], data: HorizonData):
        """QP rows (C, l, u) of ``constraints`` by their own methods, and which are free (bounds removed)."""
        blocks, lows, ups = [], [], []
        for constraint in constraints:
            C_c, l_c, u_c = constraint.qp_inequalities(data)
            blocks.append(C_c)
            lows.append(l_c)
            ups.append(u_c)
        if not blocks:
            n = data.us.size
            return np.zeros((0, n)), np.zeros(0), np.zeros(0), np.zeros(0, dtype=bool)
        C, l, u = np.concatenate(blocks), np.concatenate(lows), np.concatenate(ups)
        free = np.abs(C).max(axis=1) <= kernels.FREE_ROW
        l[free] = -np.inf
        u[free] = np.inf
        return C, l, u, free

    @staticmethod
    def _extra_violation(data: HorizonData, extras: list[Constraint], free_rows: np.ndarray | None, start: int) -> np.ndarray:
        """Violations of the rows of ``extras``; those flagged free in ``free_rows[start:]`` count as zero."""
        v = np.concatenate([c.violation(data).reshape(-1) for c in extras])
        if free_rows is not None and free_rows.shape[0] == start + v.shape[0]:
            v[free_rows[start:]] = 0.0
        return v

    def control_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounds (lower, upper) on each knot's controls from the box constraints, (nu,) each.

        Kept while the list of constraints holds (their bounds are read-only), as it is
        asked for at every linearisation.
        """
        cached = self.__dict__.get("_control_bounds")
        if cached is not None and cached[0] == self.nu and cached[1] == self.constraints:
            return cached[2]
        bounds = self._control_bounds()
        self.__dict__["_control_bounds"] = (self.nu, list(self.constraints), bounds)
        return bounds

    def _control_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lo = hi = None
        for constraint in self.constraints:
            if constraint.box:
                lo = constraint.lower if lo is None else np.maximum(lo, constraint.lower)
                hi = constraint.upper if hi is None else np.minimum(hi, constraint.upper)
        if lo is None:
            return np.full(self.nu, -np.inf), np.full(self.nu, np.inf)
        return lo, hi

    def shift_duals(self, w: np.ndarray, shift: int) -> np.ndarray:
        """Multipliers of the rows of C for a plan shifted by ``shift`` knots (zeros appended)."""
        out = np.zeros_like(w)
        start = 0
        N = self.horizon
        for constraint in self.rows_order():
            size = N * constraint.lower.size
            block = w[start : start + size].reshape(N, -1)
            if 0 <= shift < N:
                out[start : start + size].reshape(N, -1)[: N - shift] = block[shift:]
            start += size
        return out


__all__ = ["HorizonData", "HorizonProblem", "INTEGRATORS", "qp_kkt_residuals"]
