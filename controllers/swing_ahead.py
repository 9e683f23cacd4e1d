r"""The next swing, planned during the current one from the catch it predicts.

A swing's plan is an SQP over the whole swing (N = 50 knots) solved to convergence:
some 10–30 QPs, several times the 20 ms control interval. It cannot be a control call.
But the state it starts from is known, up to the tracking error, long before the catch:
the current swing's plan ends at the next grasp point, and the catch that ends it is an
impact map of that predicted arrival state (:meth:`brachio.impact.FloatingRobot.catch`),
re-rooted at the new grip. :class:`SwingAhead` solves the next swing's horizon from that
predicted state a little at a time: each light control call of the current swing adds one SQP
iteration of it (each warm-started from the last, as the predicted state moves with the
tracking), or, under a deadline, as much as is left of its share of the time budget. At the catch, the first call of
the new swing starts from this plan and only corrects it for the difference between the
predicted and the measured state, in as few iterations as a tracking call.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from brachio.exceptions import SolveFailed
from brachio.impact import FloatingRobot
from brachio.line import Line, Sphere
from brachio.reroot import wrap
from brachio.robot import Robot
from brachio.travel import other_root

from .arrival import add_arrival
from .budget import Deadline
from .nmpc import NMPC, NMPCSettings
from .recovery import swing_guess
from .under_line import HandUnderLine, swing_rows
from .soft import QP_ITERATION_LIMITS
from .solvers import proxsuite_stage

BACKOFF = 4
"""Most calls a failed refinement of the next swing's plan waits before it is tried again."""


def limit_qps(nmpc: NMPC, qp_max_iter: int, active_set_max: int | None = None) -> None:
    """Bound a swing NMPC's QPs: ProxSuite's iteration limit, no closest-feasible search, and
    the dual active-set method's share of them.

    A QP made ill-conditioned by the swing's weights kept ProxSuite busy for minutes at
    its default limits, and its closest-feasible search on an infeasible one ran past a
    minute (seen, ``docs/line.md``): past these it is a failed call, met by the fallback.
    A swing's QPs often have more than the chain's default ten active constraints (the
    torques saturated over a stretch of knots, the hand's terminal rows), and ProxSuite
    solved those in some 40 ms each on this machine, where the dual active-set method
    (``active_set_max`` of them, up to every variable) takes a few ms
    (``docs/line.md``, 2026-12-16 third session). Applied again after each change of
    settings, which may rebuild the solver.
    """
    nmpc.solver.max_iter = qp_max_iter
    active_set = getattr(nmpc.solver, "active_set", None)
    if active_set is not None and active_set_max is not None:
        active_set.max_active = active_set_max
        # Its own guard against cycling, 4·max_active + 8 steps: a cold plan's first QP took
        # 214 steps (up to 84 active), and past 100 ProxSuite called it primal infeasible.
        active_set.max_iter = 4 * active_set_max + 8
    stage = proxsuite_stage(nmpc.solver)
    if stage is not None:
        stage.infeasibility_solving = False
        # What reaches ProxSuite here is what the active-set method gave up on, mostly an
        # infeasible QP: no cold retry with 1500 inner iterations an outer one (a QP of the
        # next swing ran for 128 s CPU that way, seed 1, this session), the soft limits' bounds.
        stage.max_iter_in = QP_ITERATION_LIMITS[1]
        stage.retry_cold = False


def near_obstacles(line: Line, grip: np.ndarray, robot: Robot) -> tuple[Sphere, ...]:
    """The line's spheres within ``robot``'s reach of the world point ``grip`` [m], in the frame rooted there.

    Only these enter a swing's QP, as clearance rows (``NMPCSettings.obstacles``). The reach is the
    support arm's length and the longest link hung from the shoulder (swing arm or body), with the
    capsules' radius: the arms' 2 m alone missed Table 1's 1.5 m body, which went 0.14 m into a
    sphere 2.78 m from the grip (line-spheres seed 0, ``docs/obstacles.md``).
    """
    params = robot.params
    reach = params.links[0].length + max(link.length for link in params.links[1:]) + max(link.radius for link in params.links)
    near = []
    for sphere in line.obstacles:
        centre = np.asarray(sphere.center, dtype=float) - grip
        if np.hypot(*centre) < reach + sphere.radius:
            near.append(Sphere(float(centre[0]), float(centre[1]), sphere.radius))
    return tuple(near)


