r"""Pumping the swing before a sphere: energy for the long swing under it, the arms kept below it.

The grasps either side of a sphere are farther apart than elsewhere (√2 m for Table 1's
robot, ``brachio.sphere_lines``), and after a short swing the robot hangs before the sphere
without the energy for that swing. A swing planned from there (a whole-swing NMPC of one
second) falls short, and the next plan, aimed at the grasp behind the sphere, presses the
swing arm against it: on ``line-spheres`` seed 1 the robot hung so for 25 s
(``docs/obstacles.md``). Once such a swing has failed, the gait pumps instead, a PD law on
the two motors: the swing arm's absolute angle held a little behind straight down, away from
the sphere ahead, and the body swung against the grip's side,

.. math::

    \theta_2^{ref} = -\tfrac{\pi}{2} - s\,\beta - \theta_1, \qquad
    \theta_3^{ref} = -\alpha\,\operatorname{sign}(\theta_1 - \bar\theta_1), \qquad
    \tau = k_p(\theta^{ref}_a - \theta_a) - k_d\dot\theta_a,

with s = ±1 the direction of travel (θ1 measured counter-clockwise from the line, ``docs/design.md``),
k_p and k_d the gait's recovery gains,
and :math:`\bar\theta_1` the middle of the grip's swing, halfway between its last two turns
(straight down, −π/2, until it has turned twice: the body held back moves the swing's middle
ahead of straight down, and a switch at −π/2 then never came). Moving the body back while the
support arm is ahead of the swing's middle and forward while it is behind adds to the grip's
swing at each half period (``tests/test_pump.py``; seed 1 in ``docs/obstacles.md``). Swinging
forward past ``ready`` the body's side is reversed, which takes energy out: the support arm
itself reaches the sphere if it swings forward much past the catch's angle (45° for √2 m;
seed 1, pumped from a swing already large, came to 0.98 cm). The gait plans the swing again
at the first back turn of the grip after a forward turn that reached ``ready`` [rad] from
straight down: the swing then starts with the grip's swing going forward.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from brachio.exceptions import ParamsError
from brachio.robot import Robot


@dataclass(frozen=True)
class Pump:
    """Gains and the end of the pumping (module docstring).

    Attributes:
        body: α [rad], the body's swing relative to the support arm.
        arm_back: β [rad], the swing arm behind straight down.
        ready: The grip's forward turn [rad from straight down] after which the swing is planned again.
        longest: The longest pumping [s] before the swing is planned again in any case.
    """

    body: float = 1.0
    arm_back: float = 0.3
    ready: float = 0.55
    longest: float = 12.0

    def __post_init__(self) -> None:
        for name in ("body", "arm_back", "ready", "longest"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
                raise ParamsError(f"pump.{name}", value, "must be a finite number >= 0")

    def torques(
        self, robot: Robot, x: np.ndarray, direction: float, gains: tuple[float, float], middle: float = -0.5 * math.pi
    ) -> np.ndarray:
        """τ (nu,) [N·m] of the PD law of the module docstring at ``x``, for travel toward ``direction``'s sign,
        with ``gains`` = (k_p [N·m/rad], k_d [N·m·s/rad]) (the gait's, those of its recovery) and the swing's
        middle :math:`\bar\theta_1` = ``middle`` [rad]; not clipped."""
        q, v = x[: robot.nq], x[robot.nq :]
        s = 1.0 if direction >= 0 else -1.0
        side = math.copysign(1.0, q[0] - middle)
        if s * v[0] > 0.0 and s * (q[0] + 0.5 * math.pi) > self.ready:
            side = -side  # swinging forward past ready: the body takes energy out (module docstring)
        reference = np.array([-0.5 * math.pi - s * self.arm_back - q[0], -self.body * side])
        a = robot.actuated
        stiffness, damping = gains
        return stiffness * (reference - q[a]) - damping * v[a]


class PumpTurns:
    """The grip's turns while pumping: when the forward turn has reached ``ready``, the next back turn ends it.

    Attributes:
        front, back: The last forward and back turns of the grip [rad from straight down, forward positive].

    Args:
        pump: The settings.
        direction: The direction of travel (its sign).
    """

    def __init__(self, pump: Pump, direction: float) -> None:
        self.pump = pump
        self.s = 1.0 if direction >= 0 else -1.0
        self.front = -math.inf  # the last forward turn [rad from straight down]
        self.back: float | None = None  # the last back turn [rad from straight down]
        self._last: float | None = None  # the grip's forward speed at the last call
        self.start: float | None = None  # when the pumping began [s]

    def done(self, t: float, x: np.ndarray, nq: int) -> bool:
        """Record the state at time ``t`` [s]; True at a back turn after a forward turn of at least ``ready``,
        or once the pumping has lasted ``longest``."""
        if self.start is None:
            self.start = t
        forward = self.s * (math.remainder(x[0] + 0.5 * math.pi, 2 * math.pi))
        speed = self.s * x[nq]
        last, self._last = self._last, speed
        if last is None:
            return False
        if last > 0.0 >= speed:
            self.front = forward
        back_turn = last < 0.0 <= speed
        if back_turn:
            self.back = forward
        return (back_turn and self.front >= self.pump.ready) or t - self.start >= self.pump.longest


    @property
    def middle(self) -> float:
        """:math:`\bar\theta_1` [rad]: halfway between the last forward and back turns, −π/2 until both are seen."""
        if self.back is None or not math.isfinite(self.front):
            return -0.5 * math.pi
        return -0.5 * math.pi + self.s * 0.5 * (self.front + self.back)


__all__ = ["Pump", "PumpTurns"]
