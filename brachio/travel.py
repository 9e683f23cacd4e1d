r"""The hybrid simulation of travel along a line: swing, catch, impact, re-root, swing on.

The plant is always the robot rooted at the hand that holds the line (``docs/design.md``
angles), with that grip's planar world position :math:`g` carried alongside: the world
pose of every body is the local pose translated by :math:`g`, which the same robot on a
base at :math:`g` gives (:meth:`brachio.robot.Robot.with_base`, for the free hand's world
position; the controller gets the robot rooted at the origin and the grip). Two robots are built from
the parameters, one per holding hand (:func:`brachio.reroot.swapped_params`; for Table 1
the same model twice).

Between control calls the torque is held (eq. 18) and the plant integrates RK4
substeps, as :func:`brachio.simulate` does. After each substep the free hand's world
position is compared with the grasp points (all but the held one): when it *enters* the
capture circle of one, the time of entry is located inside the substep by the Illinois
variant of regula falsi on :math:`\|X(s) - X_g\| - r` over the RK4 step length
:math:`s`, to :data:`EVENT_TOLERANCE`. If the hand's speed there is within the
gripper's, the catch happens then (:class:`brachio.impact.FloatingRobot`): the velocity
jumps, the plant is re-rooted at the new grip, the rest of the substep is integrated
on the new root, and the controller is told (``on_grip``) and called at the next
sample. A faster hand is a *miss*: recorded, and the swing goes on.

Actuation convention: joint 2 always turns the swing arm relative to the support arm
and joint 3 the body relative to the support arm, whichever hand holds (the two
shoulder motors are read in the current root's coordinates). The torque held over the
rest of the substep of a catch is mapped by :math:`\tau' = P^T\tau`, the same
generalised force, clipped to the limits.

A failed controller call is the previous torque held and recorded, as in
:func:`brachio.simulate`; only a non-finite state ends the run early.

An optional ``disturbance(t, x) -> τ_ext`` adds external joint torques [N·m] in the
current root's coordinates, held over each sample as in :func:`brachio.simulate`
(pushes, friction the model lacks: :mod:`brachio.robustness`); over the rest of the
substep of a catch it is mapped to the new root as the torque is, :math:`P^T\tau_{ext}`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from .exceptions import ParamsError
from .impact import FloatingRobot
from .line import Gripper, Line
from .params import RobotParams
from .placement import Base
from .reroot import OFFSET, P, swapped_params, wrap
from .robot import Robot
from .simulate import _as_array, _control, _record, _steps
from .trajectory import Trajectory

EVENT_TOLERANCE = 1e-6
"""Width [s] of the bracket of a located catch time."""


@dataclass(frozen=True)
class Grip:
    """Which hand holds which grasp, told to the controller at the start and after each catch.

    Attributes:
        robot: The plant rooted at the holding hand.
        hand: 0 for the hand that is the support hand of ``RobotParams`` (hand A), 1 for the other.
        grasp: Index of the held grasp point on the line.
        position: World planar position (x, y) [m] of the grip.
        line: The line.
    """

    robot: Robot
    hand: int
    grasp: int
    position: np.ndarray
    line: Line

    def local(self, point: np.ndarray) -> np.ndarray:
        """A world planar point [m] in the robot's local frame (the grip at the origin)."""
        return np.asarray(point, dtype=float) - self.position

    def target(self, grasp: int) -> np.ndarray:
        """Grasp point ``grasp`` in the robot's local frame [m]."""
        return self.local(self.line.point(grasp))


def other_root(robot: Robot) -> Robot:
    """The robot rooted at ``robot``'s other hand: ``robot`` itself when the swap maps its parameters to themselves (Table 1)."""
    swapped = swapped_params(robot.params)
    return robot if swapped == robot.params else Robot(swapped)


def start_state(params: RobotParams, line: Line, grasp: int = 1) -> np.ndarray:
    r"""Hanging from ``grasp`` by the support hand, the other hand on ``grasp − 1``, the body straight down, at rest.

    The pose is :func:`hanging_pose` with the hand on the rear grasp point.

    Raises:
        ParamsError: ``grasp`` has no grasp point behind it, or the arms cannot span the spacing.
    """
    if not 1 <= grasp < line.count:
        raise ParamsError("grasp", grasp, f"must be in [1, {line.count - 1}]: a grasp point behind it is needed")
    line.check_reachable(params)
    d = line.grasps[grasp] - line.grasps[grasp - 1]
    return np.concatenate([hanging_pose(params, (-d, 0.0)), np.zeros(3)])


