r"""The gait layer: hand over hand along a line, one planned swing at a time.

:class:`Brachiate` is one ``controller(t, x)`` for :func:`brachio.travel.travel`. It
knows the line; after each catch (``on_grip``) it takes the new root's robot as its
prediction model and the next grasp point ahead, in the new root's local frame, as the
hand's target.

Each swing is a **shrinking-horizon NMPC**: at the swing's first call the horizon
problem is solved to convergence by SQP over the whole swing, ``swing_time`` seconds
(N = swing_time / dt knots), from the state the catch left: terminal weights on the
hand's position at the grasp point and on its speed, small running weights. That plan
uses the momentum the robot has; the robot is not brought to rest first. Each later call
re-solves the *remaining* knots (N − k) from the measured state, warm-started with the
plan shifted, with a few SQP iterations, so the arrival time stays fixed and the
horizon shrinks to it. Why this and not the receding reach NMPC (:meth:`NMPCSettings.reach`):
aimed at a grasp point ahead that the robot cannot hold statically, a receding 0.6 s
horizon settles with the hand about 0.3 m short, or folds the swing arm onto the
support arm at θ2 = −π (``docs/line.md``); a horizon that ends at the arrival sees the
whole swing.

That first call would be an SQP solved to convergence (some 10–30 QPs, several control
intervals): so it is made ahead. During each swing, each call adds one SQP iteration to
the plan of the next swing from the catch the current plan predicts
(:class:`~controllers.swing_ahead.SwingAhead`); the first call after the catch starts
from it and corrects it in a few iterations. With ``real_time``, every call after the
run's first plan (made at rest, before the robot moves) is held to the NMPC's time
budget, and the next swing's iteration to what is left of its share; without, no
decision reads a clock and a run is reproducible.

When the horizon has run out without a catch the swing is planned again from where the
robot is (it swings back and tries again), for ever, and the retries are counted. When
no plan can be found (the state outside the prediction's bounds), joint damping slows
the robot until one is. Past the last grasp point the layer applies no torque.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from brachio.exceptions import ParamsError, SolveFailed
from brachio.line import Line, Sphere
from brachio.reroot import wrap

from .arrival import ArrivalPosture, add_arrival
from .budget import Deadline
from .controller import Controller
from .nmpc import NMPC, NMPCSettings
from .recovery import brake_and_return, plannable, wrap_passive
from .swing_ahead import SwingAhead, limit_qps, near_obstacles


def _swing_settings() -> NMPCSettings:
    """The swing's NMPC: RK4 prediction at 20 ms, terminal weights on the hand, converged SQP."""
    return replace(
        NMPCSettings.reach(),
        Q=(1e-3, 1e-3),
        R=(1e-3, 1e-3),
        S=1e-3,
        Q_terminal=(1000.0, 1000.0),
        R_terminal=(30.0, 30.0),
        mode="sqp",
        max_iterations=30,
        # Keep the plan 0.05 rad inside the angle limits: the 2.5 ms plant departs from the
        # 20 ms prediction, and a plan on the bound (the reach preset's 2 mrad) let the
        # body pass it at the arrival (seed 1, docs/line.md third session).
        q_margin=0.05,
        # A failed plan is met by the recovery and a new plan (below), not by the elastic QP:
        # at N = 50 that QP has some 400 variables and took seconds, for many calls in a
        # row on the irregular lines.
        soft_limits=False,
        # A link at 5 m/s covers 10 cm between two knots 20 ms apart: the clearance is bounded
        # half a step back from each knot too (line-spheres seed 1 came to 0.81 cm between knots
        # that kept 1.25 cm, docs/obstacles.md).
        clearance_between_knots=True,
    )


