r"""Pushes: Gaussian torque pulses on the joints and a horizontal push on the body.

A pulse of amplitude :math:`A`, width :math:`\sigma` [s] and centre :math:`t_0` is
:math:`A\exp(-(t - t_0)^2 / 2\sigma^2)`; its impulse is :math:`A\sigma\sqrt{2\pi}`.
:func:`brachio.simulate` holds a disturbance over each sample :math:`[t, t + \Delta t)`,
so :class:`PulseTrain` returns each pulse's exact mean over the sample (by the error
function), and the impulse the plant receives is exactly the pulse's.

The horizontal push acts at the body's centre of mass: a force :math:`F` [N] along the
line becomes the joint torques :math:`J_x(\theta)^T F`, :math:`J_x` the row of the
point's Jacobian along x (:func:`body_push_jacobian`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from brachio.exceptions import ParamsError
from brachio.robot import Robot

from .departures import Departure, Disturbance

BODY_JOINT = 3
"""Pinocchio joint id of the body (joint 3, the second shoulder joint)."""


@dataclass(frozen=True)
class Pulse:
    """One Gaussian pulse: ``amplitude`` [N·m or N], ``width`` σ [s], ``time`` t0 [s]."""

    time: float
    width: float
    amplitude: float

    def mean_over(self, t: float, dt: float) -> float:
        r"""Mean of the pulse over :math:`[t, t + \Delta t)`."""
        s = self.width * math.sqrt(2.0)
        area = self.amplitude * self.width * math.sqrt(math.pi / 2.0) * (
            math.erf((t + dt - self.time) / s) - math.erf((t - self.time) / s)
        )
        return area / dt

    @property
    def impulse(self) -> float:
        r""":math:`A\sigma\sqrt{2\pi}` [N·m·s or N·s]."""
        return self.amplitude * self.width * math.sqrt(2.0 * math.pi)


def body_push_jacobian(robot: Robot, q: np.ndarray) -> np.ndarray:
    r"""Row :math:`J_x` (nv,) of the Jacobian of the body's centre of mass along the line [m/rad].

    :math:`v_p = v_o + \omega \times r` for the point at :math:`r` from the joint's origin,
    both in world axes (Pinocchio's LOCAL_WORLD_ALIGNED joint Jacobian).
    """
    model, data = robot.model, robot.data
    pin.computeJointJacobians(model, data, q)
    J = pin.getJointJacobian(model, data, BODY_JOINT, pin.LOCAL_WORLD_ALIGNED)
    r = data.oMi[BODY_JOINT].rotation @ model.inertias[BODY_JOINT].lever
    linear = J[:3] - pin.skew(r) @ J[3:]
    return robot.plane[0] @ linear


class PulseTrain:
    """The disturbance ``τ_ext(t, x)`` of joint pulses and body pushes, for :func:`brachio.simulate`.

    Args:
        robot: The plant (for the body's Jacobian).
        joint_pulses: Per joint, its pulses [N·m].
        body_pulses: Horizontal pushes on the body [N].
        dt: The sample over which each value is held [s].
    """

    def __init__(self, robot: Robot, joint_pulses: list[list[Pulse]], body_pulses: list[Pulse], dt: float) -> None:
        self.robot = robot
        self.joint_pulses = joint_pulses
        self.body_pulses = body_pulses
        self.dt = dt

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        tau = np.array([sum(p.mean_over(t, self.dt) for p in pulses) for pulses in self.joint_pulses])
        force = sum(p.mean_over(t, self.dt) for p in self.body_pulses)
        if force != 0.0:
            tau += body_push_jacobian(self.robot, x[: self.robot.nq]) * force
        return tau


@dataclass(frozen=True)
class Pushes(Departure):
    """Random pushes: ``per_joint`` torque pulses on every joint, and one horizontal push on the body.

    Pulse centres lie in ``window`` [s], those of a joint at least ``spacing`` apart;
    widths are drawn uniformly in ``widths`` [s], amplitudes in ``amplitudes``
    [N·m] (the body's push in the same range, in [N]) with a random sign.

    Attributes:
        window: (first, last) time of a pulse centre [s].
        per_joint: Pulses per joint.
        spacing: Least time between two pulses of a joint [s].
        widths: (low, high) of σ [s].
        amplitudes: (low, high) of :math:`|A|` [N·m] or [N].
    """

    window: tuple[float, float] = (0.5, 3.5)
    per_joint: int = 3
    spacing: float = 1.0
    widths: tuple[float, float] = (0.05, 0.1)
    amplitudes: tuple[float, float] = (2.5, 25.0)

    def __post_init__(self) -> None:
        for name in ("window", "widths", "amplitudes"):
            low, high = getattr(self, name)
            if not (math.isfinite(low) and math.isfinite(high) and 0 <= low <= high):
                raise ParamsError(name, getattr(self, name), "must be (low, high) with 0 <= low <= high")
        if not (isinstance(self.per_joint, int) and self.per_joint >= 0):
            raise ParamsError("per_joint", self.per_joint, "must be an integer >= 0")
        span = self.window[1] - self.window[0]
        if self.per_joint > 1 and (self.per_joint - 1) * self.spacing > span:
            raise ParamsError(
                "spacing", self.spacing, f"{self.per_joint} pulses do not fit {self.window} [s] this far apart"
            )

    def draw(self, rng: np.random.Generator, size: int) -> tuple[list[list[Pulse]], list[Pulse]]:
        """Pulses for each of ``size`` joints, and the body's push."""
        joints = [self._pulses(rng, self.per_joint, self.spacing) for _ in range(size)]
        return joints, self._pulses(rng, 1, 0.0)

    def _pulses(self, rng: np.random.Generator, count: int, spacing: float) -> list[Pulse]:
        # Sorted uniform draws in the window shrunk by the gaps, then the gaps put back:
        # times at least `spacing` apart, uniform over all such sets.
        free = self.window[1] - self.window[0] - (count - 1) * spacing
        times = self.window[0] + np.sort(rng.uniform(0.0, free, count)) + spacing * np.arange(count)
        return [
            Pulse(float(t), float(rng.uniform(*self.widths)), float(rng.choice((-1.0, 1.0)) * rng.uniform(*self.amplitudes)))
            for t in times
        ]

    def disturbance(self, robot: Robot, rng: np.random.Generator, dt: float) -> Disturbance:
        joints, body = self.draw(rng, robot.nv)
        return PulseTrain(robot, joints, body, dt)


__all__ = ["BODY_JOINT", "Pulse", "PulseTrain", "Pushes", "body_push_jacobian"]