def hanging_pose(params: RobotParams, hand: tuple[float, float] | np.ndarray) -> np.ndarray:
    r"""The angles (θ1, θ2, θ3) [rad], wrapped, with the swing hand at ``hand`` (the grip's frame) [m], the
    shoulder under the line and the body straight down.

    The shoulder is the lower intersection of the circles of radius :math:`l_1` about the grip
    and :math:`l_2` about the hand (the point between them on the chord when the arms cannot
    reach it).
    """
    l1, l2 = params.links[0].length, params.links[1].length
    point = np.asarray(hand, dtype=float)
    d = float(np.hypot(*point))
    along = point / d
    a = (l1**2 - l2**2 + d**2) / (2 * d)  # along the chord from the grip towards the hand
    h = math.sqrt(max(l1**2 - a**2, 0.0))
    base, offset = a * along, h * np.array([-along[1], along[0]])
    shoulder = min(base + offset, base - offset, key=lambda crossing: crossing[1])  # the lower crossing
    theta1 = math.atan2(shoulder[1], shoulder[0])
    arm = point - shoulder
    theta2 = math.atan2(arm[1], arm[0]) - theta1
    theta3 = -math.pi / 2 - theta1
    return (np.array([theta1, theta2, theta3]) + math.pi) % (2 * math.pi) - math.pi


def _locate(f: Callable[[float], float], f0: float, f1: float, h: float) -> float:
    """The root in (0, h] of ``f`` with f(0) = f0 > 0 ≥ f1 = f(h): Illinois regula falsi."""
    a, b, fa, fb = 0.0, h, f0, f1
    side = 0
    while b - a > EVENT_TOLERANCE:
        s = (a * fb - b * fa) / (fb - fa)
        s = min(max(s, a + 0.1 * EVENT_TOLERANCE), b - 0.1 * EVENT_TOLERANCE)
        fs = f(s)
        if fs > 0:
            a, fa = s, fs
            if side == -1:
                fb *= 0.5
            side = -1
        else:
            b, fb = s, fs
            if side == 1:
                fa *= 0.5
            side = 1
    return b


class _Plant:
    """The two roots, the current grip, and the event checks (one travel's mutable state)."""

    def __init__(self, params: RobotParams, line: Line, gripper: Gripper, grasp: int) -> None:
        first = Robot(params)
        second = other_root(first)
        self.robots = (first, second)
        self.floating = (FloatingRobot(first), FloatingRobot(second))
        self.line, self.gripper = line, gripper
        self.grasps = np.asarray(line.grasps)
        self.hand, self.grasp = 0, grasp
        self.position = line.point(grasp)
        self.placed = first.with_base(Base(*self.position))  # the holding robot, hanging at the grip
        self._inside = False
        self._last = (grasp - 1, 0.0)
        self.released: int | None = grasp - 1  # the free hand starts there: not a catch

    @property
    def robot(self) -> Robot:
        return self.robots[self.hand]

    def grip(self) -> Grip:
        return Grip(self.robot, self.hand, self.grasp, self.position.copy(), self.line)

    def capture_gap(self, x: np.ndarray, grasp: int | None = None) -> tuple[int, float]:
        r"""The nearest grasp point other than the held one (or ``grasp``), and the capture gap there.

        The gap :math:`\max(d - r,\ (\|\dot X\| - v_c)\,r / v_c)` is ≤ 0 exactly when the
        gripper holds (distance d within the radius r and speed within v_c), and is
        continuous in the state, so that a root finder can locate the catch.
        """
        robot, gripper = self.robot, self.gripper
        hand = self.placed.end_effector(x[:3])
        if grasp is None:
            distance = np.hypot(self.grasps - hand[0], self.line.y - hand[1])
            distance[self.grasp] = math.inf
            if self.released is not None:
                if distance[self.released] > 2.0 * gripper.capture_radius:
                    self.released = None  # the hand is away from the point it let go
                else:
                    distance[self.released] = math.inf
            grasp = int(np.argmin(distance))
            d = float(distance[grasp])
        else:
            d = float(np.hypot(*(hand - self.line.point(grasp))))
        if d > 2.0 * gripper.capture_radius:  # far off: the speed does not matter
            return grasp, d - gripper.capture_radius
        speed = float(np.linalg.norm(robot.end_effector_velocity(x[:3], x[3:])))
        over = (speed - gripper.capture_speed) * gripper.capture_radius / gripper.capture_speed
        self._inside = self._inside or d <= gripper.capture_radius
        self._last = (grasp, speed)
        return grasp, max(d - gripper.capture_radius, over)

    def left_circle(self, x: np.ndarray, t: float) -> dict[str, Any] | None:
        """A miss when the hand has just left a capture circle it entered too fast, else None."""
        if not self._inside:
            return None
        grasp, speed = self._last
        hand = self.placed.end_effector(x[:3])
        if float(np.hypot(*(hand - self.line.point(grasp)))) <= self.gripper.capture_radius:
            return None
        self._inside = False
        return {"kind": "miss", "grasp": grasp, "hand": 1 - self.hand, "hand_speed": speed, "energy_lost": 0.0,
                "time": t}  # fmt: skip

    def catch(self, x: np.ndarray, grasp: int) -> tuple[np.ndarray, dict[str, Any]]:
        """Impact and re-root at ``grasp``; returns the new local state and the event."""
        hand_position = self.placed.end_effector(x[:3])
        impact = self.floating[self.hand].catch(x[:3], x[3:])
        event = {
            "kind": "catch",
            "grasp": grasp,
            "hand": 1 - self.hand,
            "hand_speed": impact.hand_speed,
            "energy_lost": impact.energy_lost,
            "distance": float(np.hypot(*(hand_position - self.line.point(grasp)))),
        }
        released = self.grasp  # the new free hand leaves it
        self.hand, self.grasp, self.position = 1 - self.hand, grasp, hand_position
        self.placed = self.robots[self.hand].with_base(Base(*hand_position))
        self._inside = False
        self.released = released
        return impact.x_after, event


