r"""The arrival of a swing: the body within a band about straight down, every motor's joint able to stop.

A swing's plan ends at the catch, and the catch re-roots the robot at the new grip
(:mod:`brachio.reroot`): the body's angle in the new root is
:math:`\theta_3' = \theta_3 - \theta_2 - \pi` (wrapped), the body measured from the old
swing arm. A plan that keeps :math:`|\theta_i| \le \pi` in its own root can still arrive
with the body raised along the swing arm, :math:`\theta_3 \approx \theta_2`; the next
root then starts on its angle bound :math:`\theta_3' = \pm\pi`, from where no plan is
feasible (line-irregular seed 1, ``docs/line.md`` third session). So the swing's last
knot bounds the body's absolute angle :math:`\beta = \theta_1 + \theta_3` [rad]:

.. math::

    -\tfrac{\pi}{2} - w \le \theta_1 + \theta_3 \le -\tfrac{\pi}{2} + w .

At the arrival the swing arm points up from the shoulder to the grasp point, at an
absolute angle :math:`\alpha = \theta_1 + \theta_2 \in (0, \pi)`, and
:math:`\theta_3' = \beta - \alpha - \pi` (mod 2π) then lies in
:math:`(-\tfrac{\pi}{2} - w, \tfrac{\pi}{2} + w)`: at least :math:`\tfrac{\pi}{2} - w`
inside the next root's bounds.

A body still turning fast at the arrival turns on past its bound when the catch does not
come (line-irregular seed 3: θ3 = −2.6 rad at −11 rad/s at the last knot, −4.9 rad
after). So the last knot also asks each actuated joint to be able to stop within its
bounds at a deceleration a [rad/s²] (:class:`StoppableArrival`, the test of
:func:`controllers.recovery.plannable` made a constraint):

.. math::

    \theta_{min} + m \le \theta_i + \frac{\dot\theta_i|\dot\theta_i|}{2a} \le \theta_{max} - m .

The band about straight down holds for any :math:`\alpha \in (0, \pi)`, and so asks more than the
next root needs: what it needs is :math:`|\theta_3'| \le \pi - m` itself. With
:math:`\delta = \theta_3 - \theta_2 = \beta - \alpha \in (-2\pi, 2\pi)`, the wrap of
:math:`\delta - \pi` is :math:`\delta - \pi` for :math:`\delta \ge 0` and :math:`\delta + \pi`
below, so

.. math::

    |\theta_3'| \le \pi - m \iff m \le |\theta_3 - \theta_2| \le 2\pi - m ,

the body at least :math:`m` off the swing arm, whatever the arrival's :math:`\alpha`
(:class:`BodyOffSwingArm`). Bounded by the band (w = 1.3), line-irregular seed 4's swing to
grasp 20 with the shoulder kept under the line came to rest with the band's row binding, its hand
2.5 cm from the grasp point, outside the 2 cm capture circle; re-solved without the band, the same
plan ends 0.6 cm from it (``docs/line.md``, sixth session).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from brachio.exceptions import ParamsError
from brachio.robot import Robot

from .constraints import FixedBounds

if TYPE_CHECKING:  # pragma: no cover
    from .horizon import HorizonProblem
    from .knots import HorizonData

SUPPORT, SWING, BODY = 0, 1, 2
"""Indices of θ1 (the support arm's absolute angle), θ2 (the swing arm's) and θ3 (the body's, both from the support arm) in the state."""


def _quarter_turn(name: str, value) -> float:
    """``value`` [rad] as a float in (0, π/2]; a :class:`ParamsError` naming ``name`` otherwise."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 < value <= math.pi / 2:
        raise ParamsError(name, value, "must be in (0, π/2] [rad]")
    return float(value)


def _read_only(lower: float, upper: float) -> tuple[np.ndarray, np.ndarray]:
    """One row's bounds as read-only arrays of one entry each."""
    bounds = np.array([lower]), np.array([upper])
    for bound in bounds:
        bound.setflags(write=False)
    return bounds


class ArrivalPosture(FixedBounds):
    r"""The body's absolute angle :math:`\theta_1 + \theta_3` within ``width`` [rad] of straight down, at the last knot.

    Args:
        width: w [rad], in (0, π/2]: the next root then starts at least π/2 − w inside its bounds.
    """

    name = "arrival_posture"
    terminal = True

    def __init__(self, width: float) -> None:
        self.width = _quarter_turn("arrival_width", width)
        self._lower, self._upper = _read_only(-math.pi / 2 - self.width, -math.pi / 2 + self.width)

    def fill(self, data: "HorizonData", out: np.ndarray, start: int, jacobians: bool) -> None:
        r"""The row :math:`\theta_1 + \theta_3` at knot N and, with ``jacobians``, its gradient (1 at both, 0 elsewhere)."""
        x = data.xs[-1]
        out[start, 0] = x[SUPPORT] + x[BODY]
        if jacobians:
            out[start, 1:] = 0.0
            out[start, 1 + SUPPORT] = 1.0
            out[start, 1 + BODY] = 1.0


class BodyOffSwingArm(FixedBounds):
    r"""The body at least ``margin`` [rad] off the swing arm at the last knot, :math:`m \le |\theta_3 - \theta_2| \le 2\pi - m`:
    the next root's body angle :math:`\theta_3'` within :math:`\pi - m` (module docstring).

    Args:
        margin: m [rad], in (0, π/2].
    """

    name = "arrival_body"
    terminal = True

    def __init__(self, margin: float) -> None:
        self.margin = _quarter_turn("arrival_margin", margin)
        self._lower, self._upper = _read_only(self.margin, 2.0 * math.pi - self.margin)

    def fill(self, data: "HorizonData", out: np.ndarray, start: int, jacobians: bool) -> None:
        r"""The row :math:`|\theta_3 - \theta_2|` at knot N and, with ``jacobians``, its gradient ±(−1 at θ2, 1 at θ3),
        the sign of :math:`\theta_3 - \theta_2` (the row is smooth where it is within its bounds)."""
        x = data.xs[-1]
        delta = x[BODY] - x[SWING]
        out[start, 0] = abs(delta)
        if jacobians:
            sign = 1.0 if delta >= 0.0 else -1.0
            out[start, 1:] = 0.0
            out[start, 1 + SWING] = -sign
            out[start, 1 + BODY] = sign


class ShoulderUnderLine(FixedBounds):
    r"""The shoulder under the line at the last knot, :math:`-\pi \le \theta_1 \le 0`: the support arm below
    the grip (on the line), so that the catch leaves the next root's support arm below it too (its grip on
    the line at the same height). The under-line rows (:mod:`controllers.under_line`) bound the shoulder at
    every knot; this is the arrival's share of them, for a line with spheres, where those rows are off.
    """

    name = "arrival_shoulder"
    terminal = True

    def __init__(self) -> None:
        self._lower, self._upper = _read_only(-math.pi, 0.0)

    def fill(self, data: "HorizonData", out: np.ndarray, start: int, jacobians: bool) -> None:
        """The row θ1 at knot N and, with ``jacobians``, its gradient (1 at θ1)."""
        out[start, 0] = data.xs[-1][SUPPORT]
        if jacobians:
            out[start, 1:] = 0.0
            out[start, 1 + SUPPORT] = 1.0


class StoppableArrival(FixedBounds):
    r"""Each actuated joint able to stop within its bounds less ``margin`` at ``deceleration``, at the last knot.

    Args:
        robot: The horizon's robot (its actuated joints and angle bounds).
        margin: m [rad], ≥ 0.
        deceleration: a [rad/s²], > 0.
    """

    name = "stoppable_arrival"
    terminal = True

    def __init__(self, robot: Robot, margin: float, deceleration: float) -> None:
        if not (isinstance(deceleration, (int, float)) and math.isfinite(deceleration) and deceleration > 0):
            raise ParamsError("deceleration", deceleration, "must be > 0 [rad/s²]")
        self.joints = np.asarray(robot.actuated, dtype=int)
        self.nq = robot.nq
        self.deceleration = float(deceleration)
        self._lower = robot.q_lower[self.joints] + margin
        self._upper = robot.q_upper[self.joints] - margin
        for bound in (self._lower, self._upper):
            bound.setflags(write=False)

    def fill(self, data: "HorizonData", out: np.ndarray, start: int, jacobians: bool) -> None:
        r"""The rows :math:`\theta_i + \dot\theta_i|\dot\theta_i|/(2a)` at knot N and their gradients (1 and |θ̇_i|/a)."""
        x = data.xs[-1]
        q, v = x[self.joints], x[self.nq + self.joints]
        rows = out[start : start + self.joints.size]
        rows[:, 0] = q + v * np.abs(v) / (2.0 * self.deceleration)
        if jacobians:
            rows[:, 1:] = 0.0
            index = np.arange(self.joints.size)
            rows[index, 1 + self.joints] = 1.0
            rows[index, 1 + self.nq + self.joints] = np.abs(v) / self.deceleration


def add_arrival(
    problem: "HorizonProblem", width: float | None, margin: float = 0.0, deceleration: float | None = None,
    body_margin: float | None = None, shoulder: bool = False,
) -> None:  # fmt: skip
    """Append the arrival's constraints to ``problem``'s: an :class:`ArrivalPosture` of ``width``
    (none when None), a :class:`BodyOffSwingArm` of ``body_margin`` (none when None), a
    :class:`ShoulderUnderLine` with ``shoulder`` and a :class:`StoppableArrival` at ``deceleration``
    (none when None)."""
    if width is not None:
        problem.constraints.append(ArrivalPosture(width))
    if body_margin is not None:
        problem.constraints.append(BodyOffSwingArm(body_margin))
    if shoulder:
        problem.constraints.append(ShoulderUnderLine())
    if deceleration is not None:
        problem.constraints.append(StoppableArrival(problem.robot, margin, deceleration))


__all__ = ["ArrivalPosture", "BodyOffSwingArm", "ShoulderUnderLine", "StoppableArrival", "add_arrival"]
