r"""The paper's nonlinear model predictive controller: SQP (or RTI) over a condensed horizon.

At every control call the controller solves the horizon problem of eq. (10)–(14) with
the cost of eq. (20) from the measured state, and applies the first control of the
plan, eq. (17), :math:`h(\delta) = u^*(k|k)`, held by the caller (eq. 18).

Each SQP iteration linearises the horizon (:meth:`HorizonProblem.linearize`: Pinocchio's
analytic ABA derivatives and the hand's frame Jacobians, Gauss–Newton costs), solves
the QP in the step Δ of the torques with ProxSuite, and takes a step along Δ:

- ``mode = "sqp"``: iterate to the NLP's KKT tolerance, with a backtracking line search
  on the exact ℓ1 merit function :math:`\phi(z) = \Phi(z) + \mu\|[c(z)]\|_1`
  (violations of the state bounds; the torque box holds at every trial point since
  the step keeps the torques in it). The penalty follows the multipliers,
  :math:`\mu \ge 1.1\|w\|_\infty`, which makes Δ a descent direction of :math:`\phi`;
  Armijo's test uses the directional derivative :math:`D = \nabla\Phi^T\Delta - \mu\|[c]\|_1`.
- ``mode = "rti"``: the real-time iteration, one QP and a full step per control call.
  Each call ends by preparing the next one's linearisation: the new plan shifted by
  one control interval, integrated with its derivatives from the state the plan
  predicts then. The next call moves that point to the measured state to first order
  (*initial value embedding*, Diehl, Bock and Schlöder 2005,
  :meth:`HorizonProblem.embed`) instead of integrating the horizon again, so a call
  integrates N + s knots where a fresh linearisation and the plan's own rollout took
  2N. Its KKT residuals are those of that embedded linearisation.

Warm starts: between control calls the plan is shifted by the number of prediction
steps in a control interval (2 for the paper: 20 ms / 10 ms) and the last control
repeated (and, with ``warm_duals``, the multipliers too, for the call's first QP). The
QPs themselves start cold, by the backend ``qp_solver`` (:mod:`controllers.solvers`);
the default chain solves those with few active constraints (most of the paper's have
none, most at N = 50 one to three) exactly by a dual active-set method from their
unconstrained minimiser, the others by ProxSuite from its equality-constrained
initial guess.

KKT residuals of the NLP are measured at a linearisation point with multipliers
(``qp.g`` and ``qp.C`` are the exact gradient and constraint Jacobian there):
stationarity :math:`\|\nabla\Phi + C^Tw + w_b\|_\infty`, primal violation, and
complementarity :math:`\max|w_i|\,\mathrm{slack}_i`. After each step the new iterate
is linearised and tested first with the last QP's multipliers; only when that fails is
another QP solved (and the test repeated with its multipliers, at the same point). So
the reported residuals are always those of the returned plan, and a converged call
does not spend a last QP on confirming :math:`\Delta \approx 0`.

A QP that fails, or any non-finite number, raises :class:`brachio.SolveFailed` from
:meth:`NMPC.solve`; a call of the controller in a closed loop meets it with the
fallback: the previous plan shifted, clipped to the torque limits, recorded as such.
"""

from __future__ import annotations

import math
import time
from dataclasses import InitVar, asdict, dataclass, field, replace
from os import PathLike
from pathlib import Path
from typing import Any, Optional

import numpy as np

from brachio.exceptions import FileFormatError, ParamsError, SolveFailed
from brachio.io import load_npz, save_npz
from brachio.line import Sphere
from brachio.robot import Robot

from . import kernels
from .clearance import ClearanceLimit
from .constraints import JointPositionLimit, JointVelocityLimit, TorqueLimit
from .budget import CLOCKS, Deadline, QPTimes
from .controller import Controller
from .costs import HandPositionCost, HandVelocityCost, TorqueCost, weight_matrix
from .horizon import INTEGRATORS, HorizonData, HorizonProblem, qp_kkt_residuals
from .qp import QP, QPResult
from .solvers import QPSolver, WarmStart, check_name, make_solver, proxsuite_stage
from .soft import DEFAULT_PENALTY, QP_ITERATION_LIMITS, ElasticSolver, check_start