def travel(
    params: RobotParams,
    line: Line,
    controller: Any,
    duration: float,
    gripper: Gripper | None = None,
    start_grasp: int = 1,
    x0: np.ndarray | None = None,
    dt: float = 0.01,
    control_interval: float = 0.02,
    substeps: int = 4,
    progress: Callable[[int, int], None] | None = None,
    disturbance: Callable[[float, np.ndarray], np.ndarray] | None = None,
) -> Trajectory:
    r"""Simulate ``controller`` travelling along ``line`` for ``duration`` seconds.

    Args:
        params: The robot; the two roots are built from them.
        line: The line and its grasp points.
        controller: Called as ``controller(t, x) -> u`` [N·m] with the local state of the
            current root; ``reset(x0)``, ``step_info()`` and ``on_grip(grip)`` (a
            :class:`Grip`, at the start and after each catch) are called when it has them.
        duration: Simulated time [s].
        gripper: Capture radius and speed (:class:`Gripper` defaults when omitted).
        start_grasp: The grasp held at the start, the other hand on the one behind it.
        x0: Initial local state; :func:`start_state` when omitted.
        dt, control_interval, substeps: As in :func:`brachio.simulate`.
        progress: Optional ``progress(done, total)``, once per sample.
        disturbance: Optional ``disturbance(t, x) -> τ_ext``, joint torques [N·m] of
            shape (3,) in the current root's coordinates, added to the plant and held
            over each sample (module docstring).

    Returns:
        The :class:`Trajectory`: ``q``, ``v`` in the current root's coordinates, ``ee`` and
        ``ee_vel`` the free hand's *world* position and velocity, and per sample ``grip``
        (world (x, y) [m]), ``grasp`` and ``hand``; ``events`` lists each catch and miss
        (time [s], grasp, hand, hand speed [m/s], energy lost [J]).

    Raises:
        ParamsError: A time is not positive or not a multiple of ``dt``, or the line
            cannot be spanned by the arms.
    """
    gripper = Gripper() if gripper is None else gripper
    line.check_reachable(params)
    if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration > 0):
        raise ParamsError("duration", duration, "must be a positive number of seconds")
    hold = _steps("control_interval", control_interval, dt)
    samples = max(int(round(duration / dt)), 1)
    plant = _Plant(params, line, gripper, start_grasp)
    x = start_state(params, line, start_grasp) if x0 is None else np.array(x0, dtype=float).reshape(6)
    h = dt / substeps

    t = dt * np.arange(samples + 1)
    xs, us = np.empty((samples + 1, 6)), np.empty((samples, 2))
    grips, grasps, hands = np.empty((samples + 1, 2)), np.empty(samples + 1, dtype=int), np.empty(samples + 1, dtype=int)
    ee, ee_vel = np.empty((samples + 1, 2)), np.empty((samples + 1, 2))
    events: list[dict[str, Any]] = []
    stats: dict[str, list[Any]] = {}
    control_t: list[float] = []
    status = "ok"

    def record(k: int) -> None:
        robot = plant.robot
        xs[k], grips[k], grasps[k], hands[k] = x, plant.position, plant.grasp, plant.hand
        ee[k] = plant.placed.end_effector(x[:3])
        ee_vel[k] = robot.end_effector_velocity(x[:3], x[3:])

    for name in ("reset", "on_grip"):
        method = getattr(controller, name, None)
        if callable(method):
            method(x.copy() if name == "reset" else plant.grip())
    step_info = getattr(controller, "step_info", None)
    u = np.zeros(2)
    record(0)
    since_call = 0
    for k in range(samples):
        if k == 0 or since_call >= hold:
            u, info = _control(controller, t[k], x, u, step_info)
            clipped = np.clip(u, -plant.robot.tau_max, plant.robot.tau_max)
            info["clipped"] = bool(np.any(clipped != u))
            u = clipped
            _record(stats, info, len(control_t))
            control_t.append(t[k])
            since_call = 0
        us[k] = u
        caught = False
        tau_ext = None if disturbance is None else np.asarray(disturbance(t[k], x), dtype=float)
        for j in range(substeps):
            x, u, event, tau_ext = _substep(plant, x, u, h, t[k] + j * h, tau_ext)
            if event is not None:
                events.append(event)
                if event["kind"] == "catch":
                    caught = True
                    on_grip = getattr(controller, "on_grip", None)
                    if callable(on_grip):
                        on_grip(plant.grip())
        since_call = hold if caught else since_call + 1
        if not np.all(np.isfinite(x)):
            status = f"diverged: non-finite state at t = {t[k + 1]:.3f} s"
            samples = k
            break
        record(k + 1)
        if progress is not None:
            progress(k + 1, len(t) - 1)

    n = samples + 1
    return Trajectory(
        t=t[:n], q=xs[:n, :3].copy(), v=xs[:n, 3:].copy(), u=us[:samples], ee=ee[:n], ee_vel=ee_vel[:n],
        control_t=np.asarray(control_t),
        stats={name: _as_array(values) for name, values in stats.items()},
        status=status,
        meta={
            "dt": dt, "control_interval": control_interval, "substeps": substeps, "duration": float(t[n - 1]),
            "saturate": True, "line": {"y": line.y, "grasps": list(line.grasps)},
            "gripper": {"capture_radius": gripper.capture_radius, "capture_speed": gripper.capture_speed},
            "ee_frame": "world",
        },
        grip=grips[:n].copy(), grasp=grasps[:n].copy(), hand=hands[:n].copy(), events=events,
    )  # fmt: skip


