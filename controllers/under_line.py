r"""The swing hand stays under the line: its height at most the line's, at every knot but the first few.

The line is a cable at the grip's height (:math:`y = 0` in the frame rooted at the
grip). A swing plan that takes the free hand over it crosses the cable, which the
hybrid model does not see: the hand then passes the grasp points beyond the target at
speed (recorded as misses) and the plan is a whirl of the arms round the shoulder. From
a catch near rest before a short spacing, the whole-swing SQP from zero torques found
such a whirl, the hand 0.56 m over the line at 18.5 rad/s (line-irregular seed 1,
``docs/line.md`` fourth session). So the swing's knots :math:`j > s` bound the hand's
height :math:`y_j` [m], as a clearance below the line :math:`h`:

.. math::

    h - y_j \ge 0, \qquad j = s + 1, \dots, N .

The first :math:`s` knots are left free: the hand starts on the line (the grasp it
lets go), and a tracking call's first knots are too close to change. Their rows are
written as the constant 1 with zero gradient, always inside the bound, so that the row
count does not depend on the horizon.

The rows are hard. Softened where the linearisation point violates them, as the spheres'
clearances are, the softened QPs took some 100 ms each on line-regular (the next swing's
plan from zero torques has the hand over the line), call p99 12.7 → 103 ms (fourth
session). A swing's first QP that the rows make infeasible is met by a cold plan at
the next call (:class:`controllers.brachiate.Brachiate`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from brachio.exceptions import ParamsError

from .constraints import FixedBounds

if TYPE_CHECKING:  # pragma: no cover
    from .knots import HorizonData

HEIGHT = 1
"""Index of the hand's height y in its position (x, y)."""


class HandUnderLine(FixedBounds):
    r"""The hand's clearance under the line, :math:`h - y_j \ge 0`, at the knots after the first ``skip``.

    Args:
        height: h [m], the line's height in the horizon's frame (0 at the grip).
        skip: s, the first knots left free (an integer >= 0).
    """

    name = "hand_under_line"
    size = 1

    def __init__(self, height: float = 0.0, skip: int = 3) -> None:
        if isinstance(height, bool) or not isinstance(height, (int, float)) or not math.isfinite(height):
            raise ParamsError("hand_under_line.height", height, "must be a finite number [m]")
        if isinstance(skip, bool) or not isinstance(skip, int) or skip < 0:
            raise ParamsError("hand_under_line.skip", skip, "must be an integer >= 0")
        self.height, self.skip = float(height), skip
        self._lower = np.array([0.0])
        self._upper = np.array([np.inf])
        for bound in (self._lower, self._upper):
            bound.setflags(write=False)

    def fill(self, data: "HorizonData", out: np.ndarray, start: int, jacobians: bool) -> None:
        """h − y at knots 1..N (1 on the first ``skip``) and, with ``jacobians``, −∂y/∂θ (zero in θ̇ and u)."""
        N, nq, s = data.horizon, data.nq, min(self.skip, data.horizon)
        rows = out[start : start + N]
        rows[:, 0] = self.height - data.X[:, HEIGHT]
        rows[:s, 0] = 1.0
        if jacobians:
            rows[:, 1:] = 0.0
            rows[s:, 1 : 1 + nq] = -data.J[s:, HEIGHT, :]


__all__ = ["HandUnderLine"]
