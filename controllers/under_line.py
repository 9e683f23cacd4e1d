r"""The swing hand stays under the line, by a depth mid-swing (and the shoulder with it), at every knot but the first few.

The line is a cable at the grip's height (:math:`y = 0` in the frame rooted at the
grip). A swing plan that takes the free hand over it crosses the cable, which the
hybrid model does not see: the hand then passes the grasp points beyond the target at
speed (recorded as misses) and the plan is a whirl of the arms round the shoulder. From
a catch near rest before a short spacing, the whole-swing SQP from zero torques found
such a whirl, the hand 0.56 m over the line at 18.5 rad/s (line-irregular seed 1,
``docs/line.md`` fourth session). So the swing's knots :math:`j > s` bound the hand's
height :math:`y_j` [m], as a clearance below the line :math:`h`:

.. math::

    h - d_j - y_j \ge 0, \qquad j = s + 1, \dots, N .

Touching the line is not enough: bounded by :math:`d_j = 0`, a plan may skim the line, and
the capture circles on it, at speed (line-irregular seed 4's passed 7.5 cm under its target at
7.9 m/s; seeds 4 and 6–9 missed their targets at 5.6–7.5 m/s, ``docs/line.md`` fifth session). So mid-swing the hand keeps a depth :math:`d`
under it, ramped in from the swing's start and out to its arrival over :math:`r` knots
each, at the swing's knot :math:`a` (of :math:`T`; a tracking call's knot :math:`j` is
:math:`a = a_0 + j`):

.. math::

    d_j = d \, \mathrm{clip}\big(\min(a, T - a) / r,\ 0,\ 1\big) .

With ``shoulder`` = :math:`l_1` the shoulder is bounded too, :math:`h - l_1 \sin\theta_{1,j} \ge 0`
(the support arm not over the line), at the same knots.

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
    from brachio.line import Line
    from brachio.robot import Robot

    from .knots import HorizonData

HEIGHT = 1
"""Index of the hand's height y in its position (x, y)."""

WIDTH = 0.1
"""σ [m] of the depth's window round each grasp point (module docstring)."""


def support_length(robot: "Robot") -> float:
    """l1 [m]: the grip-to-shoulder distance of ``robot`` (its ``joint2`` frame at θ = 0)."""
    return float(np.linalg.norm(robot.frame_position(np.zeros(robot.nq), "joint2")))


