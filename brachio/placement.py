r"""Where a robot hangs: its base placement in the plane, and which hand is its root.

A robot's Pinocchio model is rooted at the world origin. A :class:`Base` puts the root
joint at the planar point (x, y) instead, a pure translation
:math:`p = x e_1 + y e_2` of the root joint's placement (and of every frame fixed to the
world): :math:`{}^{0}M_{1} \leftarrow \mathrm{SE3}(I, p)\,{}^{0}M_{1}`. Every frame's
position then comes out in world coordinates, moved by (x, y); velocities, Jacobians and
the dynamics (M, the Coriolis and gravity torques) do not change, since gravity is a
world direction and a translation does not turn the robot. Only the potential energy
changes, by :math:`m g y` with m the total mass.

For the brachiator, ``hand`` says which hand holds the line: 0 for the support hand of
its :class:`~brachio.params.RobotParams`, 1 for the other, whose robot is built from
:func:`brachio.reroot.swapped_params` (``docs/design.md``, re-rooting).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .exceptions import ParamsError


@dataclass(frozen=True)
class Base:
    """The root's planar position (x, y) [m] and, for the brachiator, the holding hand (0 or 1)."""

    x: float = 0.0
    y: float = 0.0
    hand: int = 0

    def __post_init__(self) -> None:
        for name in ("x", "y"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)) or not math.isfinite(value):
                raise ParamsError(f"base.{name}", repr(value), "must be a finite number [m]")
        if self.hand not in (0, 1) or isinstance(self.hand, bool):
            raise ParamsError("base.hand", repr(self.hand), "must be 0 or 1")

    @property
    def at_origin(self) -> bool:
        """True when the root is at the world origin (the model is left untouched)."""
        return self.x == 0.0 and self.y == 0.0


def place_base(model: pin.Model, plane: np.ndarray, base: Base) -> pin.Model:
    r"""A copy of ``model`` with its root joints and world-fixed frames translated to ``base`` (x e1 + y e2).

    ``plane`` holds e1, e2 as rows (world coordinates). The model itself is returned when
    the base is at the origin, so that every number stays as it was.
    """
    if base.at_origin:
        return model
    shift = pin.SE3(np.eye(3), plane.T @ np.array([float(base.x), float(base.y)]))
    placed = model.copy()
    for j in range(1, placed.njoints):
        if placed.parents[j] == 0:
            placed.jointPlacements[j] = shift * placed.jointPlacements[j]
    for f in range(placed.nframes):
        frame = placed.frames[f]
        if f and frame.parentJoint == 0:  # the universe frame (0) stays the world
            frame.placement = shift * frame.placement
            placed.frames[f] = frame
    return placed


__all__ = ["Base", "place_base"]
