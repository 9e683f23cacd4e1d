r"""The arrival posture of a swing: the body hanging within a band about straight down at the last knot.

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
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from brachio.exceptions import ParamsError

from .constraints import FixedBounds

if TYPE_CHECKING:  # pragma: no cover
    from .horizon import HorizonProblem
    from .knots import HorizonData

SUPPORT, BODY = 0, 2
"""Indices of θ1 (the support arm's absolute angle) and θ3 (the body's, from the support arm) in the state."""


class ArrivalPosture(FixedBounds):
    r"""The body's absolute angle :math:`\theta_1 + \theta_3` within ``width`` [rad] of straight down, at the last knot.

    Args:
        width: w [rad], in (0, π/2]: the next root then starts at least π/2 − w inside its bounds.
    """

    name = "arrival_posture"
    terminal = True

    def __init__(self, width: float) -> None:
        if isinstance(width, bool) or not isinstance(width, (int, float)) or not 0.0 < width <= math.pi / 2:
            raise ParamsError("arrival_width", width, "must be in (0, π/2] [rad]")
        self.width = float(width)
        self._lower = np.array([-math.pi / 2 - self.width])
        self._upper = np.array([-math.pi / 2 + self.width])
        for bound in (self._lower, self._upper):
            bound.setflags(write=False)

    def fill(self, data: "HorizonData", out: np.ndarray, start: int, jacobians: bool) -> None:
        """The row :math:`\\theta_1 + \\theta_3` at knot N and, with ``jacobians``, its gradient (1 at both, 0 elsewhere)."""
        x = data.xs[-1]
        out[start, 0] = x[SUPPORT] + x[BODY]
        if jacobians:
            out[start, 1:] = 0.0
            out[start, 1 + SUPPORT] = 1.0
            out[start, 1 + BODY] = 1.0


def add_arrival(problem: "HorizonProblem", width: float | None) -> None:
    """Append an :class:`ArrivalPosture` of ``width`` to ``problem``'s constraints (none when ``width`` is None)."""
    if width is not None:
        problem.constraints.append(ArrivalPosture(width))


__all__ = ["ArrivalPosture", "add_arrival"]
