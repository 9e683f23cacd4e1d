r"""Clearance of every link from spheres on the line, as constraint rows of the horizon.

At each knot j = 1..N the rows are the signed clearances of :class:`brachio.collision.Clearance`,
capsule-major, bounded below by a margin:

.. math::

    d_{ks}(\theta_j) \ge d_{min} \quad \text{for every capsule } k \text{ and sphere } s,

with :math:`\partial d/\partial x_j = [\partial d/\partial\theta, 0]` from the model's joint
Jacobians. It is an ordinary :class:`~brachio.controllers.constraints.Constraint`, linearised
into the condensed QP by the base class like the joint limits. Only the spheres given
enter the rows: the caller passes those near the robot.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Sequence

import numpy as np

from brachio.collision import Clearance, Sphere
from brachio.exceptions import ParamsError
from brachio.robot import Robot

from .constraints import FixedBounds

if TYPE_CHECKING:  # pragma: no cover
    from .horizon import HorizonData


class ClearanceLimit(FixedBounds):
    r"""Every link at least ``margin`` from every sphere, at every knot.

    Args:
        robot: The robot of the horizon (its collision capsules are read once).
        spheres: Obstacles in the robot model's frame.
        margin: :math:`d_{min}` [m], ≥ 0.
    """

    name = "clearance"

    def __init__(self, robot: Robot, spheres: Sequence[Sphere], margin: float = 0.02) -> None:
        if isinstance(margin, bool) or not isinstance(margin, (int, float)) or not math.isfinite(margin) or margin < 0:
            raise ParamsError("clearance.margin", margin, "must be a finite number >= 0 [m]")
        self.clearance = Clearance(robot, spheres)
        self.margin = float(margin)
        self._lower = np.full(self.clearance.size, self.margin)
        self._upper = np.full(self.clearance.size, np.inf)
        for bound in (self._lower, self._upper):
            bound.setflags(write=False)
        self._last: tuple[int, np.ndarray, np.ndarray] | None = None

    def _rows(self, data: "HorizonData") -> tuple[np.ndarray, np.ndarray]:
        """Clearances (N, r) and their gradients (N, r, nq) at the knots, computed once per rollout."""
        xs = data.xs
        # value() and jacobians() of one linearisation share the work; compared by value,
        # since the rollouts may reuse their buffers.
        if self._last is not None and np.array_equal(self._last[0], xs):
            return self._last[1], self._last[2]
        value, grad = self.clearance.batch(xs[1:, : data.nq])
        self._last = (xs.copy(), value, grad)
        return value, grad

    def value(self, data: "HorizonData") -> np.ndarray:
        return self._rows(data)[0]

    def jacobians(self, data: "HorizonData"):
        return self._rows(data)[1], None


__all__ = ["ClearanceLimit"]
