"""The NMPC's settings and its presets (``paper()``, ``reach()``), validated on construction."""

from __future__ import annotations

import math
from dataclasses import InitVar, dataclass
from typing import Any, Optional

import numpy as np

from brachio.exceptions import ParamsError
from brachio.line import Sphere

from .budget import CLOCKS
from .costs import weight_matrix
from .horizon import INTEGRATORS
from .multiple_shooting import SPARSE_FROM_HORIZON
from .soft import DEFAULT_PENALTY
from .solvers import check_name

MODES = ("sqp", "rti")
QP_STRUCTURES = ("auto", "condensed", "sparse")
PRESETS = ("paper", "reach")


@dataclass(frozen=True, eq=False)
class NMPCSettings:
    """Settings of the NMPC; validated on construction, changed with :func:`dataclasses.replace`.

    Attributes:
        horizon: N, prediction and control horizon [knots].
        dt: Prediction step T [s] (Euler, eq. 19).
        control_interval: Time between control calls [s], a multiple of ``dt``.
        target: :math:`X_{ref}` (x, y) [m] of the hand (the support hand's grip, (0, 0)).
        Q: Hand position weight (2, 2) [cost/m²] (a diagonal or scalar is accepted).
        R: Hand velocity weight (2, 2) [cost/(m/s)²].
        S: Torque weight (nu, nu) [cost/(N·m)²].
        Q_terminal, R_terminal: Optional extra weights on the last knot.
        mode: ``"sqp"`` (converged, line search) or ``"rti"`` (one QP per call).
        integrator: Prediction model: ``"euler"`` (eq. 19) or ``"rk4"``.
        max_iterations: SQP iteration limit per call.
        tolerance: KKT tolerance (stationarity [cost/(N·m)], violation, complementarity).
        qp_eps_abs: ProxSuite's absolute tolerance.
        armijo: Sufficient decrease constant of the line search.
        min_step: Smallest line-search step before giving up.
        q_margin: Tightening of the joint angle bounds in the prediction [rad].
        v_margin: Tightening of the joint speed bounds in the prediction [rad/s].
        warm_duals: Also shift the previous call's QP multipliers into the first QP's
            dual guess. Off by default: measured on the paper runs and at N = 50, the
            shifted multipliers save no ProxSuite iteration at the median and now and
            then stall a QP until its cold retry (``brachio bench``'s p99). The sparse
            path shifts them whatever this says: they are its exact active set's guess
            of the active set, which changes its work, not its plan.
        qp_solver: The QP backend (:func:`controllers.solvers.available`):
            ``"chain"`` (the dual active-set method first, ProxSuite when it gives
            up), ``"proxsuite"`` or ``"active_set"``.
        qp_active_set_first: Removed (raises): ``qp_solver="proxsuite"`` is the old
            False, ``"chain"`` the old True.
        obstacles: Spheres (:class:`brachio.line.Sphere`, in the prediction model's frame)
            that every link keeps ``clearance_margin`` [m] from, at every knot
            (:class:`~brachio.controllers.clearance.ClearanceLimit`); give only those near.
        clearance_margin: :math:`d_{min}` of the clearance rows [m].
        clearance_between_knots: Also bound the clearance half a knot interval back from
            each knot (:class:`~brachio.controllers.clearance.ClearanceLimit`'s ``half_step``,
            dt/2): a link can pass nearer a sphere between two knots than at either.
        time_budget: Wall time a control call may take [s]; None (the default) is the
            control interval, ``math.inf`` no limit. The SQP stops at it with the plan
            it has (status ``"time_budget"``), or meets it with the fallback; a QP
            that cannot fit in the time left is not started
            (:mod:`brachio.controllers.budget`). The first call of a controller that
            was not warmed up (:meth:`NMPC.warm_up`) loads the compiled kernels and is
            not held to it.
        budget_clock: ``"cpu"`` (the calling thread's CPU time, so that other load
            on the machine changes no plan) or ``"wall"`` (elapsed time), see
            :class:`~brachio.controllers.budget.Deadline`.
        soft_limits: Soft joint angle and speed limits (elastic mode,
            :mod:`brachio.controllers.soft`): a QP whose hard form is infeasible is
            solved in its ℓ1 exact-penalty form, so the call still plans (a state
            outside its limits is steered back); the torque box stays hard. False:
            such a QP fails the call (its fallback).
        soft_penalty: ρ of the soft limits [cost per rad or rad/s of violation].
        qp_structure: How each QP is posed and solved: ``"condensed"`` (the states
            eliminated, single shooting, a dense QP, :meth:`HorizonProblem.linearize` and
            ``qp_solver``), ``"sparse"`` (multiple shooting: the states are free nodes
            kept between calls, :mod:`~brachio.controllers.shooting`, the QP
            :meth:`HorizonProblem.linearize_stages` with the defects in its dynamics, and
            :class:`~brachio.controllers.sparse_solver.SparseSolver`: the Riccati active
            set, then an O(N)-per-iteration interior point that solves the soft form
            itself) or ``"auto"`` (the default): sparse from ``SPARSE_FROM_HORIZON`` = 60
            knots on, the crossover measured in ``docs/sparse.md``, so the paper (N = 5),
            ``reach`` (N = 30) and N = 50 stay condensed. Converged SQP gives the same plans
            on both to the KKT tolerance; RTI plans differ after the first call (the sparse
            one linearises at its last plan's nodes, the condensed one at a rollout).
    """

    horizon: int = 5
    dt: float = 0.01
    control_interval: float = 0.02
    target: tuple[float, float] = (0.0, 0.0)
    Q: Any = (5.0, 15.0)
    R: Any = (0.01, 0.01)
    S: Any = 0.01
    Q_terminal: Any = None
    R_terminal: Any = None
    mode: str = "sqp"
    integrator: str = "euler"
    max_iterations: int = 30
    tolerance: float = 1e-6
    qp_eps_abs: float = 1e-9
    armijo: float = 1e-4
    min_step: float = 1e-4
    q_margin: float = 0.0
    v_margin: float = 0.0
    warm_duals: bool = False
    qp_solver: str = "chain"
    qp_active_set_first: InitVar[Any] = None
    obstacles: tuple = ()
    clearance_margin: float = 0.02
    clearance_between_knots: bool = False
    time_budget: Optional[float] = None
    budget_clock: str = "cpu"
    soft_limits: bool = True
    soft_penalty: float = DEFAULT_PENALTY
    qp_structure: str = "auto"

    def __post_init__(self, qp_active_set_first: Any = None) -> None:
        if qp_active_set_first is not None:
            raise ParamsError(
                "qp_active_set_first", qp_active_set_first, "was replaced by qp_solver: 'chain' for True, 'proxsuite' for False"
            )
        check_name(self.qp_solver, "qp_solver")
        if not (isinstance(self.horizon, (int, np.integer)) and not isinstance(self.horizon, bool) and self.horizon >= 1):
            raise ParamsError("horizon", self.horizon, "must be an integer >= 1 [knots]")
        for name in ("dt", "control_interval", "tolerance", "qp_eps_abs"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ParamsError(name, value, "must be a positive number")
        ratio = self.control_interval / self.dt
        if abs(ratio - round(ratio)) > 1e-9:
            raise ParamsError("control_interval", self.control_interval, f"must be a whole multiple of dt = {self.dt} [s]")
        target = np.asarray(self.target, dtype=float).reshape(-1)
        if target.shape != (2,) or not np.all(np.isfinite(target)):
            raise ParamsError("target", self.target, "must be two finite numbers (x, y) [m]")
        object.__setattr__(self, "target", (float(target[0]), float(target[1])))
        for name in ("Q", "R", "Q_terminal", "R_terminal"):
            value = getattr(self, name)
            if value is not None:
                weight_matrix(name, value, 2)
        if np.asarray(self.S).ndim == 0:
            weight_matrix("S", self.S, 1)
        if self.mode not in MODES:
            raise ParamsError("mode", self.mode, f"must be one of {MODES}")
        if self.integrator not in INTEGRATORS:
            raise ParamsError("integrator", self.integrator, f"must be one of {INTEGRATORS}")
        if not (isinstance(self.max_iterations, int) and self.max_iterations >= 1):
            raise ParamsError("max_iterations", self.max_iterations, "must be an integer >= 1")
        if not (0 < self.armijo < 0.5):
            raise ParamsError("armijo", self.armijo, "must be in (0, 0.5)")
        if not (0 < self.min_step < 1):
            raise ParamsError("min_step", self.min_step, "must be in (0, 1)")
        for name in ("q_margin", "v_margin"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ParamsError(name, value, "must be >= 0")
        obstacles = tuple(self.obstacles)
        for k, sphere in enumerate(obstacles):
            if not isinstance(sphere, Sphere):
                raise ParamsError(f"obstacles[{k}]", sphere, "must be a brachio.line.Sphere")
        object.__setattr__(self, "obstacles", obstacles)
        if not (isinstance(self.clearance_margin, (int, float)) and math.isfinite(self.clearance_margin) and self.clearance_margin >= 0):
            raise ParamsError("clearance_margin", self.clearance_margin, "must be >= 0 [m]")
        budget = self.time_budget
        if budget is not None and not (isinstance(budget, (int, float)) and not isinstance(budget, bool) and budget > 0):
            raise ParamsError("time_budget", budget, "must be a positive number of seconds, math.inf, or None")
        if self.budget_clock not in CLOCKS:
            raise ParamsError("budget_clock", self.budget_clock, f"must be one of {sorted(CLOCKS)}")
        if not (isinstance(self.soft_penalty, (int, float)) and math.isfinite(self.soft_penalty) and self.soft_penalty > 0):
            raise ParamsError("soft_penalty", self.soft_penalty, "must be a positive, finite number")
        if self.qp_structure not in QP_STRUCTURES:
            raise ParamsError("qp_structure", self.qp_structure, f"must be one of {QP_STRUCTURES}")
        for name in ("warm_duals", "soft_limits"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise ParamsError(name, getattr(self, name), "must be True or False")

    @property
    def budget(self) -> float:
        """The time budget of a call [s]: ``time_budget``, or the control interval when None."""
        return self.control_interval if self.time_budget is None else float(self.time_budget)

    @property
    def structure(self) -> str:
        """``"condensed"`` or ``"sparse"``: ``qp_structure`` with ``"auto"`` resolved by the horizon."""
        if self.qp_structure != "auto":
            return self.qp_structure
        return "sparse" if self.horizon >= SPARSE_FROM_HORIZON else "condensed"

    @property
    def shift(self) -> int:
        """Prediction steps per control interval: how far a warm start shifts the plan."""
        return int(round(self.control_interval / self.dt))

    @classmethod
    def paper(cls) -> "NMPCSettings":
        """Section 4 of the paper: N = 5, T = 10 ms, 20 ms calls, Q = diag(5, 15),
        R = diag(0.01, 0.01), S = 0.01·I, target the origin; converged SQP."""
        return cls()

    @classmethod
    def preset(cls, name: str) -> "NMPCSettings":
        """The settings of a named preset: ``"paper"`` or ``"reach"``.

        Raises:
            ParamsError: ``name`` is not a preset.
        """
        if name not in PRESETS:
            raise ParamsError("preset", name, f"must be one of {PRESETS}")
        return getattr(cls, name)()

    @classmethod
    def reach(cls) -> "NMPCSettings":
        """Tuned to bring the hand onto the target with null velocity (not the paper's).

        A 0.6 s horizon (N = 30 of 20 ms) sees the whole swing that the paper's 50 ms
        cannot; a terminal weight on the hand's position and velocity asks for arrival
        at rest; RK4 prediction keeps the long horizon's model close to the plant;
        RTI (one QP per call) bounds the work of a call, to one QP of 60 variables;
        margins keep the finer RK4 plant inside the joint limits between
        knots (a 0.5 rad/s speed margin let it reach 20.1 rad/s in 6 of 20 random starts of
        ``benchmarks/reach_sweep.py``; 1.5 rad/s keeps it below 19.3).
        """
        return cls(
            horizon=30,
            dt=0.02,
            control_interval=0.02,
            Q=(5.0, 15.0),
            R=(0.5, 0.5),
            S=0.001,
            Q_terminal=(200.0, 200.0),
            R_terminal=(20.0, 20.0),
            mode="rti",
            integrator="rk4",
            q_margin=0.002,
            v_margin=1.5,
        )


__all__ = ["MODES", "NMPCSettings", "PRESETS", "QP_STRUCTURES"]
