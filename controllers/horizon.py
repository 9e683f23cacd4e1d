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
Every term (``costs.py``, ``constraints.py``, or any other :class:`~controllers.terms.Term`)
gives its residual and Jacobians per knot once; the compiled condensing
(:mod:`controllers.condensing`) makes the costs' Gauss–Newton pair and the constraints'
rows in the step :math:`\Delta` of z from them and these :math:`S_j`.

Rows that no decision can change (:math:`\partial c/\partial z = 0`, e.g. the angles
at knot 1, :math:`\theta_1 = \theta_0 + T\dot\theta_0` under Euler) are left free in
the QP and out of the violation measure: they are constants of the problem, and an
already-violated one would only make every QP infeasible.

This module builds QPs; it never calls a solver.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np

from brachio import compile_ahead
from brachio.exceptions import ParamsError
from brachio.robot import Robot

from . import condensing, kernels
from .constraints import Constraint
from .costs import CostTerm
from .knots import HorizonData
from .qp import QP
from .terms import Layout, evaluate

if TYPE_CHECKING:  # pragma: no cover
    from .stage_qp import StageQP

INTEGRATORS = ("euler", "rk4")
_EMPTY = np.zeros(0)
_EMPTY_2 = np.zeros((0, 0))
_EMPTY_3 = np.zeros((0, 0, 0))
_NO_ROWS = np.zeros(0, dtype=bool)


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

    def layout(self) -> Layout:
        """Where each term's rows lie in the horizon's blocks (:class:`~controllers.terms.Layout`).

        Terms are immutable, so it is rebuilt only when the lists of terms, the horizon
        or the robot change (a few comparisons, as it is asked for at every evaluation).
        """
        cached = self.__dict__.get("_layout")
        robot = self.robot
        if cached is not None and cached[0] is robot and cached[1] == self.horizon and cached[2] == self.costs and cached[3] == self.constraints:
            return cached[4]
        layout = Layout.of(self.costs, self.rows_order(), self.horizon, robot.nq + robot.nv, self.nu)
        # Shallow copies of the lists: an appended or removed term shows as a difference.
        self.__dict__["_layout"] = (robot, self.horizon, list(self.costs), list(self.constraints), layout)
        return layout

    def rows_order(self) -> list[Constraint]:
        """The non-box constraints in the order of the QP's rows (that of :attr:`constraints`)."""
        return [c for c in self.constraints if not c.box]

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
        # HorizonData's fields by position: 1.3 µs, against 2.1 µs by keyword (a rollout's fixed cost).
        if derivatives:
            xs, A, B, X, Xdot, J, D = self._rolled(x0, us)
            return HorizonData(x0.copy(), us, xs, X, Xdot, J, D, A, B)
        rollout = robot.euler_rollout if self.integrator == "euler" else robot.rk4_rollout
        xs, X, Xdot = rollout(x0, us, dt)
        return HorizonData(xs[0].copy(), us, xs, X, Xdot)

    def _rolled(self, x0: np.ndarray, us: np.ndarray) -> tuple[np.ndarray, ...]:
        """The rollout from ``x0`` under ``us`` with its step and hand Jacobians: ``(xs, A, B, X, Xdot, J, dXdot_dq)``."""
        robot = self.robot
        rollout = robot.euler_rollout_derivatives if self.integrator == "euler" else robot.rk4_rollout_derivatives
        return rollout(x0, us, self.dt)

    def _derivatives(self, data: HorizonData) -> None:
        """Fill the rollout of ``data`` and its step and hand Jacobians, from ``data.x0`` and ``data.us``."""
        data.xs, data.A, data.B, data.X, data.Xdot, data.J, data.dXdot_dq = self._rolled(data.x0, data.us)
        data.blocks = None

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
        if not data.derivatives:
            self._derivatives(data)
        xs, X, Xdot = data.xs.copy(), data.X.copy(), data.Xdot.copy()
        x0 = np.asarray(x0, dtype=float)
        kernels.embed_initial_state(data.A, data.J, data.dXdot_dq, x0 - data.x0, xs, X, Xdot)
        return HorizonData(
            x0=xs[0].copy(), us=data.us, xs=xs, X=X, Xdot=Xdot, J=data.J, dXdot_dq=data.dXdot_dq, A=data.A, B=data.B
        )

    def cost(self, data: HorizonData) -> float:
        r""":math:`\Phi` of eq. (20) (plus terminal terms) [cost]."""
        layout = self.layout()
        # A point with derivatives is about to be linearised: evaluate every term there, once.
        Y = evaluate(layout, data, costs_only=not data.derivatives)
        return condensing.cost_value(layout.index, layout.n_costs, layout.L, Y)

    def violation(self, data: HorizonData, free_rows: np.ndarray | None = None) -> np.ndarray:
        """Violations of the non-box rows, in the QP's row order, shape (m,).

        Rows flagged in ``free_rows`` (from a linearisation) count as zero.
        """
        layout = self.layout()
        out = np.empty(layout.n_rows)
        free = free_rows if free_rows is not None else _NO_ROWS
        condensing.violation(layout.n_costs, layout.index, layout.lower, layout.upper, evaluate(layout, data), free, out)
        return out

    def cost_and_violation(self, data: HorizonData, free_rows: np.ndarray | None = None) -> tuple[float, float]:
        r"""``(Φ, Σ violations)``: :meth:`cost` and the sum of :meth:`violation`, in one compiled call.

        The two numbers of the ℓ1 merit function :math:`\Phi + \mu\|[c]\|_1` at a
        line-search trial (:func:`controllers.condensing.cost_and_violation`).
        """
        layout = self.layout()
        free = free_rows if free_rows is not None else _NO_ROWS
        return condensing.cost_and_violation(
            layout.index, layout.n_costs, layout.L, layout.lower, layout.upper, evaluate(layout, data), free, True
        )

    def kkt_residuals(
        self, data: HorizonData, w: np.ndarray | None, w_box: np.ndarray | None
    ) -> tuple[float, float, float]:
        r"""The NLP's KKT residuals at ``data`` (with derivatives) and multipliers ``w``, ``w_box``.

        ``(stationarity, primal, complementarity)``, bit for bit those of
        :func:`controllers.kkt.qp_kkt` on :meth:`linearize`'s QP at Δ = 0, in one
        compiled call (:func:`controllers.condensing.linearization` without H) that
        does not keep the QP.
        """
        if not data.derivatives:
            self._derivatives(data)
        layout = self.layout()
        lo, hi = self.control_bounds()
        compile_ahead.wait()  # a first run: the kernel may be compiling in a second process
        # No outputs kept: the kernel makes its own arrays for the empty ones.
        return condensing.linearization(
            layout.index, layout.n_costs, layout.L, layout.lower, layout.upper, evaluate(layout, data), data.A, data.B,
            data.us, lo, hi, _EMPTY_3, _EMPTY_2, _EMPTY, _EMPTY_2, _EMPTY, _EMPTY, _NO_ROWS, _EMPTY, _EMPTY, _EMPTY, False,
            _EMPTY if w is None else w, _EMPTY if w_box is None else w_box,
        )[1:4]  # fmt: skip

    # Linearisation ------------------------------------------------------------------

    def linearize(self, data: HorizonData) -> QP:
        r"""The QP in the step :math:`\Delta` of the controls at the rollout ``data``.

        Fills ``data``'s derivatives (recomputing the rollout on the way, which the
        step derivatives give for free, unless :meth:`rollout` already filled them)
        and returns

        .. math::

            \min_\Delta \tfrac12\Delta^TH\Delta + g^T\Delta \ \ \text{s.t.}\ \
            l - c \le C\Delta \le u - c, \ \ u_{min} - z \le \Delta \le u_{max} - z,

        where :math:`g = \nabla\Phi(z)` exactly and :math:`H` is Gauss–Newton, from
        every term's blocks by the compiled condensing, in one call
        (:func:`controllers.condensing.linearization`). Also fills
        ``data.sensitivity``, ``data.free_rows``, ``data.violation`` (the rows'
        violations there) and ``data.cost`` (:meth:`cost`, from the same blocks).
        """
        N, nu = self.horizon, self.nu
        if not data.derivatives:
            self._derivatives(data)
        layout = self.layout()
        Y = evaluate(layout, data)
        nx = data.A.shape[1]
        n, m = N * nu, layout.n_rows
        # S[k] holds ∂x_{k+1}/∂(u_0..u_k), zero in the later columns (module docstring).
        S = np.empty((N, nx, n))
        lo, hi = self.control_bounds()
        lb, ub = np.empty(n), np.empty(n)  # the box at the iterate, never infeasible (kernels.step_bounds)
        H, g = np.empty((n, n)), np.empty(n)
        C, l, u = np.empty((m, n)), np.empty(m), np.empty(m)
        free, violation = np.empty(m, dtype=np.bool_), np.empty(m)
        compile_ahead.wait()  # a first run: the kernel may be compiling in a second process
        finite, *_, cost = condensing.linearization(
            layout.index, layout.n_costs, layout.L, layout.lower, layout.upper, Y, data.A, data.B, data.us, lo, hi,
            S, H, g, C, l, u, free, lb, ub, violation, True, _EMPTY, _EMPTY,
        )  # fmt: skip
        data.sensitivity, data.free_rows, data.violation, data.linearized, data.cost = S, free, violation, True, cost
        return QP._of_shapes_known(H, g, C, l, u, lb, ub, finite)

    def linearize_stages(self, data: HorizonData) -> "StageQP":
        r"""The same QP as :meth:`linearize` in multiple-shooting form, states kept: a :class:`~controllers.stage_qp.StageQP`.

        Built in O(N) from the same per-knot blocks, before condensing
        (:func:`controllers.multiple_shooting.stage_qp`); fills ``data.free_rows``
        and ``data.violation`` too.
        """
        from .multiple_shooting import stage_qp

        return stage_qp(self, data)

    def control_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounds (lower, upper) on each knot's controls from the box constraints, (nu,) each.

        Kept while the list of constraints holds (their bounds are read-only), as it is
        asked for at every linearisation.
        """
        cached = self.__dict__.get("_control_bounds_cache")
        if cached is not None and cached[0] is self.robot and cached[1] == self.constraints:
            return cached[2]
        bounds = self._control_bounds()
        self.__dict__["_control_bounds_cache"] = (self.robot, list(self.constraints), bounds)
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
        """Multipliers of the rows of C for a plan shifted by ``shift`` knots (zeros appended).

        Each constraint's block of K knots moves up by ``shift`` knots: one gather of
        the rows kept (:func:`_dual_shift`, kept per layout and shift).
        """
        out = np.zeros_like(w)
        source, target = _dual_shift(self.layout(), shift)
        out[target] = w[source]
        return out


@lru_cache(maxsize=64)
def _dual_shift(layout: Layout, shift: int) -> tuple[np.ndarray, np.ndarray]:
    """The rows of C that :meth:`HorizonProblem.shift_duals` keeps (``source``) and where they go (``target``).

    A constraint of K knots of m rows keeps its knots ``shift``..K − 1 (none unless
    0 ≤ shift < K), moved to knots 0..K − 1 − shift of its block.
    """
    source, target = [], []
    first_row = layout.index[0, layout.n_costs]
    for t in range(layout.n_costs, layout.index.shape[1] - 1):
        start, m = int(layout.index[0, t] - first_row), int(layout.index[2, t])
        K = int(layout.index[0, t + 1] - layout.index[0, t]) // m if m else 0
        if 0 <= shift < K:
            kept = np.arange(start + shift * m, start + K * m)
            source.append(kept)
            target.append(kept - shift * m)
    none = np.zeros(0, dtype=np.int64)
    return (np.concatenate(source), np.concatenate(target)) if source else (none, none)


__all__ = ["HorizonData", "HorizonProblem", "INTEGRATORS"]
