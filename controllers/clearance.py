r"""Clearance of every link from spheres on the line, as constraint rows of the horizon.

At each knot j = 1..N the rows are the signed clearances of :class:`brachio.collision.Clearance`,
capsule-major, bounded below by a margin:

.. math::

    d_{ks}(\theta_j) \ge d_{min} \quad \text{for every capsule } k \text{ and sphere } s,

with :math:`\partial d/\partial x_j = [\partial d/\partial\theta, 0]` from the model's joint
Jacobians. It is an ordinary :class:`~brachio.controllers.constraints.Constraint` subclass
in this one file: its :meth:`ClearanceLimit.fill` writes the rows and their Jacobians,
and the horizon's compiled condensing linearises them into the QP like every other
term's. Only the spheres given enter the rows: the caller passes those near the robot.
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
    from .knots import HorizonData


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

    def fill(self, data: "HorizonData", out: np.ndarray, start: int, jacobians: bool) -> None:
        """The clearances of the knots 1..N and, with ``jacobians``, their gradients in θ (zero in θ̇ and u)."""
        N, r, nq = data.horizon, self.size, data.nq
        rows = out[start : start + N * r]
        if not jacobians:
            rows[:, 0] = self.clearance.batch(data.xs[1:, :nq])[0].reshape(-1)
            return
        value, gradient = self.clearance.batch(data.xs[1:, :nq])
        rows[:, 0] = value.reshape(-1)
        rows[:, 1:] = 0.0
        rows[:, 1 : 1 + nq] = gradient.reshape(N * r, nq)


__all__ = ["ClearanceLimit"]
