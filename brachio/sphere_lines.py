r"""Lines with aircraft warning spheres to pass: the ``line-sphere`` and ``line-spheres`` scenarios.

Warning spheres are 0.51 m or 0.91 m in diameter, centred on the conductor. Around
each, the two grasp points are placed symmetrically at the spacing that a robot holds
with the largest clearance at the catch (both hands on the line, the shoulder below:
:meth:`brachio.line.Line.check_passable`'s pose). For equal arms of length l that is a
half spacing of :math:`l/\sqrt2`, where the arms' distance to the sphere's centre,
:math:`a\sqrt{l^2 - a^2}/l`, peaks at l/2: Table 1's arms with 3 cm capsules keep at
most 1.5 cm from a 0.91 m sphere, so its scenarios ask the controller for 1 cm
(:data:`SPHERE_MARGIN`) where the default is 2 cm. ``benchmarks/sphere_passability.py``
prints the spacings each robot can hold.
"""

from __future__ import annotations

import numpy as np

from .line import GRASP_GAP, Line, Sphere, catch_clearance
from .params import RobotParams

SPHERE_MARGIN = 0.0125
"""Clearance [m] the controller keeps from the spheres in these scenarios."""

LARGE, SMALL = 0.455, 0.255
"""Radii [m] of the 36 in and 20 in warning spheres."""


def passing_spacing(params: RobotParams, radius: float) -> float:
    """The grasp spacing [m] around a sphere of ``radius`` [m] with the largest catch clearance."""
    l1, l2 = params.links[0].length, params.links[1].length
    spacings = np.linspace(max(2 * (radius + GRASP_GAP), abs(l1 - l2) + 1e-3), l1 + l2 - 1e-3, 2001)
    sphere = Sphere(0.0, 0.0, radius)
    clearances = [catch_clearance(params.links[0], params.links[1], -s / 2, s / 2, sphere)[0] for s in spacings]
    return float(spacings[int(np.argmax(clearances))])


def _with_spheres(gaps: list[float], spheres: dict[int, float], params: RobotParams) -> Line:
    """A line from x = 0 with the given spacings, gap i widened around a sphere of radius ``spheres[i]``."""
    gaps = list(gaps)
    for i, radius in spheres.items():
        gaps[i] = passing_spacing(params, radius)
    grasps = np.concatenate([[0.0], np.cumsum(gaps)])
    obstacles = tuple(Sphere((grasps[i] + grasps[i + 1]) / 2.0, 0.0, r) for i, r in sorted(spheres.items()))
    return Line(tuple(grasps.tolist()), obstacles=obstacles)


def sphere_line(params: RobotParams, count: int = 25) -> Line:
    """``line-sphere``: 1.0 m spacing and one 0.91 m sphere to pass, after the fourth grasp point."""
    return _with_spheres([1.0] * (count - 1), {3: LARGE}, params)


def spheres_line(seed: int, params: RobotParams, count: int = 25) -> Line:
    """``line-spheres``: spacings from [0.5, 1.7] m (seeded) and 3 spheres of 0.51–0.91 m diameter.

    The spheres sit in three distinct gaps drawn among gaps 2 … count − 2 (the robot's first
    swing and last catch are clear), their radii uniform in [0.255, 0.455] m.
    """
    rng = np.random.default_rng(seed)
    gaps = rng.uniform(0.5, 1.7, count - 1).tolist()
    where = rng.choice(np.arange(2, count - 2), size=3, replace=False)
    return _with_spheres(gaps, {int(i): float(rng.uniform(SMALL, LARGE)) for i in where}, params)


__all__ = ["LARGE", "SMALL", "SPHERE_MARGIN", "passing_spacing", "sphere_line", "spheres_line"]