class HandUnderLine(FixedBounds):
    r"""The hand's clearance under the line, :math:`h - d_j - y_j \ge 0`, at the knots after the first ``skip``.

    Args:
        height: h [m], the line's height in the horizon's frame (0 at the grip).
        skip: s, the first knots left free (an integer >= 0).
        depth: d [m], the depth mid-swing (module docstring); 0 for the line itself.
        ramp: r, the knots of each of its ramps (an integer >= 1).
        elapsed: a_0, the swing's knots before this horizon's first (a tracking call's).
        shoulder: l1 [m], the support arm's length: the shoulder kept under the line too; None for not.
    """

    name = "hand_under_line"
    size = 1

    def __init__(
        self, height: float = 0.0, skip: int = 3, depth: float = 0.0, ramp: int = 10, elapsed: int = 0,
        shoulder: float | None = None, grasps: "np.ndarray | None" = None, width: float = WIDTH,
    ) -> None:  # fmt: skip
        if isinstance(height, bool) or not isinstance(height, (int, float)) or not math.isfinite(height):
            raise ParamsError("hand_under_line.height", height, "must be a finite number [m]")
        if isinstance(depth, bool) or not isinstance(depth, (int, float)) or not (math.isfinite(depth) and depth >= 0):
            raise ParamsError("hand_under_line.depth", depth, "must be a finite number >= 0 [m]")
        for name, value, least in (("skip", skip, 0), ("ramp", ramp, 1), ("elapsed", elapsed, 0)):
            if isinstance(value, bool) or not isinstance(value, int) or value < least:
                raise ParamsError(f"hand_under_line.{name}", value, f"must be an integer >= {least}")
        self.height, self.skip = float(height), skip
        if shoulder is not None and (isinstance(shoulder, bool) or not isinstance(shoulder, (int, float)) or not (math.isfinite(shoulder) and shoulder > 0)):
            raise ParamsError("hand_under_line.shoulder", shoulder, "must be a support arm's length > 0 [m] or None")
        self.depth, self.ramp, self.elapsed = float(depth), ramp, elapsed
        self.shoulder = None if shoulder is None else float(shoulder)
        self.grasps = None if grasps is None else np.asarray(grasps, dtype=float).reshape(-1)
        if self.grasps is not None and not np.all(np.isfinite(self.grasps)):
            raise ParamsError("hand_under_line.grasps", self.grasps.tolist(), "must be finite [m]")
        if isinstance(width, bool) or not isinstance(width, (int, float)) or not (math.isfinite(width) and width > 0):
            raise ParamsError("hand_under_line.width", width, "must be a finite number > 0 [m]")
        self.width = float(width)
        self.size = 1 if shoulder is None else 2
        self._lower = np.zeros(self.size)
        self._upper = np.full(self.size, np.inf)
        for bound in (self._lower, self._upper):
            bound.setflags(write=False)

    @classmethod
    def held_at(
        cls, robot: "Robot", line: "Line", grasp: int, grip_x: float, height: float, skip: int, depth: float, ramp: int,
        elapsed: int, shoulder: bool, window: float | None,
    ) -> "HandUnderLine":  # fmt: skip
        """The bound of a swing from grasp ``grasp`` of ``line`` held at x = ``grip_x`` [m]: with ``shoulder``,
        the shoulder's row at ``robot``'s support length (:func:`support_length`); with ``window`` (σ [m]),
        the depth only round the line's other grasps, in the grip's frame."""
        grasps = None if window is None else np.delete(line.grasps, grasp) - grip_x
        return cls(height, skip, depth, ramp, elapsed, support_length(robot) if shoulder else None, grasps, window or 1.0)

    def depths(self, horizon: int) -> np.ndarray:
        r"""d_j [m] at knots j = 1..``horizon``: ``depth`` × min(a, T − a)/``ramp`` clipped to [0, 1], a = elapsed + j, T = elapsed + horizon."""
        a = self.elapsed + np.arange(1, horizon + 1)
        return self.depth * np.clip(np.minimum(a, self.elapsed + horizon - a) / self.ramp, 0.0, 1.0)

    def windows(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        r"""w(x) = Σ_i exp(−((x − g_i)/σ)²) at the hand's x [m] and dw/dx [1/m]; 1 and 0 without ``grasps``."""
        if self.grasps is None:
            return np.ones_like(x), np.zeros_like(x)
        u = (x[:, None] - self.grasps[None, :]) / self.width
        bumps = np.exp(-(u**2))
        return bumps.sum(axis=1), (-2.0 * u * bumps).sum(axis=1) / self.width

    def fill(self, data: "HorizonData", out: np.ndarray, start: int, jacobians: bool) -> None:
        """h − d_j − y_j (and h − l1 sin θ1_j with ``shoulder``) at knots 1..N, 1 on the first ``skip``; with
        ``jacobians``, −∂y/∂θ (−l1 cos θ1 in θ1), zero in θ̇ and u."""
        N, nq, s = data.horizon, data.nq, min(self.skip, data.horizon)
        rows = out[start : start + N * self.size].reshape(N, self.size, -1)
        depths = self.depths(N)
        window, slope = self.windows(data.X[:, 0])
        rows[:, 0, 0] = self.height - depths * window - data.X[:, HEIGHT]
        if self.shoulder is not None:  # the shoulder at l1 (cos θ1, sin θ1) from the grip
            rows[:, 1, 0] = self.height - self.shoulder * np.sin(data.xs[1:, 0])
        rows[:s, :, 0] = 1.0
        if jacobians:
            rows[:, :, 1:] = 0.0
            rows[s:, 0, 1 : 1 + nq] = -data.J[s:, HEIGHT, :] - (depths * slope)[s:, None] * data.J[s:, 0, :]
            if self.shoulder is not None:
                rows[s:, 1, 1] = -self.shoulder * np.cos(data.xs[1 + s :, 0])


def swing_rows(
    line: "Line", near: tuple, first: int, second: int, rows: bool, spheres_too: bool, arrival_shoulder: bool
) -> tuple[bool, bool]:  # fmt: skip
    """Which line rows the plan of a swing from grasp ``first`` to ``second`` takes: ``(under, shoulder)``.

    ``under``: the bound of this module (configured: ``rows``), always on a line without spheres, and on
    one with spheres only with ``spheres_too`` and no sphere ``near`` the swing's grip (with their
    clearances the bound took line-sphere's hand 0.48 m into its sphere, ``docs/line.md`` fifth session).
    ``shoulder``: the shoulder under the line at the arrival only
    (:class:`~controllers.arrival.ShoulderUnderLine`), with ``arrival_shoulder``, where the plan has no
    such bound and the swing passes no sphere.
    """
    under = rows and (not line.obstacles or (spheres_too and not near))
    return under, arrival_shoulder and not (under or line.spheres_between(first, second))


__all__ = ["HandUnderLine", "support_length", "swing_rows"]
