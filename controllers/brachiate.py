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
intervals): so it is made ahead. During each swing, the light calls (tracking or open
loop, at most ``ahead_max_qps`` QPs of their own, never the swing's first) add one SQP
iteration each to the plan of the next swing from the catch the current plan predicts
(:class:`~controllers.swing_ahead.SwingAhead`), and every call does once the swing's
calls left are fewer than the iterations the plan still lacks; the first call after the
catch starts from it and corrects it in a few iterations. With ``real_time``, every call
after the run's first plan (made at rest, before the robot moves) is held to the NMPC's
time budget, and the next swing's iteration to what is left of its share; without, no
decision reads a clock and a run is reproducible.

When the horizon has run out without a catch the swing is planned again from where the
robot is (it swings back and tries again), for ever, and the retries are counted; such a
cold plan from a moving state starts from the recovery's brake along its own rollout
(:func:`~controllers.recovery.brake_guess`). When no plan can be found (the state outside
the prediction's bounds), the motors brake and push back until one is, and push the links
away from the spheres near (:mod:`~controllers.push_off`). Once a swing past a sphere has
failed, the gait pumps the grip's swing before it plans again (:mod:`~controllers.pump`). Past the last
grasp point the layer brakes the motors (the recovery's brake). Every swing plan keeps the hand under the line, by a
depth mid-swing (``under_line_skip``, ``under_line_depth``: :mod:`controllers.under_line`; not on a
line with spheres), and, as an option, the shoulder with it (``under_line_shoulder``). The arrival keeps
the body in a band about straight down (:mod:`controllers.arrival`); an option (``arrival_margin``)
bounds it only as the next root needs once a converged plan of the swing arrives off the capture
circle, another (``plain_after_failure``) plans a swing's retries without the shoulder's row and that
switch, and another re-plans cold after a failed plan (``replan_after``).
"""

from __future__ import annotations

import math
import time
from dataclasses import replace
from typing import Any

import numpy as np

from brachio.collision import Clearance
from brachio.exceptions import ParamsError, SolveFailed
from brachio.line import Line, Sphere
from brachio.reroot import wrap

from .arrival import SUPPORT, add_arrival
from .brachiate_settings import BrachiateSettings
from .budget import Deadline
from .controller import Controller
from .nmpc import NMPC
from .pump import PumpTurns
from .recovery import brake_and_return, brake_guess, plannable, swing_guess, wrap_passive
from .swing_ahead import SwingAhead, limit_qps, near_obstacles
from .under_line import HandUnderLine, swing_rows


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
        self.ahead = SwingAhead(
            line, s.nmpc, s.knots, s.qp_max_iter, s.active_set_max, (s.arrival_width, s.recover_deceleration),
            None if s.under_line_skip is None else (s.under_line_skip, s.under_line_depth, s.under_line_ramp, s.under_line_shoulder, s.under_line_window),
            (s.recover_stiffness, s.recover_gain) if s.posture_guess else None, s.under_line_spheres, s.arrival_shoulder,
        )
        self._arrival: np.ndarray | None = None  # the current plan's last state
        self._timed = False
        self._moved = False  # no call yet: the first plan starts at rest
        self._failures, self._replan = 0, False  # failed solves in a row; plan cold at the next call
        self._clearance = None  # (robot, spheres, their Clearance) of the recovery's push off the spheres
        self._failed_here, self._turns = False, None  # a swing from this grip ran out or failed; the pumping's turns
        self._failures_here = 0  # the swing's horizons run out and recoveries entered, since the catch
        self._loose = False  # a plan of this swing arrived off the capture circle: the arrival's margin in place of its band

    def reset(self, x0: np.ndarray | None = None) -> None:
        """Forget the swing, the retries and the extensions."""
        self.retries = self.extensions = self._extended = 0
        self._us = None
        self._plan_now = True
        self._arrival, self._timed = None, False
        self._moved = False  # no call yet: the first plan starts at rest
        self._failures, self._replan = 0, False
        self._failed_here, self._turns = False, None
        self._failures_here = 0
        self._loose = False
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
        self._extended = self._failures = 0
        self._plan_now = True
        self._failed_here, self._turns = False, None
        self._failures_here = 0
        self._loose = False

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
        u = self._control(t, x, deadline)
        self._moved = True
        nxt = self.target_grasp
        if self.settings.plan_ahead and nxt is not None and self._arrival is not None and (self._light() or self.settings.real_time):
            ahead = None  # one SQP iteration, whatever it takes: the run does not depend on the clock
            if self.settings.real_time:
                spent = time.thread_time() - start
                ahead = Deadline(self.settings.ahead_share * nmpc.budget - spent, nmpc.budget_clock)
            before = time.thread_time()
            self.ahead.refine(self.grip.robot, self._arrival, nxt, ahead)
            self._info["ahead_iterations"] = self.ahead.iterations
            self._info["ahead_failed"] = self.ahead.failed
            self._info["ahead_cpu_time"] = time.thread_time() - before
        self._info["cpu_time"] = time.thread_time() - start
        return u

    def _light(self) -> bool:
        """Refine the next swing's plan on this call (without ``real_time``): the call's own solve took at
        most ``ahead_max_qps`` QPs and was not the swing's first, or the calls left in the swing are
        too few for the plan's ``ahead_min_iterations`` otherwise (docs/line.md, fourth session)."""
        s = self.settings
        if self._info.get("phase") in ("track", "open_loop") and self._info.get("qps", 0) <= s.ahead_max_qps:
            return True
        owed = s.ahead_min_iterations - self.ahead.iterations
        left = 0 if self._us is None else self._us.shape[0] // max(s.nmpc.shift, 1)
        return owed > 0 and left <= owed

    def _control(self, t: float, x: np.ndarray, deadline: Deadline) -> np.ndarray:
        nxt = self.target_grasp
        if nxt is None:
            # Past the last grasp point: brake the motors and keep their joints within the limits. With zero
            # torques the free arm swung on through its bound (line-spheres seed 3: θ2 to 7.8 rad, docs/line.md
            # seventh session).
            self._info = {"phase": "hold", "retries": self.retries, "horizon": 0}
            s = self.settings
            return brake_and_return(self.grip.robot, x, s.recover_inset, s.recover_stiffness, s.recover_gain)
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
                self._failed_here = True
                self._failures_here += 1
            warm = self._us is not None  # from the plan made ahead
            if not warm:
                if self._pump_now(t, x, nxt):  # a failed swing under a sphere: energy first (controllers/pump.py)
                    return self._pump(x, nxt)
                if not self._plannable(x):  # a cold plan would be infeasible: not tried
                    return self._recover(x, "fallback: state outside what a plan can keep within the limits")
                iterations = self.settings.nmpc.max_iterations
                s = self.settings
                if s.posture_guess and self._moved and self._failures_here == 0:
                    # A swing's first plan from the catch, not made ahead: from the posture, as SwingAhead's.
                    self._us = swing_guess(self.grip.robot, x, self.grip.target(nxt), s.knots, s.nmpc.dt, s.recover_stiffness, s.recover_gain)
                elif s.brake_guess and self._moved:  # the run's first plan, at rest, from zero torques
                    self._us = brake_guess(self.grip.robot, x, s.knots, s.nmpc.dt, s.recover_inset, s.recover_stiffness, s.recover_gain)
            self._plan_now = False
            u = self._solve(x, nxt, self.settings.knots, iterations, "plan", deadline, guess_fallback=warm)
            self._info["from_ahead"] = warm
            return u
        remaining = self._us.shape[0]
        if remaining < self.settings.min_horizon:
            u = self._us[0]
            self._us = self._us[self.settings.nmpc.shift :]
            self._info = {"phase": "open_loop", "retries": self.retries, "horizon": remaining}
            return u
        return self._solve(x, nxt, remaining, self.settings.tracking_iterations, "track", deadline)

    def _pump_now(self, t: float, x: np.ndarray, grasp: int) -> bool:
        """Pump rather than plan: a swing from this grip to ``grasp``, past a sphere, has run out without a catch
        or failed into the recovery, and the grip's swing has not yet turned back after a forward turn of
        ``pump.ready`` (:class:`~controllers.pump.PumpTurns`). The pumping starts only with every link
        farther from the spheres than the push's reach."""
        pump = self.settings.pump
        if pump is None or not self._failed_here:
            return False
        here, there = float(self.grip.position[0]), float(self.line.point(grasp)[0])
        if not self.line.spheres_between(self.grip.grasp, grasp):
            return False
        if self._turns is None:
            if self._nearest(x) < (0.0 if self.settings.push_off is None else self.settings.push_off.reach):
                # A link near or in a sphere: the recovery's push first. Started with the swing arm flying into the
                # sphere, the pump's pull back and the push out held it 0.35 m inside (line-spheres seed 0, docs/obstacles.md).
                return False
            self._turns = PumpTurns(pump, there - here)
        if self._turns.done(t, x, self.grip.robot.nq):
            self._turns = None
            return False
        return True

    def _pump(self, x: np.ndarray, grasp: int) -> np.ndarray:
        """The pumping torques (:class:`~controllers.pump.Pump`) with the push off the spheres, clipped; a plan at the next call."""
        robot = self.grip.robot
        self._plan_now = True
        direction = float(self.line.point(grasp)[0] - self.grip.position[0])
        self._info = {"phase": "pump", "status": "pumping before a sphere", "cost": math.nan, "horizon": 0,
                      "retries": self.retries, "fallback": False}  # fmt: skip
        s = self.settings
        pump = s.pump.torques(robot, x, direction, (s.recover_stiffness, s.recover_gain), self._turns.middle)
        return np.clip(pump + self._push(robot, x), -robot.tau_max, robot.tau_max)

    def _near_clearance(self) -> Clearance | None:
        """The :class:`~brachio.collision.Clearance` of the grip's robot to the spheres near, None without any."""
        spheres = self.near_obstacles()
        if not spheres:
            return None
        robot = self.grip.robot  # kept with it: an id() key could name a new robot at a freed one's address
        if self._clearance is None or self._clearance[0] is not robot or self._clearance[1] != spheres:
            self._clearance = (robot, spheres, Clearance(robot, spheres))
        return self._clearance[2]

    def _nearest(self, x: np.ndarray) -> float:
        """The smallest clearance [m] of any link to a sphere near at ``x``; inf without any."""
        clearance = self._near_clearance()
        return math.inf if clearance is None else float(clearance.distances(x[: self.grip.robot.nq]).min())

    def _push(self, robot, x: np.ndarray) -> np.ndarray:
        """The push off the spheres near (:class:`~controllers.push_off.PushOff`), zero without one."""
        clearance = self._near_clearance()
        if self.settings.push_off is None or clearance is None:
            return np.zeros(robot.nu)
        return self.settings.push_off.torques(robot, clearance, x)

    def _near(self, x: np.ndarray, grasp: int) -> bool:
        """The hand within ``extend_radius`` of ``grasp``, and extensions left for this swing."""
        if self._extended >= self.settings.max_extensions:
            return False
        hand = self.grip.robot.end_effector(x[: self.grip.robot.nq])
        return bool(np.hypot(*(hand - self.grip.target(grasp))) <= self.settings.extend_radius)

    def _solve(
        self, x: np.ndarray, grasp: int, horizon: int, iterations: int, phase: str, deadline: Deadline, guess_fallback: bool = True
    ) -> np.ndarray:
        """One NMPC solve over ``horizon`` knots from ``x``; a failure is met by the guess (``guess_fallback``,
        when there is one and the state is plannable) or by the recovery."""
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
        s = self.settings
        # The band about straight down, or, once a plan of this swing has arrived off the capture circle, the margin
        # off the swing arm in its place (docs/line.md, sixth session).
        plain = s.plain_after_failure and self._failures_here >= s.plain_after
        width, body = (None, s.arrival_margin) if self._loose and not plain else (s.arrival_width, None)
        # The line's height in the grip's frame (the grip is up to the capture radius off it). Not on a line with
        # spheres: with their clearances the bound took line-sphere's hand 0.48 m into its sphere, and off only
        # near them it cost line-spheres seed 0 its limits (docs/line.md, fifth session); there, the shoulder under
        # the line at the arrival only (arrival_shoulder).
        bounded, shoulder = swing_rows(self.line, settings.obstacles, self.grip.grasp, grasp, s.under_line_skip is not None,
                                       s.under_line_spheres, s.arrival_shoulder and not plain)  # fmt: skip
        add_arrival(self.nmpc.problem, width, s.nmpc.q_margin, s.recover_deceleration, body, shoulder)
        if bounded:
            # The depth's ramps in the swing's knots; none in an extension past the arrival.
            depth, elapsed = (0.0, 0) if phase == "extend" else (s.under_line_depth, max(s.knots - horizon, 0))
            height = self.line.y - float(self.grip.position[1])
            self.nmpc.problem.constraints.append(HandUnderLine.held_at(
                self.grip.robot, self.line, self.grip.grasp, float(self.grip.position[0]), height, s.under_line_skip, depth,
                s.under_line_ramp, elapsed, s.under_line_shoulder and not plain, s.under_line_window))  # fmt: skip
        guess = None if self._us is None else self._us
        try:
            plan = self.nmpc.solve(x, guess, deadline=deadline, final_check=False)
            us, status, cost, qps, soft = plan.us, plan.status, plan.cost, plan.iterations, plan.soft_qps
            self._arrival = plan.xs[-1]
            # A converged plan that arrives off the capture circle, not one still on its way (a first plan made ahead).
            if s.arrival_margin is not None and status == "converged" and np.hypot(*(plan.X[-1] - settings.target)) > s.arrival_miss:
                self._loose = True
        except (SolveFailed, ValueError, FloatingPointError) as failure:  # recorded, never raised
            # A failed plan, or a failed re-solve from a state no plan can keep within the
            # limits: the recovery, and a new plan once one is worth trying; a failed
            # re-solve otherwise: the plan so far.
            if guess is None or not guess_fallback or not self._plannable(x):
                u = self._recover(x, f"fallback: {str(failure)[:80]}")
                self._info["horizon"] = horizon
                return u
            us, status, cost, qps, soft = guess, f"fallback: {str(failure)[:80]}", math.nan, self.settings.tracking_iterations, 0
            self._failures += 1
            if self.settings.replan_after is not None and (phase == "plan" or self._failures >= self.settings.replan_after):
                # The plan made ahead does not fit the measured catch, or the tracking has failed
                # replan_after times in a row: this call applies the plan so far, the next plans
                # the swing cold from the state (seed 1 tracked a failed plan for 0.5 s, then
                # missed: docs/line.md fourth session).
                self._replan = True
        else:
            self._failures = 0
        lo, hi = self.nmpc.problem.control_bounds()
        u = np.clip(us[0], lo[: us.shape[1]], hi[: us.shape[1]])
        shift = settings.shift
        self._us = us[shift:] if us.shape[0] > shift else us[:0]
        if self._replan:
            self._replan, self._failures = False, 0
            self._plan_now, self._us, self._arrival = True, None, None
            self.ahead.forget()
        self._info = {
            "phase": phase, "status": status, "cost": cost, "horizon": horizon, "retries": self.retries,
            "fallback": status.startswith("fallback"), "qps": qps, "soft_qps": soft,
        }  # fmt: skip
        return u

    def near_obstacles(self) -> tuple[Sphere, ...]:
        """The line's spheres within the robot's reach of the grip, in the robot's local frame [m]."""
        return near_obstacles(self.line, self.grip.position, self.grip.robot)

    def _plannable(self, x: np.ndarray) -> bool:
        """A hard-bound plan is worth trying from ``x`` (:func:`~controllers.recovery.plannable`), and the
        shoulder is not over the line behind the grip with the support arm falling back (θ1 > π/2 and θ̇1 > 0,
        θ1 wrapped): from there the passive arm falls to its bound θ1 = π and every plan fails, each at its
        iteration limit (line-spheres seed 8: 23 such calls of up to 15 s CPU, docs/obstacles.md)."""
        s = self.settings
        if x[SUPPORT] > 0.5 * np.pi and x[self.grip.robot.nq + SUPPORT] > 0.0:
            return False
        return plannable(self.grip.robot, x, s.nmpc.q_margin, s.nmpc.v_margin, s.recover_deceleration)

    def _recover(self, x: np.ndarray, status: str) -> np.ndarray:
        """Brake and push back within the limits (:func:`~controllers.recovery.brake_and_return`) while no
        plan can be found; the swing's plan and the next one's are dropped, a new one is planned after."""
        s = self.settings
        self._plan_now, self._us, self._arrival = True, None, None
        self._failed_here = True  # a swing from this grip has failed: past a sphere, pump before the next plan
        self._failures_here += self._info.get("phase") != "recover"  # a recovery entered
        self.ahead.forget()
        self._info = {"phase": "recover", "status": status, "cost": math.nan, "horizon": 0, "retries": self.retries,
                      "fallback": True}  # fmt: skip
        robot = self.grip.robot
        u = brake_and_return(robot, x, s.recover_inset, s.recover_stiffness, s.recover_gain)
        # A braked arm is carried into a sphere by the passive grip's swing (controllers/push_off.py).
        return np.clip(u + self._push(robot, x), -robot.tau_max, robot.tau_max)

    def step_info(self) -> dict[str, Any]:
        """The last call's phase (plan, track, extend, open_loop, recover, pump, hold), status, cost, horizon, retries,
        CPU time [s], its QPs solved in a soft form (``soft_qps``: a clearance slack, ``controllers/clearance.py``),
        the SQP iterations spent so far on the next swing's plan and this call's CPU time on it [s]."""
        return dict(self._info)


__all__ = ["Brachiate", "BrachiateSettings"]
