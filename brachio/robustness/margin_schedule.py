r"""A joint angle margin that changes with time: wide while disturbances may come, narrow at the end.

The reach pose has the swing arm folded on its limit (:math:`\theta_2 = -\pi`,
``docs/design.md``), so an NMPC whose angle bounds are tightened by a constant small
margin holds :math:`\theta_2` a few mrad from the limit for most of the task, and a push
or torque noise carries it past. :class:`ScheduledMargin` tightens the NMPC's joint angle
bounds by

.. math::

    m(t) = \begin{cases}
        m_{hold} & t \le t_r \\
        m_{hold} + (m_{end} - m_{hold})\,\dfrac{t - t_r}{t_f - t_r} & t_r < t < t_f \\
        m_{end} & t \ge t_f
    \end{cases}

at the control call of time :math:`t` [s] (the same bound at every knot of that call's
horizon): the arm stays :math:`m_{hold}` off the limit until the release time
:math:`t_r`, after which no more disturbances are expected, and folds between
:math:`t_r` and :math:`t_f`. It replaces the NMPC problem's
:class:`~brachio.controllers.constraints.JointPositionLimit` term before the call (the
problem owns its terms, :meth:`~brachio.controllers.horizon.HorizonProblem.replace_term`),
only when the margin has changed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from brachio.controllers.constraints import JointPositionLimit
from brachio.controllers.wrapper import ControllerWrapper
from brachio.exceptions import ParamsError


def _nonnegative(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and value >= 0):
        raise ParamsError(name, value, "must be a finite number >= 0")
    return float(value)


@dataclass(frozen=True)
class MarginSchedule:
    """The margin :math:`m(t)` of the joint angle bounds.

    Attributes:
        hold: :math:`m_{hold}` [rad], the margin until ``release``.
        end: :math:`m_{end}` [rad], the margin from ``fold`` on.
        release: :math:`t_r` [s], when the margin starts to narrow.
        fold: :math:`t_f` [s] ≥ ``release``, when it reaches ``end``.
        joints: Indices of the joints whose bounds follow :math:`m(t)`; the others keep
            the floor (:class:`ScheduledMargin`). None: every joint.
    """

    hold: float
    end: float
    release: float
    fold: float
    joints: tuple[int, ...] | None = None

    def __post_init__(self) -> None:
        for name in ("hold", "end", "release", "fold"):
            _nonnegative(name, getattr(self, name))
        if self.fold < self.release:
            raise ParamsError("fold", self.fold, f"must be >= release = {self.release} [s]")
        if self.joints is not None and not (
            isinstance(self.joints, tuple) and self.joints
            and all(isinstance(j, int) and not isinstance(j, bool) and j >= 0 for j in self.joints)
        ):  # fmt: skip
            raise ParamsError("joints", self.joints, "must be None or a non-empty tuple of joint indices >= 0")

    def margin(self, t: float) -> float:
        """:math:`m(t)` [rad] at time ``t`` [s]."""
        if t <= self.release:
            return float(self.hold)
        if t >= self.fold:
            return float(self.end)
        return float(self.hold + (self.end - self.hold) * (t - self.release) / (self.fold - self.release))


class ScheduledMargin(ControllerWrapper):
    """An NMPC whose joint angle bounds are tightened by ``schedule.margin(t)`` at the call of time t.

    Args:
        inner: The NMPC (anything with ``problem`` and ``robot``, the problem holding
            one :class:`JointPositionLimit`).
        schedule: The margin's schedule.
        floor: Least margin [rad] (the preset's own ``q_margin``): the bound is
            tightened by ``max(floor, schedule.margin(t))``.
    """

    def __init__(self, inner: Any, schedule: MarginSchedule, floor: float = 0.0) -> None:
        super().__init__(inner)
        if not isinstance(schedule, MarginSchedule):
            raise ParamsError("schedule", schedule, "must be a MarginSchedule")
        self.schedule = schedule
        self.floor = _nonnegative("floor", floor)
        if not any(isinstance(term, JointPositionLimit) for term in inner.problem.constraints):
            raise ParamsError("inner", type(inner).__name__, "has no joint angle bounds to tighten")
        nq = inner.robot.nq
        if schedule.joints is not None and max(schedule.joints) >= nq:
            raise ParamsError("joints", schedule.joints, f"must be indices of the robot's {nq} joints")
        self.margin = math.nan  # the margin of the bound now in the problem [rad]

    def margin_at(self, t: float) -> float:
        """The margin [rad] of the call at time ``t`` [s]."""
        return max(self.floor, self.schedule.margin(t))

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        margin = self.margin_at(t)
        if margin != self.margin:
            problem, robot = self.inner.problem, self.inner.robot
            margins = np.full(robot.nq, margin)
            if self.schedule.joints is not None:
                margins[:] = self.floor
                margins[list(self.schedule.joints)] = margin
            old = next(term for term in problem.constraints if isinstance(term, JointPositionLimit))
            problem.replace_term(old, JointPositionLimit(robot.q_lower + margins, robot.q_upper - margins))
            self.margin = margin
        return super().__call__(t, x)


__all__ = ["MarginSchedule", "ScheduledMargin"]