def _substep(plant: _Plant, x: np.ndarray, u: np.ndarray, h: float, t0: float, tau_ext: np.ndarray | None = None):
    """One RK4 substep with event location; returns (x, u, event or None, τ_ext in the root after it)."""
    robot = plant.robot
    grasp, before = plant.capture_gap(x)
    x_new = robot.rk4_step(x, u, h, tau_ext)
    if not np.all(np.isfinite(x_new)):
        return x_new, u, None, tau_ext
    grasp_new, after = plant.capture_gap(x_new)
    if not after <= 0.0 < before:
        return x_new, u, plant.left_circle(x_new, t0 + h), tau_ext

    def gap(s: float) -> float:
        return plant.capture_gap(robot.rk4_step(x, u, s, tau_ext), grasp_new)[1]

    s = _locate(gap, before, after, h)
    x_event = robot.rk4_step(x, u, s, tau_ext)
    x_after, event = plant.catch(x_event, grasp_new)
    event["time"] = t0 + s
    robot = plant.robot
    u_after = np.clip((P.T @ np.concatenate([[0.0], u]))[1:], -robot.tau_max, robot.tau_max)
    tau_after = None if tau_ext is None else P.T @ tau_ext
    if h - s > 0:
        x_after = robot.rk4_step(x_after, u_after, h - s, tau_after)
    return x_after, u_after, event, tau_after


def canonical_poses(trajectory: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """A travel run as the robot rooted at hand A (the parameters' support hand) throughout.

    Where hand B holds, the angles are mapped back (:func:`brachio.reroot.reroot_angles`'s map,
    an involution up to 2π) and hand A is the free hand, at the run's ``ee``.

    Returns:
        The angles [rad], shape (K+1, 3), and hand A's planar world position [m], (K+1, 2).
    """
    q = np.asarray(trajectory.q, dtype=float).copy()
    root = np.asarray(trajectory.grip, dtype=float).copy()
    other = np.asarray(trajectory.hand) == 1
    q[other] = wrap(q[other] @ P.T + OFFSET)  # reroot_angles, for every such sample at once
    root[other] = np.asarray(trajectory.ee, dtype=float)[other]
    return q, root


__all__ = ["EVENT_TOLERANCE", "Grip", "canonical_poses", "hanging_pose", "other_root", "start_state", "travel"]
