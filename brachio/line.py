r"""The overhead line the robot travels along: its height, its grasp points, the gripper.

A :class:`Line` is plain data: the height :math:`y` [m] of the line in the plane of
motion and the increasing x positions [m] of the points where a hand may grip it. A
:class:`Gripper` says when a hand that comes to a grasp point holds it: when it is
within ``capture_radius`` of the point with a speed relative to it of at most
``capture_speed`` (the line does not move, so that is the hand's own speed). A hand
that arrives faster or farther off does not catch, and the swing goes on.

From TOML (the robot's parameters stay in their own file, ``docs/design.md``)::

    [line]
    y = 0.0
    grasps = [0.0, 1.0, 2.1, 2.9, 4.2]   # x of each grasp point [m], increasing

    [gripper]                            # optional
    capture_radius = 0.02                # [m]
    capture_speed = 0.3                  # [m/s]

Obstacles are spheres centred on the line (aircraft warning spheres), one
``[[obstacles]]`` table each::

    [[obstacles]]
    x = 5.0                              # centre [m]
    radius = 0.455                       # [m]

This module knows nothing of Pinocchio: it is plain data, checked on construction.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from os import PathLike
from typing import Any, Mapping, Sequence

import numpy as np

from .exceptions import ParamsError
from .params import LinkParams, RobotParams, _check_keys, _number

_LINE_KEYS = ("y", "grasps")
_OBSTACLE_KEYS = ("x", "radius")

GRASP_GAP = 0.05
"""Room [m] a hand needs between a grasp point and the surface of a sphere on the line."""
_GRIPPER_KEYS = ("capture_radius", "capture_speed")


@dataclass(frozen=True)
class Gripper:
    """When a hand holds a grasp point it comes to.

    Attributes:
        capture_radius: Largest distance [m] from the grasp point at which the hand
            closes, > 0.
        capture_speed: Largest speed [m/s] of the hand relative to the line at which
            the closing hand holds, > 0.
    """

    capture_radius: float = 0.02
    capture_speed: float = 0.3

    def __post_init__(self) -> None:
        for name in _GRIPPER_KEYS:
            value = _number(f"gripper.{name}", getattr(self, name))
            if value <= 0.0:
                raise ParamsError(f"gripper.{name}", value, "must be > 0")
            object.__setattr__(self, name, value)

    def holds(self, distance: float, speed: float) -> bool:
        """True when a hand at ``distance`` [m] from a grasp point, moving at ``speed`` [m/s], holds it."""
        return distance <= self.capture_radius and speed <= self.capture_speed


@dataclass(frozen=True)
class Sphere:
    """A sphere in the robot's plane: an aircraft warning sphere, for instance.

    Attributes:
        x, y: Centre [m] (the line is y = 0).
        radius: Radius [m], > 0.
    """

    x: float
    y: float = 0.0
    radius: float = 0.455

    def __post_init__(self) -> None:
        for name in ("x", "y", "radius"):
            object.__setattr__(self, name, _number(f"sphere.{name}", getattr(self, name)))
        if self.radius <= 0.0:
            raise ParamsError("sphere.radius", self.radius, "must be > 0 [m]")

    @property
    def center(self) -> np.ndarray:
        """Centre (x, y) [m], shape (2,)."""
        return np.array([self.x, self.y])


@dataclass(frozen=True)
class Line:
    """A horizontal line with grasp points.

    Attributes:
        grasps: x positions [m] of the grasp points, strictly increasing, at least two.
        y: Height [m] of the line in the plane of motion (the robot's y axis).
        obstacles: Spheres centred on the line (their ``y`` is the line's), e.g.
            aircraft warning spheres of 0.51 m or 0.91 m diameter. No grasp point may lie
            within :data:`GRASP_GAP` of a sphere's surface.
    """

    grasps: tuple[float, ...]
    y: float = 0.0
    obstacles: tuple[Sphere, ...] = ()

    def __post_init__(self) -> None:
        raw = self.grasps
        if isinstance(raw, (str, bytes)) or not isinstance(raw, (Sequence, np.ndarray)):
            raise ParamsError("line.grasps", raw, "must be a list of x positions [m]")
        grasps = tuple(_number(f"line.grasps[{i}]", value) for i, value in enumerate(raw))
        if len(grasps) < 2:
            raise ParamsError("line.grasps", list(grasps), "must hold at least two grasp points")
        for i in range(1, len(grasps)):
            if not grasps[i] > grasps[i - 1]:
                raise ParamsError(
                    f"line.grasps[{i}]", grasps[i], f"must be > line.grasps[{i - 1}] = {grasps[i - 1]} (increasing)"
                )
        object.__setattr__(self, "grasps", grasps)
        object.__setattr__(self, "y", _number("line.y", self.y))
        obstacles = []
        for k, sphere in enumerate(self.obstacles):
            if not isinstance(sphere, Sphere):
                raise ParamsError(f"obstacles[{k}]", sphere, "must be a Sphere")
            obstacles.append(Sphere(sphere.x, self.y, sphere.radius))  # centred on the line
            for i, x in enumerate(grasps):
                if abs(x - sphere.x) < sphere.radius + GRASP_GAP:
                    raise ParamsError(
                        f"line.grasps[{i}]",
                        x,
                        f"is {abs(x - sphere.x):.6g} m from the centre of obstacles[{k}] (x = {sphere.x:.6g} m, "
                        f"radius {sphere.radius:.6g} m): a grasp point needs {sphere.radius + GRASP_GAP:.6g} m "
                        f"(the radius and {GRASP_GAP} m for the hand)",
                    )
        object.__setattr__(self, "obstacles", tuple(obstacles))

    # Constructors -----------------------------------------------------------------

    @classmethod
    def regular(cls, spacing: float, count: int, y: float = 0.0) -> "Line":
        """``count`` grasp points ``spacing`` [m] apart from x = 0."""
        spacing = _number("spacing", spacing)
        if spacing <= 0.0:
            raise ParamsError("spacing", spacing, "must be > 0 [m]")
        if not (isinstance(count, int) and count >= 2):
            raise ParamsError("count", count, "must be an integer >= 2")
        return cls(tuple(spacing * i for i in range(count)), y)

    @classmethod
    def irregular(cls, seed: int, count: int, low: float = 0.5, high: float = 1.7, y: float = 0.0) -> "Line":
        """``count`` grasp points from x = 0 with spacings drawn uniformly in [low, high] [m].

        The draw is numpy's ``default_rng(seed)``, so a seed names one line for ever.
        """
        low, high = _number("low", low), _number("high", high)
        if not 0.0 < low <= high:
            raise ParamsError("low", low, f"must satisfy 0 < low <= high = {high} [m]")
        if not (isinstance(count, int) and count >= 2):
            raise ParamsError("count", count, "must be an integer >= 2")
        spacings = np.random.default_rng(seed).uniform(low, high, count - 1)
        return cls(tuple(np.concatenate([[0.0], np.cumsum(spacings)]).tolist()), y)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], obstacles: Sequence[Mapping[str, Any]] = ()) -> "Line":
        """A line from the ``[line]`` table's mapping (keys ``y``, ``grasps``) and the
        ``[[obstacles]]`` tables (keys ``x``, ``radius``).

        Raises:
            ParamsError: A key is missing or unknown, or a value is refused.
        """
        if not isinstance(data, Mapping):
            raise ParamsError("line", data, "must be a table")
        _check_keys("line", data, required=("grasps",), allowed=_LINE_KEYS)
        return cls(grasps=data["grasps"], y=data.get("y", 0.0), obstacles=_spheres(obstacles))

    @classmethod
    def from_toml(cls, path: str | PathLike) -> "Line":
        """The ``[line]`` table of a TOML file (see :func:`load_toml` for the gripper too)."""
        return load_toml(path)[0]

    # Geometry ---------------------------------------------------------------------

    @property
    def count(self) -> int:
        """Number of grasp points."""
        return len(self.grasps)

    @property
    def spacings(self) -> np.ndarray:
        """Distances [m] between neighbouring grasp points, shape (count − 1,)."""
        return np.diff(self.grasps)

    @property
    def length(self) -> float:
        """Distance [m] from the first grasp point to the last."""
        return self.grasps[-1] - self.grasps[0]

    def point(self, index: int) -> np.ndarray:
        """Planar position (x, y) [m] of grasp point ``index``."""
        return np.array([self.grasps[index], self.y])

    def spheres_between(self, first: int, second: int) -> bool:
        """Whether a sphere's centre lies strictly between grasp points ``first`` and ``second`` (a swing past it)."""
        low, high = sorted((self.grasps[first], self.grasps[second]))
        return any(low < sphere.x < high for sphere in self.obstacles)

    def check_reachable(self, params: RobotParams) -> None:
        """Check that the robot's two arms can span every spacing of the line.

        Both hands on the line with the shoulder between them need
        :math:`|l_1 - l_2| \\le d \\le l_1 + l_2` for every spacing :math:`d`.

        Raises:
            ParamsError: A spacing is out of that range; the message names the index,
                the spacing and both arm lengths.
        """
        l1, l2 = params.links[0].length, params.links[1].length
        low, high = abs(l1 - l2), l1 + l2
        for i, spacing in enumerate(self.spacings):
            if not low < spacing < high:
                raise ParamsError(
                    f"line.grasps[{i + 1}]",
                    self.grasps[i + 1],
                    f"spacing {spacing:.6g} m from line.grasps[{i}] cannot be spanned by arms of "
                    f"{l1:.6g} m and {l2:.6g} m (needs {low:.6g} < spacing < {high:.6g} m)",
                )

    def check_passable(self, params: RobotParams, margin: float = 0.02) -> None:
        r"""Check that the robot can hold the two grasp points either side of each sphere.

        Hand over hand from the start (the support arm on grasp 1, the swing arm on
        grasp 0), the swing arm holds the even grasps and the support arm the odd ones.
        At the catch beyond a sphere both hands are on the line, on the grasps
        :math:`g_a < x_s < g_b` either side of it, and the shoulder is where the arms
        meet below the line; each arm's capsule must then keep ``margin`` [m] from the
        sphere. This is necessary, not sufficient: the swing around the sphere is the
        controller's to find.

        Raises:
            ParamsError: A sphere's two grasp points cannot both be held; the message
                names the sphere, the grasps, and the clearance against the one needed.
        """
        links = params.links
        for k, sphere in enumerate(self.obstacles):
            b = int(np.searchsorted(self.grasps, sphere.x))
            if b == 0 or b == self.count:
                continue  # before the first grasp or past the last: never passed
            rear, front = (links[1], links[0]) if b % 2 else (links[0], links[1])
            clearance, name = catch_clearance(rear, front, self.grasps[b - 1], self.grasps[b], sphere)
            if clearance < margin:
                raise ParamsError(
                    f"obstacles[{k}]",
                    f"x = {sphere.x:.6g} m, radius {sphere.radius:.6g} m",
                    f"cannot be passed by this robot: holding grasps {b - 1} and {b} "
                    f"(x = {self.grasps[b - 1]:.6g} and {self.grasps[b]:.6g} m) puts {name} {clearance:.3g} m "
                    f"from it, where {margin:.3g} m is needed (arms of {rear.length:.6g} and {front.length:.6g} m)",
                )

    def to_toml_string(self, gripper: Gripper | None = None) -> str:
        """The TOML text of the line (and of the gripper, when given) that :func:`load_toml` reads back."""
        lines = ["[line]", f"y = {self.y!r}", "grasps = [" + ", ".join(repr(g) for g in self.grasps) + "]"]
        for sphere in self.obstacles:
            lines += ["", "[[obstacles]]", f"x = {sphere.x!r}", f"radius = {sphere.radius!r}"]
        if gripper is not None:
            lines += ["", "[gripper]"] + [f"{name} = {getattr(gripper, name)!r}" for name in _GRIPPER_KEYS]
        return "\n".join(lines) + "\n"


def closest_on_segment(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    r"""The point of each segment :math:`[a, b]` closest to :math:`c`: its parameter and offset.

    :math:`t^* = \operatorname{clip}((c - a)\cdot(b - a) / \lVert b - a\rVert^2, 0, 1)` and
    :math:`p^* - c` with :math:`p^* = a + t^*(b - a)`; every argument broadcasts over its
    leading axes, the last one is the plane's (2).

    Returns:
        ``(t, offset)`` of shapes (...,) and (..., 2).
    """
    axis = b - a
    length2 = np.maximum(np.sum(axis * axis, axis=-1), 1e-300)
    t = np.clip(np.sum((c - a) * axis, axis=-1) / length2, 0.0, 1.0)
    return t, a + t[..., None] * axis - c


def catch_clearance(
    rear: LinkParams, front: LinkParams, rear_x: float, front_x: float, sphere: Sphere
) -> tuple[float, str]:
    """The arms' clearance [m] from ``sphere`` at a catch: ``rear``'s hand on the line at
    ``rear_x``, ``front``'s at ``front_x`` [m], the shoulder where the arms meet below.

    Returns:
        The smaller of the two capsules' clearances and that arm's name; ``-inf`` (and
        ``""``) when the arms cannot span the spacing.
    """
    d, la, lb = front_x - rear_x, rear.length, front.length
    along = (d * d + la * la - lb * lb) / (2 * d)
    depth = la * la - along * along
    if depth <= 0.0:
        return -math.inf, ""
    ga, gb = np.array([rear_x, sphere.y]), np.array([front_x, sphere.y])
    shoulder = ga + np.array([along, -math.sqrt(depth)])
    worst = (math.inf, "")
    for grip, link in ((ga, rear), (gb, front)):
        _, offset = closest_on_segment(grip, shoulder, sphere.center)
        worst = min(worst, (float(np.linalg.norm(offset)) - sphere.radius - link.radius, link.name))
    return worst


def _spheres(tables: Sequence[Mapping[str, Any]]) -> tuple[Sphere, ...]:
    """Spheres from ``[[obstacles]]`` tables (``x``, ``radius``), checked key by key."""
    if isinstance(tables, Mapping) or isinstance(tables, (str, bytes)) or not isinstance(tables, Sequence):
        raise ParamsError("obstacles", tables, "must be an array of tables ([[obstacles]])")
    spheres = []
    for k, table in enumerate(tables):
        if not isinstance(table, Mapping):
            raise ParamsError(f"obstacles[{k}]", table, "must be a table")
        _check_keys(f"obstacles[{k}]", table, required=_OBSTACLE_KEYS, allowed=_OBSTACLE_KEYS)
        x, radius = (_number(f"obstacles[{k}].{key}", table[key]) for key in _OBSTACLE_KEYS)
        if radius <= 0.0:
            raise ParamsError(f"obstacles[{k}].radius", radius, "must be > 0 [m]")
        spheres.append(Sphere(x, 0.0, radius))
    return tuple(spheres)


def load_toml(path: str | PathLike) -> tuple[Line, Gripper]:
    """Read ``[line]`` and the optional ``[gripper]`` of a TOML file.

    Raises:
        ParamsError: The file is not valid TOML, has other top-level tables, or a value
            is refused.
    """
    with open(path, "rb") as file:
        try:
            data = tomllib.load(file)
        except tomllib.TOMLDecodeError as error:
            raise ParamsError(str(path), "<file>", f"is not valid TOML: {error}") from None
    _check_keys("<root>", data, required=("line",), allowed=("line", "gripper", "obstacles"))
    gripper = data.get("gripper", {})
    if not isinstance(gripper, Mapping):
        raise ParamsError("gripper", gripper, "must be a table")
    _check_keys("gripper", gripper, required=(), allowed=_GRIPPER_KEYS)
    return Line.from_dict(data["line"], data.get("obstacles", ())), Gripper(**gripper)


__all__ = ["GRASP_GAP", "Gripper", "Line", "Sphere", "catch_clearance", "closest_on_segment", "load_toml"]