class SwingAhead:
    """The plan of the swing after the current one, refined between control calls.

    Args:
        line: The line.
        settings: The swing NMPC's settings (horizon, target and obstacles are set here).
        knots: N of a whole swing.
        qp_max_iter: ProxSuite's iteration limit on its QPs.
        active_set_max: Most active constraints the dual active-set method takes (:func:`limit_qps`).
        arrival: The arrival's body band [rad] and deceleration [rad/s²] (:func:`controllers.arrival.add_arrival`), each or None.
        under_line: The hand's bound under the line (:class:`controllers.under_line.HandUnderLine`, the line
            at the predicted grip's height): the first knots left free, the depth [m], its ramp [knots],
            whether the shoulder is bounded too and the depth's window [m] round the grasps (None: everywhere);
            None for no such bound.
        posture: The PD gains (k_p [N·m/rad], k_d [N·m·s/rad]) of the plan's first guess, the actuated joints
            taken to the arms' V at the target (:func:`~controllers.recovery.swing_guess`); None: zero torques.
            A plan that restarts after two failed refinements restarts from zero torques: the posture is an
            ansatz in the actuated joints only, and with the grip swinging its own way it can leave the hand
            over the line, where the first QPs fail (line-irregular seed 8, robot-1).
        under_line_spheres: On a line with spheres, the bound ``under_line`` in the swings with no sphere near
            (:func:`~controllers.under_line.swing_rows`).
        arrival_shoulder: Where the plan has no such bound and passes no sphere, the shoulder under the line
            at its last knot (:class:`~controllers.arrival.ShoulderUnderLine`).

    Attributes:
        grasp: The grasp point the planned swing goes to (the one after the catch), or None.
        us: The plan's torques (knots, nu) [N·m], or None before its first iteration.
        x0: The predicted state after the catch, in the new root's coordinates.
        iterations: SQP iterations spent on this plan so far.
        failures: Refinements of this plan that failed in a row; after one, the next
            ``min(failures, BACKOFF)`` refinements are skipped, and after two the plan restarts
            from zero torques.
        failed, skipped: Failed refinements, and refinements skipped after a failure, in the run.
    """

    def __init__(
        self, line: Line, settings: NMPCSettings, knots: int, qp_max_iter: int, active_set_max: int | None = None,
        arrival: tuple[float | None, float | None] = (None, None), under_line: tuple[int, float, int, bool, float | None] | None = None,
        posture: tuple[float, float] | None = None, under_line_spheres: bool = False, arrival_shoulder: bool = False,
    ) -> None:  # fmt: skip
        self.line, self.settings, self.knots, self.under_line, self.posture = line, settings, knots, under_line, posture
        self.under_line_spheres, self.arrival_shoulder = under_line_spheres, arrival_shoulder
        self.qp_max_iter, self.active_set_max, self.arrival = qp_max_iter, active_set_max, arrival
        self._robots: dict = {}
        self.nmpc: NMPC | None = None
        self._built: int | None = None
        self.failed = self.skipped = 0  # failed refinements, and refinements skipped after one, in the run
        self.forget()

    def forget(self) -> None:
        """Drop the plan (after a miss, or once it has been used)."""
        self.grasp: int | None = None
        self.us: np.ndarray | None = None
        self.x0: np.ndarray | None = None
        self.iterations = 0
        self.failures = 0  # failed refinements in a row
        self._wait = 0  # refinements to skip after a failure
        self._posed = False  # the plan has started from the posture guess

    def _models(self, robot: Robot) -> tuple[FloatingRobot, Robot]:
        """The floating model of ``robot`` (for the impact) and the robot rooted at its other hand."""
        key = id(robot)
        if key not in self._robots:
            self._robots[key] = (FloatingRobot(robot), other_root(robot))
        return self._robots[key]

    def refine(self, robot: Robot, arrival: np.ndarray, catch_grasp: int, deadline: Deadline | None = None) -> None:
        """Spend ``deadline``'s time on the plan of the swing from ``catch_grasp`` to the grasp after it.

        Args:
            robot: The current root's robot.
            arrival: The current plan's predicted state at its arrival (its last knot).
            catch_grasp: The grasp point the current swing goes to.
            deadline: The control call's deadline; nothing is done once it has passed.
                None: one SQP iteration, untimed.
        """
        target_grasp = catch_grasp + 1
        if target_grasp >= self.line.count or (deadline is not None and deadline.expired()):
            return
        if self.grasp != target_grasp:
            self.forget()
            self.grasp = target_grasp
        if self._wait > 0:  # backing off after a failure
            self._wait -= 1
            self.skipped += 1
            return
        floating, other = self._models(robot)
        x0 = floating.catch(arrival[:3], arrival[3:]).x_after
        self.x0 = np.concatenate([wrap(x0[:3]), x0[3:]])
        # The problem depends on the robot and the catch's grasp only: built once for them, not at every call
        # (NMPCSettings compare by identity, and a rebuild cost ~1.7 ms of a refinement's ~7, docs/line.md).
        if self.nmpc is None or self.nmpc.robot is not other or self._built != catch_grasp:
            grip = self.line.point(catch_grasp)
            settings = replace(
                self.settings,
                horizon=self.knots,
                max_iterations=1,  # one SQP iteration a call: ~40 calls of a swing converge it many times over
                target=tuple(self.line.point(target_grasp) - grip),
                obstacles=near_obstacles(self.line, grip, other),
            )
            if self.nmpc is None:
                self.nmpc = NMPC(other, settings)
            else:
                if self.nmpc.robot is not other:
                    self.nmpc.robot = other
                self.nmpc.settings = settings
            limit_qps(self.nmpc, self.qp_max_iter, self.active_set_max)
            self._add_arrival()
        settings = self.nmpc.settings
        if self.us is None and self.posture is not None and not self._posed:
            # The plan's first start; its restarts after failures are from zero torques (docs/line.md, seventh session).
            self._posed = True
            self.us = swing_guess(other, self.x0, settings.target, self.knots, settings.dt, *self.posture)
        try:
            plan = self.nmpc.solve(self.x0, self.us, deadline=deadline, final_check=False)
        except (SolveFailed, ValueError, FloatingPointError):
            # Kept as it was, and tried again after ``failures`` calls (at most BACKOFF): a failed
            # QP costs as much as several solved ones (robot-0 retried one at 36-62 ms a call for a
            # whole swing, docs/line.md fourth session); a second failure in a row restarts it cold.
            self.failures += 1
            self.failed += 1
            self._wait = min(self.failures, BACKOFF)
            if self.failures >= 2:
                self.us = None
            return
        self.failures = 0
        self.us = plan.us
        self.iterations += plan.iterations

    def _add_arrival(self) -> None:
        self._built = self.grasp - 1  # the grasp the problem's rows are placed from (the line's windows)
        width, deceleration = self.arrival
        # The predicted grip is the grasp point itself, on the line; on a line with spheres as Brachiate decides.
        bounded, at_arrival = swing_rows(self.line, self.nmpc.settings.obstacles, self.grasp - 1, self.grasp,
                                         self.under_line is not None, self.under_line_spheres, self.arrival_shoulder)  # fmt: skip
        add_arrival(self.nmpc.problem, width, self.settings.q_margin, deceleration, shoulder=at_arrival)
        if bounded:
            skip, depth, ramp, shoulder, window = self.under_line
            grip = float(self.line.point(self.grasp - 1)[0])  # the catch's grasp point, held in the planned swing
            self.nmpc.problem.constraints.append(
                HandUnderLine.held_at(self.nmpc.robot, self.line, self.grasp - 1, grip, 0.0, skip, depth, ramp, 0, shoulder, window)
            )

    def take(self, grasp: int) -> np.ndarray | None:
        """The plan's torques if it is a plan of the swing to ``grasp`` (then forgotten), else None."""
        us = self.us if self.grasp == grasp else None
        self.forget()
        return us


__all__ = ["SwingAhead", "limit_qps", "near_obstacles"]