@dataclass(frozen=True)
class BrachiateSettings:
    """Settings of the gait layer.

    Attributes:
        nmpc: The swing's NMPC settings; its horizon and target are set here.
        swing_time: Duration [s] of a planned swing, from its first call to the arrival.
        tracking_iterations: SQP iterations of each call after the swing's first.
        plan_iterations: SQP iterations of a swing's first call when it starts from the
            plan made ahead (:mod:`controllers.swing_ahead`).
        plan_ahead: Plan the next swing during the current one; False plans each swing
            to convergence at its first call, which is not a real-time call.
        ahead_share: With ``real_time``, the part of a call's time budget, tracking
            included, that it may fill with refining the next swing's plan; the rest is
            left free, so that calls stay well under the budget.
        ahead_max_qps: Without ``real_time``, the next swing's plan is refined only on calls
            whose own solve took at most this many QPs (open-loop calls take none), once
            it has ``ahead_min_iterations``: the calls that take both are the slowest
            (docs/line.md, third session).
        ahead_min_iterations: SQP iterations of the next swing's plan before ``ahead_max_qps`` applies.
        real_time: Hold every call after the run's first plan to the NMPC's time budget
            (``nmpc.budget``, CPU time by default): the SQP stops with the iterate it has,
            and the next swing's plan gets what is left of ``ahead_share``. Off by
            default: on the irregular lines it cost catches (seeds 1, 4 and 7 fell short
            of 20 in a row with it, made 23 without; ``docs/line.md``). Off, no decision
            reads a clock (each call refines the next swing's plan by one SQP
            iteration), so a run is reproducible.
        min_horizon: Fewest knots re-solved; below it the plan's torques are applied as they are.
        extend_radius: A swing whose horizon runs out with the hand this close to its
            grasp point [m] is extended by ``extend_time`` (a short horizon from the
            state, at most ``max_extensions`` times in a row) rather than planned again
            from scratch: the arrival missed the capture circle by a little.
        extend_time: Duration [s] of an extension.
        max_extensions: Extensions in a row before the swing is planned again.
        qp_max_iter: ProxSuite's (outer) iteration limit on the swing's QPs.
        active_set_max: Most active constraints of a swing QP that the dual active-set
            method solves before ProxSuite takes it (:func:`~controllers.swing_ahead.limit_qps`;
            the chain's default is 10).
        arrival_width: w [rad]: the plan's last knot keeps the body's absolute angle within
            w of straight down, so that the next root starts inside its angle bounds
            (:class:`~controllers.arrival.ArrivalPosture`); None for no such bound.
        keep_turns: Plan from the motor joints' angles as they are, so that one turn round
            is out of the limits and the recovery turns it back; False (the default)
            wraps every angle to (−π, π] first, as the dynamics are 2π-periodic: a turn
            round is then planned from and not undone (the run records the unwrapped
            angles; ``docs/line.md`` third session compares the two).
        recover_gain: k_d [N·m·s/rad] of the recovery's brake while no swing can be
            planned (:func:`~controllers.recovery.brake_and_return`).
        recover_stiffness: k_p [N·m/rad] pushing an actuated joint past its limit back inside.
        recover_inset: How far inside its bound [rad] the recovery pushes such a joint back:
            more than the plan's ``q_margin``, so that it does not settle on the edge of
            what :func:`~controllers.recovery.plannable` accepts.
        recover_deceleration: a [rad/s²] of an actuated joint braking, in the test of
            whether a plan is worth trying (:func:`~controllers.recovery.plannable`) and
            in the plan's last knot (:class:`~controllers.arrival.StoppableArrival`).
    """

    nmpc: NMPCSettings = None  # type: ignore[assignment]
    swing_time: float = 1.0
    tracking_iterations: int = 2
    plan_iterations: int = 3
    plan_ahead: bool = True
    ahead_share: float = 0.5
    ahead_max_qps: int = 1
    ahead_min_iterations: int = 10
    real_time: bool = False
    min_horizon: int = 3
    extend_radius: float = 0.15
    extend_time: float = 0.2
    max_extensions: int = 3
    qp_max_iter: int = 100
    active_set_max: int = 100
    arrival_width: float | None = 1.3
    keep_turns: bool = False
    recover_gain: float = 10.0
    recover_stiffness: float = 60.0
    recover_inset: float = 0.2
    recover_deceleration: float = 20.0

    def __post_init__(self) -> None:
        if not (isinstance(self.ahead_share, (int, float)) and 0.0 < self.ahead_share <= 1.0):
            raise ParamsError("ahead_share", self.ahead_share, "must be in (0, 1]")
        if self.nmpc is None:
            object.__setattr__(self, "nmpc", _swing_settings())
        if not isinstance(self.nmpc, NMPCSettings):
            raise ParamsError("nmpc", self.nmpc, "must be an NMPCSettings")
        for name, unit in (("recover_gain", "N·m·s/rad"), ("recover_stiffness", "N·m/rad"), ("recover_inset", "rad")):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ParamsError(name, value, f"must be a finite number >= 0 [{unit}]")
        if not (isinstance(self.recover_deceleration, (int, float)) and math.isfinite(self.recover_deceleration)
                and self.recover_deceleration > 0):  # fmt: skip
            raise ParamsError("recover_deceleration", self.recover_deceleration, "must be > 0 [rad/s²]")
        if not (isinstance(self.swing_time, (int, float)) and math.isfinite(self.swing_time) and self.swing_time > 0):
            raise ParamsError("swing_time", self.swing_time, "must be > 0 [s]")
        if self.swing_time < 2 * self.nmpc.dt:
            raise ParamsError("swing_time", self.swing_time, f"must be at least two knots of {self.nmpc.dt} s")
        for name in ("extend_radius", "extend_time"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ParamsError(name, value, "must be a finite number >= 0")
        if self.arrival_width is not None:
            ArrivalPosture(self.arrival_width)  # validates it
        if not (isinstance(self.ahead_max_qps, int) and self.ahead_max_qps >= 0):
            raise ParamsError("ahead_max_qps", self.ahead_max_qps, "must be an integer >= 0")
        if not (isinstance(self.max_extensions, int) and self.max_extensions >= 0):
            raise ParamsError("max_extensions", self.max_extensions, "must be an integer >= 0")
        for name in ("tracking_iterations", "plan_iterations", "min_horizon", "qp_max_iter", "active_set_max",
                     "ahead_min_iterations"):  # fmt: skip
            value = getattr(self, name)
            if not (isinstance(value, int) and value >= 1):
                raise ParamsError(name, value, "must be an integer >= 1")

    @property
    def knots(self) -> int:
        """Knots of a whole swing, N = swing_time / dt."""
        return max(int(round(self.swing_time / self.nmpc.dt)), 2)


class Brachiate(Controller):
    """Travel along ``line``: pick the next grasp, plan a swing to it, track it, re-target after each catch.

    Args:
        line: The line.
        settings: :class:`BrachiateSettings` (defaults when omitted).

    Attributes:
        nmpc: The swing NMPC, built at the first ``on_grip``.
        grip: The current :class:`brachio.travel.Grip`.
        retries: Swings planned again after a horizon ran out without a catch.
        extensions: Swings extended (``extend_radius``) after a horizon ran out near the grasp.
    """

    def __init__(self, line: Line, settings: BrachiateSettings | None = None) -> None:
        self.line = line
        self.settings = BrachiateSettings() if settings is None else settings
        self.nmpc: NMPC | None = None
        self.grip = None
        self.retries = self.extensions = 0
        self._extended = 0  # extensions in a row of the current swing
        self._us: np.ndarray | None = None  # the swing's remaining torques
        self._plan_now = True
        self._info: dict[str, Any] = {}
        s = self.settings
        self.ahead = SwingAhead(line, s.nmpc, s.knots, s.qp_max_iter, s.active_set_max, (s.arrival_width, s.recover_deceleration))
        self._arrival: np.ndarray | None = None  # the current plan's last state
        self._timed = False

    def reset(self, x0: np.ndarray | None = None) -> None:
        """Forget the swing, the retries and the extensions."""
        self.retries = self.extensions = self._extended = 0
        self._us = None
        self._plan_now = True
        self._arrival, self._timed = None, False
        self.ahead.forget()

    def on_grip(self, grip) -> None:
        """A new grip (:class:`brachio.travel.Grip`): new prediction model, next grasp ahead, a new swing."""
        self.grip = grip
        if self.nmpc is None:
            self.nmpc = NMPC(grip.robot, self.settings.nmpc)
            limit_qps(self.nmpc, self.settings.qp_max_iter, self.settings.active_set_max)
        elif self.nmpc.robot is not grip.robot:
            self.nmpc.robot = grip.robot
        self._us = self.ahead.take(grip.grasp + 1)
        self._arrival = None
        self._extended = 0
        self._plan_now = True

    @property
    def target_grasp(self) -> int | None:
        """Index of the grasp point the swing goes to, or None past the last."""
        nxt = self.grip.grasp + 1
        return nxt if nxt < self.line.count else None

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        """Torques [N·m]: the swing's plan re-solved over its remaining knots from ``x``."""
        if self.grip is None:
            raise ParamsError("grip", None, "Brachiate needs on_grip(grip) before its first call")
        start = time.thread_time()  # CPU time, as the budget's default clock
        nmpc = self.settings.nmpc
        deadline = Deadline(nmpc.budget if self.settings.real_time and self._timed else math.inf, nmpc.budget_clock)
        self._timed = True  # the run's first plan (at rest, before the robot moves) is not timed
        x = wrap_passive(self.grip.robot, x) if self.settings.keep_turns else np.concatenate([wrap(x[:3]), x[3:]])
        u = self._control(x, deadline)
        nxt = self.target_grasp
        light = self._info.get("qps", 0) <= self.settings.ahead_max_qps or self.ahead.iterations < self.settings.ahead_min_iterations
        if self.settings.plan_ahead and nxt is not None and self._arrival is not None and (light or self.settings.real_time):
            ahead = None  # one SQP iteration, whatever it takes: the run does not depend on the clock
            if self.settings.real_time:
                spent = time.thread_time() - start
                ahead = Deadline(self.settings.ahead_share * nmpc.budget - spent, nmpc.budget_clock)
            before = time.thread_time()
            self.ahead.refine(self.grip.robot, self._arrival, nxt, ahead)
            self._info["ahead_iterations"] = self.ahead.iterations
            self._info["ahead_cpu_time"] = time.thread_time() - before
        self._info["cpu_time"] = time.thread_time() - start
        return u

    def _control(self, x: np.ndarray, deadline: Deadline) -> np.ndarray:
        nxt = self.target_grasp
        if nxt is None:
            self._info = {"phase": "hold", "retries": self.retries, "horizon": 0}
            return np.zeros(self.grip.robot.nu)
        if self._us is not None and self._us.shape[0] < 1 and not self._plan_now and self._near(x, nxt):
            # The horizon ran out a little short of the capture circle: a short extension.
            self.extensions += 1
            self._extended += 1
            knots = max(int(round(self.settings.extend_time / self.settings.nmpc.dt)), self.settings.min_horizon)
            self._us = None
            u = self._solve(x, nxt, knots, self.settings.nmpc.max_iterations, "extend", deadline)
            self._info["from_ahead"] = False
            return u
        if self._us is None or self._us.shape[0] < 1 or self._plan_now:
            iterations = self.settings.plan_iterations
            self._extended = 0
            if not self._plan_now:  # the horizon ran out without a catch: plan the way back cold
                self.retries += 1
                self._us = None
                self.ahead.forget()
            warm = self._us is not None  # from the plan made ahead
            if not warm:
                if not self._plannable(x):  # a cold plan would be infeasible: not tried
                    return self._recover(x, "fallback: state outside what a plan can keep within the limits")
                iterations = self.settings.nmpc.max_iterations
            self._plan_now = False
            u = self._solve(x, nxt, self.settings.knots, iterations, "plan", deadline)
            self._info["from_ahead"] = warm
            return u
        remaining = self._us.shape[0]
        if remaining < self.settings.min_horizon:
            u = self._us[0]
            self._us = self._us[self.settings.nmpc.shift :]
            self._info = {"phase": "open_loop", "retries": self.retries, "horizon": remaining}
            return u
        return self._solve(x, nxt, remaining, self.settings.tracking_iterations, "track", deadline)

    def _near(self, x: np.ndarray, grasp: int) -> bool:
        """The hand within ``extend_radius`` of ``grasp``, and extensions left for this swing."""
        if self._extended >= self.settings.max_extensions:
            return False
        hand = self.grip.robot.end_effector(x[: self.grip.robot.nq])
        return bool(np.hypot(*(hand - self.grip.target(grasp))) <= self.settings.extend_radius)

    def _solve(self, x: np.ndarray, grasp: int, horizon: int, iterations: int, phase: str, deadline: Deadline) -> np.ndarray:
        # The actuated angles are not wrapped: one turn round is out of the limits (controllers/recovery.py).
        settings = replace(
            self.settings.nmpc,
            horizon=horizon,
            max_iterations=iterations,
            target=tuple(self.grip.target(grasp)),
            obstacles=self.near_obstacles(),
        )
        self.nmpc.settings = settings
        limit_qps(self.nmpc, self.settings.qp_max_iter, self.settings.active_set_max)
        add_arrival(self.nmpc.problem, self.settings.arrival_width, self.settings.nmpc.q_margin, self.settings.recover_deceleration)
        guess = None if self._us is None else self._us
        try:
            plan = self.nmpc.solve(x, guess, deadline=deadline)
            us, status, cost, qps, soft = plan.us, plan.status, plan.cost, plan.iterations, plan.soft_qps
            self._arrival = plan.xs[-1]
        except (SolveFailed, ValueError, FloatingPointError) as failure:  # recorded, never raised
            # A failed plan, or a failed re-solve from a state no plan can keep within the
            # limits: the recovery, and a new plan once one is worth trying; a failed
            # re-solve otherwise: the plan so far.
            if guess is None or not self._plannable(x):
                u = self._recover(x, f"fallback: {str(failure)[:80]}")
                self._info["horizon"] = horizon
                return u
            us, status, cost, qps, soft = guess, f"fallback: {str(failure)[:80]}", math.nan, self.settings.tracking_iterations, 0
        lo, hi = self.nmpc.problem.control_bounds()
        u = np.clip(us[0], lo[: us.shape[1]], hi[: us.shape[1]])
        shift = settings.shift
        self._us = us[shift:] if us.shape[0] > shift else us[:0]
        self._info = {
            "phase": phase, "status": status, "cost": cost, "horizon": horizon, "retries": self.retries,
            "fallback": status.startswith("fallback"), "qps": qps, "soft_qps": soft,
        }  # fmt: skip
        return u

    def near_obstacles(self) -> tuple[Sphere, ...]:
        """The line's spheres within the robot's reach of the grip, in the robot's local frame [m]."""
        return near_obstacles(self.line, self.grip.position, self.grip.robot)

    def _plannable(self, x: np.ndarray) -> bool:
        """A hard-bound plan is worth trying from ``x`` (:func:`~controllers.recovery.plannable`)."""
        s = self.settings
        return plannable(self.grip.robot, x, s.nmpc.q_margin, s.nmpc.v_margin, s.recover_deceleration)

    def _recover(self, x: np.ndarray, status: str) -> np.ndarray:
        """Brake and push back within the limits (:func:`~controllers.recovery.brake_and_return`) while no
        plan can be found; the swing's plan and the next one's are dropped, a new one is planned after."""
        s = self.settings
        self._plan_now, self._us, self._arrival = True, None, None
        self.ahead.forget()
        self._info = {"phase": "recover", "status": status, "cost": math.nan, "horizon": 0, "retries": self.retries,
                      "fallback": True}  # fmt: skip
        return brake_and_return(self.grip.robot, x, s.recover_inset, s.recover_stiffness, s.recover_gain)

    def step_info(self) -> dict[str, Any]:
        """The last call's phase (plan, track, extend, open_loop, recover, hold), status, cost, horizon, retries,
        CPU time [s], its QPs solved in a soft form (``soft_qps``: a clearance slack, ``controllers/clearance.py``),
        the SQP iterations spent so far on the next swing's plan and this call's CPU time on it [s]."""
        return dict(self._info)


__all__ = ["Brachiate", "BrachiateSettings"]
