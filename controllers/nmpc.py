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
repeated (and, with ``warm_duals``, the multipliers too, for the call's first QP; on the
sparse path always, as the Riccati active set's guess of the active set, which changes its
work and not its solution: :func:`controllers.riccati.working_set`). The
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
from dataclasses import replace
from typing import Any

import numpy as np

from brachio.exceptions import ParamsError, SolveFailed
from brachio.robot import Robot

from . import kernels, shooting
from .budget import Deadline, QPTimes
from .clearance import ClearanceLimit
from .constraints import JointPositionLimit, JointVelocityLimit, TorqueLimit
from .controller import Controller
from .costs import HandPositionCost, HandVelocityCost, TorqueCost
from .horizon import HorizonProblem
from .knots import HorizonData
from .plan import KKT, Plan, kkt_at, shift_controls
from .sparse_solver import SparseSolver, StageQPTimes
from .settings import MODES, PRESETS, QP_STRUCTURES, NMPCSettings
from .soft import QP_ITERATION_LIMITS, ElasticSolver, check_start
from .solvers import QPSolver, make_solver, proxsuite_stage
from .sqp import SQP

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
        half_step = settings.dt / 2 if settings.clearance_between_knots else 0.0
        constraints.append(ClearanceLimit(robot, settings.obstacles, settings.clearance_margin, half_step))
    return HorizonProblem(
        robot=robot,
        horizon=settings.horizon,
        dt=settings.dt,
        costs=costs,
        constraints=constraints,
        integrator=settings.integrator,
    )



_EMPTY = np.zeros(0)


class NMPC(SQP, Controller):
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
        self.stage_qp_times = StageQPTimes()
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
        # The multiple-shooting QPs of the neutral state (60 ms at N = 400) are no guide to a
        # loop's: timed here, they refused that size for the whole run (docs/sparse.md).
        self.stage_qp_times = StageQPTimes()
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
        prepared = self._prepared()
        try:
            plan = self.solve(x, us, w, w_box, prepared=prepared, deadline=deadline)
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
                prepared=self._carried(prepared),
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

    def _carried(self, prepared: HorizonData | None) -> HorizonData | None:
        """The sparse path's nodes past a fallback: this call's point shifted once more (:func:`shooting.shifted`).

        Without them the next call would linearise at a rollout again, which at N ≥ 200 is the
        infeasible QP the nodes are there to avoid: one fallback led to every later call
        falling back (179 of 200 at N = 400, ``docs/sparse.md``). The condensed path keeps none.
        """
        if self._settings.structure != "sparse" or prepared is None or not kernels.all_finite(prepared.xs, _EMPTY):
            return None
        return shooting.shifted(self.problem, prepared, self._settings.shift)

    def _shifted_guess(self):
        """The previous plan and multipliers shifted by one control interval."""
        N, nu = self._settings.horizon, self._robot.nu
        plan = self.plan
        if plan is None or plan.us.shape != (N, nu) or not kernels.all_finite(plan.us, _EMPTY):
            return np.zeros((N, nu)), None, None
        s = min(self._settings.shift, N)
        us = shift_controls(plan.us, s)
        w = w_box = None
        if not (self._settings.warm_duals or self._settings.structure == "sparse"):
            return us, None, None
        if plan.w is not None:
            w = self.problem.shift_duals(plan.w, s)
        if plan.w_box is not None and plan.w_box.shape == (N * nu,):
            w_box = np.zeros_like(plan.w_box)
            w_box[: (N - s) * nu] = plan.w_box[s * nu :]
        return us, w, w_box

    # The solve ----------------------------------------------------------------------

    @staticmethod
    def _sparse_solver(settings: NMPCSettings) -> SparseSolver:
        """The multiple-shooting QPs' solver; with soft limits its interior point solves their elastic form."""
        return SparseSolver(eps_abs=settings.qp_eps_abs, soft=settings.soft_limits, penalty=settings.soft_penalty)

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


__all__ = ["KKT", "MODES", "PRESETS", "QP_STRUCTURES", "NMPC", "NMPCSettings", "Plan", "build_problem", "kkt_at", "shift_controls"]