from .multiple_shooting import SPARSE_FROM_HORIZON
from .sparse_solver import SparseSolver, stage_prior
from .stage_qp import StageQP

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
            then stall a QP until its cold retry (``brachio bench``'s p99).
        qp_solver: The QP backend (:func:`controllers.solvers.available`):
            ``"chain"`` (the dual active-set method first, ProxSuite when it gives
            up), ``"proxsuite"`` or ``"active_set"``.
        qp_active_set_first: Removed (raises): ``qp_solver="proxsuite"`` is the old
            False, ``"chain"`` the old True.
        obstacles: Spheres (:class:`brachio.line.Sphere`, in the prediction model's frame)
            that every link keeps ``clearance_margin`` [m] from, at every knot
            (:class:`~brachio.controllers.clearance.ClearanceLimit`); give only those near.
        clearance_margin: :math:`d_{min}` of the clearance rows [m].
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
            eliminated, a dense QP, :meth:`HorizonProblem.linearize` and
            ``qp_solver``), ``"sparse"`` (multiple shooting, the states kept,
            :meth:`HorizonProblem.linearize_stages` and
            :class:`~brachio.controllers.sparse_solver.SparseSolver`: the Riccati active
            set, then an O(N)-per-iteration interior point that solves the soft form
            itself) or ``"auto"``: sparse from ``SPARSE_FROM_HORIZON`` knots on (the
            crossover measured in ``docs/sparse.md``). Both give the same plans to 1e-8.
            The default is ``"condensed"``: in closed loop at N ≥ 200 the sparse path's
            QPs are solved but the calls miss the control interval (``docs/sparse.md``).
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
    time_budget: Optional[float] = None
    budget_clock: str = "cpu"
    soft_limits: bool = True
    soft_penalty: float = DEFAULT_PENALTY
    qp_structure: str = "condensed"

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


@dataclass
class KKT:
    """KKT residuals of the horizon NLP at a point, with given multipliers.

    Attributes:
        stationarity: :math:`\\|\\nabla\\Phi + C^Tw + w_b\\|_\\infty` [cost/(N·m)].
        primal: Largest constraint violation (rad, rad/s or N·m).
        complementarity: Largest :math:`|w_i|` times its row's slack.
    """

    stationarity: float = math.inf
    primal: float = math.inf
    complementarity: float = math.inf

    def ok(self, tolerance: float) -> bool:
        """True when all three residuals are at most ``tolerance``."""
        return max(self.stationarity, self.primal, self.complementarity) <= tolerance


@dataclass
class Plan:
    """The solution of one horizon.

    Attributes:
        xs: Predicted states :math:`x_0..x_N` [rad, rad/s], shape (N+1, nx).
        us: Planned torques :math:`u_0..u_{N-1}` [N·m], shape (N, nu).
        X: Predicted hand positions at knots 1..N [m], shape (N, 2).
        cost: :math:`\\Phi` of eq. (20) at the plan [cost].
        kkt: The NLP's KKT residuals (at the last linearisation point).
        status: ``"converged"``, ``"max_iter"``, ``"stalled"`` (line search gave
            up), ``"rti"`` (one iteration by design) or ``"fallback"``.
        iterations: SQP iterations (QPs solved).
        qp_status: Status of the last QP.
        w, w_box: Last QP's multipliers, for warm starts.
        soft_qps: QPs of the call solved in their soft (elastic) form.
        slack: Largest slack of those [rad or rad/s]: how far the plan let a limit go.
        prepared: RTI only: the next call's linearisation point, the plan shifted by
            one control interval and integrated with its derivatives from the state it
            predicts then (:meth:`NMPC.solve`); not saved.
    """

    xs: np.ndarray
    us: np.ndarray
    X: np.ndarray
    cost: float
    kkt: KKT = field(default_factory=KKT)
    status: str = "converged"
    iterations: int = 0
    qp_status: str = ""
    w: Optional[np.ndarray] = None
    w_box: Optional[np.ndarray] = None
    prepared: Optional[HorizonData] = field(default=None, repr=False)
    soft_qps: int = 0
    slack: float = 0.0

    @property
    def u0(self) -> np.ndarray:
        """The control to apply now, eq. (17)."""
        return self.us[0]

    _ARRAYS = ("xs", "us", "X", "w", "w_box")

    def save(self, path: str | PathLike) -> Path:
        """Write the plan to a ``.npz`` file (no pickles, atomically), e.g. to replay a failed step."""
        arrays = {name: getattr(self, name) for name in self._ARRAYS if getattr(self, name) is not None}
        header = {
            "cost": self.cost,
            "kkt": asdict(self.kkt),
            "status": self.status,
            "iterations": self.iterations,
            "qp_status": self.qp_status,
            "soft_qps": self.soft_qps,
            "slack": self.slack,
        }
        return save_npz(path, arrays, header)

    @classmethod
    def load(cls, path: str | PathLike) -> "Plan":
        """Read a plan written by :meth:`save`.

        Raises:
            FileFormatError: The file is not a readable plan; the message names it.
        """
        arrays, header = load_npz(path)
        try:
            return cls(**{k: v for k, v in arrays.items() if k in cls._ARRAYS}, **{**header, "kkt": KKT(**header["kkt"])})
        except (TypeError, KeyError) as error:
            raise FileFormatError(path, f"is not a brachio plan ({type(error).__name__}: {error})") from None


def build_problem(robot: Robot, settings: NMPCSettings) -> HorizonProblem:
    """The horizon problem of the settings on ``robot``: eq. (20) costs, eq. (8)–(9) limits, and the
    links' clearance from the settings' obstacles."""
    costs = [
        HandPositionCost(settings.Q, settings.target),
        HandVelocityCost(settings.R),
        TorqueCost(settings.S, robot.nu),
    ]
    if settings.Q_terminal is not None:
        costs.append(HandPositionCost(settings.Q_terminal, settings.target, terminal=True))
    if settings.R_terminal is not None:
        costs.append(HandVelocityCost(settings.R_terminal, terminal=True))
    constraints = [TorqueLimit(robot.tau_max, robot.nu)]
    q_lower = robot.q_lower + settings.q_margin
    q_upper = robot.q_upper - settings.q_margin
    if np.any(np.isfinite(q_lower) | np.isfinite(q_upper)):
        constraints.append(JointPositionLimit(q_lower, q_upper))
    if np.any(np.isfinite(robot.v_max)):
        constraints.append(JointVelocityLimit(np.maximum(robot.v_max - settings.v_margin, 1e-6)))
    if settings.obstacles:
        constraints.append(ClearanceLimit(robot, settings.obstacles, settings.clearance_margin))
    return HorizonProblem(
        robot=robot,
        horizon=settings.horizon,
        dt=settings.dt,
        costs=costs,
        constraints=constraints,
        integrator=settings.integrator,
    )


_EMPTY = np.zeros(0)


def shift_controls(us: np.ndarray, shift: int) -> np.ndarray:
    """The plan ``us`` (N, nu) advanced by ``shift`` knots, its last control repeated into the freed ones."""
    N = us.shape[0]
    s = min(shift, N)
    out = np.empty_like(us)
    out[: N - s] = us[s:]
    out[N - s :] = us[-1]
    return out


def kkt_at(qp: QP | StageQP, violation: np.ndarray, w: np.ndarray | None, w_box: np.ndarray | None) -> KKT:
    """The NLP's KKT residuals at the linearisation point of ``qp``, with multipliers ``w``, ``w_box``
    (:func:`controllers.horizon.qp_kkt_residuals`, :meth:`StageQP.kkt_residuals`)."""
    if isinstance(qp, StageQP):
        return KKT(*qp.kkt_residuals(violation, w, w_box))
    return KKT(*qp_kkt_residuals(qp, violation, w, w_box))


class NMPC(Controller):
    """Nonlinear MPC of eq. (10)–(17) for a brachiation robot.

    The robot, the settings and ``problem`` (costs, constraints) can all be changed
    between control calls: setting ``robot`` or ``settings`` rebuilds the problem, and
    ``problem.costs`` / ``problem.constraints`` are plain lists.

    Args:
        robot: Prediction model.
        settings: :class:`NMPCSettings` (``NMPCSettings.paper()`` when omitted).

    Attributes:
        problem: The :class:`HorizonProblem` solved at every call.
        solver: The QP backend of ``settings.qp_solver`` (kept across calls for its warm state).
        plan: The last :class:`Plan`, or None after :meth:`reset`.
    """

    def __init__(self, robot: Robot, settings: NMPCSettings | None = None) -> None:
        self._robot = robot
        self._settings = NMPCSettings.paper() if settings is None else settings
        self.problem = build_problem(self._robot, self._settings)
        self.solver = self._hard_solver(self._settings)
        self.elastic = ElasticSolver(self._settings.soft_penalty, self._settings.qp_eps_abs)
        self.qp_times = QPTimes()
        self._timed = False  # the first call loads the compiled kernels: not held to the budget
        self.stage_solver = self._sparse_solver(self._settings)
        self.stage_qp_times = QPTimes(prior=stage_prior)
        self.plan: Plan | None = None
        self._info: dict[str, Any] = {}
        self._prepared_by: tuple = (None, None)  # the problem, robot, dt, integrator of plan.prepared

    @property
    def robot(self) -> Robot:
        """The prediction model; setting it rebuilds the problem."""
        return self._robot

    @robot.setter
    def robot(self, robot: Robot) -> None:
        self._robot = robot
        self.problem = build_problem(robot, self._settings)

    @property
    def settings(self) -> NMPCSettings:
        """The settings; setting them rebuilds the problem (and keeps the plan if N holds)."""
        return self._settings

    @settings.setter
    def settings(self, settings: NMPCSettings) -> None:
        if not isinstance(settings, NMPCSettings):
            raise ParamsError("settings", settings, "must be an NMPCSettings")
        old = self._settings
        if settings.horizon != old.horizon:
            self.plan = None
        if (settings.qp_solver, settings.soft_limits, bool(settings.obstacles)) != (
            old.qp_solver, old.soft_limits, bool(old.obstacles)
        ):
            self.solver = self._hard_solver(settings)
        self.solver.eps_abs = settings.qp_eps_abs
        if (settings.soft_penalty, settings.qp_eps_abs) != (old.soft_penalty, old.qp_eps_abs):
            self.elastic = ElasticSolver(settings.soft_penalty, settings.qp_eps_abs)
        if (settings.soft_limits, settings.soft_penalty) != (old.soft_limits, old.soft_penalty):
            self.stage_solver = self._sparse_solver(settings)
        self.stage_solver.eps_abs = settings.qp_eps_abs
        self._settings = settings
        self.problem = build_problem(self._robot, settings)

    def set_target(self, target) -> None:
        """Move the hand's target :math:`X_{ref}` [m] (e.g. the next grip).

        The settings record it and the problem replaces its position terms; any other
        term (an obstacle's clearance, say) stays. The RTI's prepared point is dropped.
        """
        settings = replace(self._settings, target=tuple(target))  # validates
        self.problem.set_target(settings.target)
        self._settings = settings
        self._prepared_by = (None, None)

    def warm_up(self) -> float:
        """Run two control calls from the neutral state and forget them, before a real-time loop.

        The first solve of a process loads the compiled kernels from numba's disk cache
        (about 0.5 s; a few seconds the first time after an install); afterwards a call
        takes its usual time. Returns the time this took [s].
        """
        start = time.perf_counter()
        x = self._robot.neutral_state()
        if self._settings.structure == "sparse":  # its interior point may not be needed by the two calls
            zeros = np.zeros((self.problem.horizon, self.problem.nu))
            self.stage_solver.warm_up(self.problem.linearize_stages(self.problem.rollout(x, zeros, derivatives=True)))
        self(0.0, x)  # a call never raises: a failure is its fallback
        self(0.0, x)  # from the shifted plan, or the RTI's prepared point
        if self.plan is not None and self.plan.status != "fallback" and self._settings.structure == "condensed":
            self.problem.kkt_residuals(self.problem.rollout(x, self.plan.us, derivatives=True), None, None)
        self.reset()
        return time.perf_counter() - start

    # Controller interface -----------------------------------------------------------

    def reset(self, x0: np.ndarray | None = None) -> None:
        """Forget the previous plan and multipliers (and what the QP solver learnt from past QPs).

        Raises:
            ParamsError: ``x0`` has an angle outside its limits by more than a full
                turn (:func:`brachio.controllers.soft.check_start`).
        """
        if x0 is not None:
            check_start(x0, self._robot.q_lower, self._robot.q_upper)
        self.plan = None
        self._info = {}
        self.solver.reset()
        self.stage_solver.reset()

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        """Solve from the state ``x`` and return the plan's first torques [N·m], eq. (17)."""
        start = time.perf_counter()
        deadline = Deadline(self._settings.budget if self._timed else math.inf, self._settings.budget_clock)
        self._timed = True
        us, w, w_box = self._shifted_guess()
        lo, hi = self.problem.control_bounds()
        try:
            plan = self.solve(x, us, w, w_box, prepared=self._prepared(), deadline=deadline)
            fallback = False
            error = ""
        except SolveFailed as failure:
            # Fallback: the previous plan shifted, clipped to the torque box.
            fallback = True
            error = str(failure)
            us_fb = np.clip(us, lo, hi)
            plan = Plan(
                xs=np.full((us_fb.shape[0] + 1, x.shape[0]), np.nan),
                us=us_fb,
                X=np.full((us_fb.shape[0], 2), np.nan),
                cost=math.nan,
                status="fallback",
                qp_status=getattr(failure.result, "status", "error"),
            )
        self.plan = plan
        self._prepared_by = (self.problem, self.problem.robot, self.problem.dt, self.problem.integrator)
        u = np.minimum(np.maximum(plan.us[0], lo), hi)  # |τ| ≤ τ_max exactly, whatever the QP's tolerance
        elapsed = time.perf_counter() - start
        self._info = {
            "cost": plan.cost,
            "sqp_iterations": plan.iterations,
            "qp_status": plan.qp_status,
            "status": plan.status,
            "kkt_stationarity": plan.kkt.stationarity,
            "kkt_primal": plan.kkt.primal,
            "kkt_complementarity": plan.kkt.complementarity,
            "soft_qps": plan.soft_qps,
            "slack": plan.slack,
            "solve_time": elapsed,
            "fallback": fallback,
        }
        if error:
            self._info["error"] = error[:200]
        return u

    def step_info(self) -> dict[str, Any]:
        """Scalars of the last call: cost, iterations, statuses, KKT residuals, time [s]."""
        return dict(self._info)

    def _prepared(self) -> HorizonData | None:
        """The last plan's prepared linearisation point, while the problem that made it holds."""
        plan = self.plan
        if plan is None or plan.prepared is None:
            return None
        problem = self.problem
        by = self._prepared_by
        if not (by[0] is problem and by[1] is problem.robot and by[2:] == (problem.dt, problem.integrator)):
            return None
        return plan.prepared

    def _shifted_guess(self):
        """The previous plan and multipliers shifted by one control interval."""
        N, nu = self._settings.horizon, self._robot.nu
        plan = self.plan
        if plan is None or plan.us.shape != (N, nu) or not kernels.all_finite(plan.us, _EMPTY):
            return np.zeros((N, nu)), None, None
        s = min(self._settings.shift, N)
        us = shift_controls(plan.us, s)
        w = w_box = None
        if not self._settings.warm_duals:
            return us, None, None
        if plan.w is not None:
            w = self.problem.shift_duals(plan.w, s)
        if plan.w_box is not None and plan.w_box.shape == (N * nu,):
            w_box = np.zeros_like(plan.w_box)
            w_box[: (N - s) * nu] = plan.w_box[s * nu :]
        return us, w, w_box

    # The solve ----------------------------------------------------------------------

    def solve(
        self,
        x0: np.ndarray,
        us: np.ndarray | None = None,
        w: np.ndarray | None = None,
        w_box: np.ndarray | None = None,
        prepared: HorizonData | None = None,
        deadline: Deadline | None = None,
    ) -> Plan:
        """Solve the horizon from ``x0`` by SQP (or one RTI step).

        The RTI step: linearise at ``prepared`` embedded at ``x0``
        (:meth:`HorizonProblem.embed`) or, without it, at the rollout of ``us`` from
        ``x0``; solve one QP; take the full step. Then integrate the new plan from
        ``x0`` for one control interval (s knots, the plan's first states) and, with its
        derivatives, on from the state it reaches under the plan shifted by s
        (:func:`shift_controls`): that second rollout gives the plan's remaining states
        and is the next call's linearisation point (``Plan.prepared``). A call thus
        integrates N + s knots, as many as without the preparation (N with derivatives,
        then N for the plan's cost), less N − s.

        Args:
            x0: Measured state (θ, θ̇) [rad, rad/s], shape (nx,).
            us: Initial guess of the torques (N, nu) [N·m]; zeros when None.
            w, w_box: Initial guesses of the multipliers (rows of C, bounds) for the
                first QP; None (the default) solves it cold.
            prepared: RTI only: a linearisation point with derivatives over the
                horizon (the previous call's ``Plan.prepared``); its controls are the
                guess, and ``us`` is ignored.
            deadline: When to stop (:class:`~brachio.controllers.budget.Deadline`); None
                for no time limit.

        Returns:
            The :class:`Plan`.

        Raises:
            SolveFailed: A QP was not solved, or a number was not finite; carries the
                QP and its result.
        """
        settings, problem = self._settings, self.problem
        sparse = settings.structure == "sparse"
        solver = self.stage_solver if sparse else self.solver
        qp_times = self.stage_qp_times if sparse else self.qp_times
        N, nu = problem.horizon, problem.nu
        x0 = np.asarray(x0, dtype=float).reshape(-1)
        if x0.shape != (self._robot.nq + self._robot.nv,):
            raise ParamsError("x0", x0.tolist(), f"must have {self._robot.nq + self._robot.nv} entries")
        if not kernels.all_finite(x0, _EMPTY):
            raise SolveFailed(f"x0 = {x0.tolist()} is not finite")
        lo, hi = problem.control_bounds()
        rti = settings.mode == "rti"
        if rti and prepared is not None and prepared.us.shape == (N, nu) and prepared.A is not None:
            data = problem.embed(prepared, x0)
            us = data.us
        else:
            us = np.zeros((N, nu)) if us is None else np.minimum(np.maximum(np.asarray(us, dtype=float).reshape(N, nu), lo), hi)
            # The first linearisation needs the derivatives: integrate with them at once.
            data = problem.rollout(x0, us, derivatives=True)
        cost = problem.cost(data)
        if not math.isfinite(cost):
            raise SolveFailed(f"the rollout from x0 = {x0.tolist()} is not finite")
        mu = 0.0
        status = "max_iter"
        kkt = KKT()
        result: QPResult | None = None
        next_point = None
        soft_qps, slack = 0, 0.0
        iterations = 0  # QPs solved
        while True:
            # Convergence test before another QP: the NLP's KKT residuals at the new
            # iterate (its exact gradient and constraint Jacobian, those of the QP
            # there) with the last QP's multipliers. When they hold, that QP would only
            # confirm Δ ≈ 0. After the first QP the test mostly fails (the shifted
            # plan is off by the new state: 78 and 98 % of the calls of paper-1 and
            # paper-2 take a second QP), so it is made on the QP that is needed then
            # anyway; after later QPs it mostly holds, and is made first by one
            # compiled call (HorizonProblem.kkt_residuals, the same numbers), the QP
            # built only when it fails.
            qp = None
            if iterations >= 2 and not rti:
                if sparse:  # the multiple-shooting QP costs O(N): the test is made on it
                    qp = problem.linearize_stages(data)
                    kkt = kkt_at(qp, data.violation, w, w_box)
                else:
                    kkt = KKT(*problem.kkt_residuals(data, w, w_box))
                if kkt.ok(settings.tolerance):
                    status = "converged"
                    break
            if qp is None:
                qp = problem.linearize_stages(data) if sparse else problem.linearize(data)
            if not (qp.finite() if sparse else kernels.all_finite(qp.H, qp.g) and kernels.all_finite(qp.C, _EMPTY)):
                raise SolveFailed("the linearised QP is not finite", qp=qp)
            violation = data.violation
            if iterations == 1 and not rti:
                kkt = kkt_at(qp, violation, w, w_box)
                if kkt.ok(settings.tolerance):
                    status = "converged"
                    break
            if iterations >= settings.max_iterations:
                break
            # Only the first QP of a call takes the given dual guess: between SQP
            # iterations the cold start (ProxSuite's box and its own initial guess) took
            # fewer iterations than the last multipliers (3.9 against 4.5 on the paper run).
            # Even an untimed call (the first) starts no QP that could never fit in a budget.
            if deadline is not None and not qp_times.fits(qp.n, qp.n_in, deadline.remaining(), settings.budget):
                if iterations == 0:
                    raise SolveFailed(f"time budget of {deadline.budget * 1e3:.3g} ms spent before the first QP", qp=qp)
                status = "time_budget"
                break
            qp_start = time.perf_counter()  # QPs are timed in wall time: cheap, and never shorter than in CPU time
            if iterations == 0 and (w is not None or w_box is not None):
                result = solver.solve(qp, WarmStart(w=w, w_box=w_box))
            else:
                result = solver.solve(qp)
            if deadline is not None and math.isfinite(deadline.budget):
                qp_times.record(qp.n, qp.n_in, time.perf_counter() - qp_start)
            iterations += 1
            elastic = not result.found and settings.soft_limits and qp.n_in and not sparse
            if elastic:
                result = self._soft_solve(qp, result, deadline)  # elastic mode
            if elastic or (sparse and result.extras.get("soft")):  # the sparse solver's is its own
                soft_qps += 1
                slack = max(slack, float(np.max(result.extras.get("slack", _EMPTY), initial=0.0)))
            if not result.found:
                raise SolveFailed(f"QP not solved: {result.status}", qp=qp, result=result)
            w, w_box = result.w, result.w_box
            kkt = kkt_at(qp, violation, w, w_box)
            if not rti and kkt.ok(settings.tolerance):
                status = "converged"
                break
            delta = result.z
            if rti:
                us = kernels.clipped_step(us, delta, 1.0, lo, hi)
                data, next_point = self._plan_and_next_point(x0, us)
                cost = problem.cost(data)
                status = "rti"
                break
            # Line search on the ℓ1 merit function. The full step, usually accepted,
            # is integrated with its derivatives, ready for the next linearisation.
            v1 = kernels.total_and_largest(violation)[0]
            mu = max(mu, 1.1 * (kernels.total_and_largest(w)[1] if w is not None else 0.0) + 1e-6)
            merit = cost + mu * v1
            slope = float(qp.g @ delta) - mu * v1
            alpha = 1.0
            out_of_time = False
            while True:
                trial_us = kernels.clipped_step(us, delta, alpha, lo, hi)
                trial = problem.rollout(x0, trial_us, derivatives=alpha == 1.0)
                trial_cost, trial_violation = problem.cost_and_violation(trial, data.free_rows)
                trial_merit = trial_cost + mu * trial_violation
                if trial_merit <= merit + settings.armijo * alpha * slope + 1e-12 * max(1.0, abs(merit)):
                    break
                alpha *= 0.5
                if alpha < settings.min_step:
                    break
                if deadline is not None and deadline.expired():
                    out_of_time = True
                    break
            if out_of_time:
                status = "time_budget"  # out of time in the line search: keep the last iterate
                break
            if not math.isfinite(trial_cost):
                raise SolveFailed("a line-search trial is not finite", qp=qp, result=result)
            us, data, cost = trial_us, trial, trial_cost
            if alpha < settings.min_step:
                status = "stalled"
                break
        # No copies: the rollout, the controls and the multipliers are this call's own.
        return Plan(
            xs=data.xs,
            us=us,
            X=data.X,
            cost=float(cost),
            kkt=kkt,
            status=status,
            iterations=iterations,
            qp_status=result.status if result is not None else "",
            w=w,
            w_box=w_box,
            prepared=next_point,
            soft_qps=soft_qps,
            slack=slack,
        )

    def _hard_solver(self, settings: NMPCSettings) -> QPSolver:
        """The QP solver of ``settings.qp_solver``; with soft limits its ProxSuite stage reports
        infeasibility at once (the elastic form follows) within bounded iterations."""
        solver = make_solver(settings.qp_solver, eps_abs=settings.qp_eps_abs)
        proxsuite = proxsuite_stage(solver)
        if proxsuite is not None:
            # The elastic form of a QP with clearance rows is too large for a call's budget
            # (330 variables at N = 30: 1.1 s measured); ProxSuite's closest-feasible
            # point, within the bounded iterations, keeps the links off the spheres instead.
            proxsuite.infeasibility_solving = not settings.soft_limits or bool(settings.obstacles)
            if settings.soft_limits:
                proxsuite.max_iter, proxsuite.max_iter_in = QP_ITERATION_LIMITS
                proxsuite.retry_cold = False  # a QP not solved goes elastic, not again from scratch
        return solver

    @staticmethod
    def _sparse_solver(settings: NMPCSettings) -> SparseSolver:
        """The multiple-shooting QPs' solver; with soft limits its interior point solves their elastic form."""
        return SparseSolver(eps_abs=settings.qp_eps_abs, soft=settings.soft_limits, penalty=settings.soft_penalty)

    def _soft_solve(self, qp: QP, hard: QPResult, deadline: Deadline | None) -> QPResult:
        """The elastic form of ``qp`` solved (:mod:`brachio.controllers.soft`), if there is time for it."""
        n, m = qp.n + qp.n_in, 2 * qp.n_in
        if deadline is not None and not self.qp_times.fits(n, m, deadline.remaining(), self._settings.budget):
            return hard
        start = time.perf_counter()
        result = self.elastic.solve(qp)
        if deadline is not None and math.isfinite(deadline.budget):
            self.qp_times.record(n, m, time.perf_counter() - start)
        return result

    def _plan_and_next_point(self, x0: np.ndarray, us: np.ndarray) -> tuple[HorizonData, HorizonData | None]:
        """The RTI plan's rollout from ``x0``, and the next call's linearisation point (see :meth:`solve`)."""
        problem = self.problem
        N = problem.horizon
        s = self._settings.shift
        if s >= N:
            return problem.rollout(x0, us), None
        head = problem.rollout(x0, us[:s])
        next_point = problem.rollout(head.xs[s], shift_controls(us, s), derivatives=True)
        tail = N - s  # the plan's knots s+1..N are the next point's 1..N−s
        plan = HorizonData(
            x0=head.x0,
            us=us,
            xs=np.concatenate([head.xs, next_point.xs[1 : tail + 1]]),
            X=np.concatenate([head.X, next_point.X[:tail]]),
            Xdot=np.concatenate([head.Xdot, next_point.Xdot[:tail]]),
        )
        return plan, next_point


__all__ = ["KKT", "MODES", "PRESETS", "QP_STRUCTURES", "NMPC", "NMPCSettings", "Plan", "build_problem", "kkt_at", "shift_controls"]
