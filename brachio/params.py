r"""Physical parameters of a 3-link brachiation robot, with validation and TOML I/O.

The robot (``docs/design.md``) is a planar branched chain hanging from a line:

- link 1, the *support arm*, hangs from the grip (joint 1, passive) at the origin;
- link 2, the *swing arm*, and link 3, the *body*, both hinge at the far end of
  link 1, the shoulder (joints 2 and 3, actuated).

Each link is described by its mass :math:`m_i` [kg], its length :math:`l_i` [m], the
distance :math:`c_i` [m] of its centre of mass from its joint along the link, its
moment of inertia :math:`I_i` [kg·m²] about the centre of mass and about the joint
axis, and the viscous friction coefficient :math:`b_i` [N·m·s/rad] of its joint. The
defaults are those of a uniform slender rod: :math:`c_i = l_i / 2` and
:math:`I_i = m_i l_i^2 / 12`.

This module knows nothing of Pinocchio or URDF: it is plain data.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, fields, replace
from os import PathLike
from typing import Any, Mapping, Sequence

from .exceptions import ParamsError

LINK_NAMES = ("support_arm", "swing_arm", "body")
"""Default names of the three links, in order."""

_LINK_KEYS = ("name", "mass", "length", "damping", "com", "inertia", "radius")
_LINK_DEFAULTS = {"damping": 0.0, "radius": 0.03}
_LIMIT_KEYS = ("q_max", "v_max", "tau_max")
_TOP_KEYS = ("gravity", "links", "limits")


def _number(field_name: str, value: Any) -> float:
    """Return ``value`` as a finite float, or raise a ParamsError naming the field."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParamsError(field_name, value, "must be a number")
    try:
        value = float(value)
    except OverflowError:  # an integer beyond the float range, e.g. 10**400
        raise ParamsError(field_name, f"<integer of {len(str(abs(value)))} digits>", "is too large to be a float") from None
    if not math.isfinite(value):
        raise ParamsError(field_name, value, "must be finite")
    return value


@dataclass(frozen=True)
class LinkParams:
    r"""Inertial and friction parameters of one link and of the joint it hangs from.

    Attributes:
        name: Link name, used for the URDF link and joint names.
        mass: Mass :math:`m` in [kg], > 0.
        length: Length :math:`l` in [m], > 0: distance from the link's joint to its tip.
        damping: Viscous friction :math:`b` of the joint in [N·m·s/rad], ≥ 0.
        com: Distance :math:`c` in [m] of the centre of mass from the joint, along the
            link, in [0, l]. Defaults to :math:`l / 2`.
        inertia: Moment of inertia in [kg·m²] about the centre of mass and about the
            joint axis, ≥ 0. Defaults to :math:`m l^2 / 12` (uniform slender rod).
        radius: Radius in [m], > 0, of the link's collision capsule (the segment from
            the joint to the tip, swept by a ball of this radius). Defaults to 3 cm.
    """

    name: str
    mass: float
    length: float
    damping: float = 0.0
    com: float | None = None
    inertia: float | None = None
    radius: float = 0.03

    def __post_init__(self) -> None:
        self._validate("link")

    def _validate(self, where: str) -> None:
        """Check every field, naming it as ``{where}.{field}`` in errors."""
        if not isinstance(self.name, str) or not self.name:
            raise ParamsError(f"{where}.name", self.name, "must be a non-empty string")
        mass = _number(f"{where}.mass", self.mass)
        if mass <= 0.0:
            raise ParamsError(f"{where}.mass", self.mass, "must be > 0 [kg]")
        length = _number(f"{where}.length", self.length)
        if length <= 0.0:
            raise ParamsError(f"{where}.length", self.length, "must be > 0 [m]")
        damping = _number(f"{where}.damping", self.damping)
        if damping < 0.0:
            raise ParamsError(f"{where}.damping", self.damping, "must be >= 0 [N·m·s/rad]")
        com = length / 2.0 if self.com is None else _number(f"{where}.com", self.com)
        if not 0.0 <= com <= length:
            raise ParamsError(
                f"{where}.com", self.com, f"must lie on the link, in [0, {length}] [m]"
            )
        inertia = (
            mass * length**2 / 12.0
            if self.inertia is None
            else _number(f"{where}.inertia", self.inertia)
        )
        if inertia < 0.0:
            raise ParamsError(f"{where}.inertia", self.inertia, "must be >= 0 [kg·m²]")
        radius = _number(f"{where}.radius", self.radius)
        if radius <= 0.0:
            raise ParamsError(f"{where}.radius", self.radius, "must be > 0 [m]")
        for name, value in (
            ("mass", mass),
            ("length", length),
            ("damping", damping),
            ("com", com),
            ("inertia", inertia),
            ("radius", radius),
        ):
            object.__setattr__(self, name, value)

    @property
    def inertia_about_joint(self) -> float:
        r"""Moment of inertia about the joint axis, :math:`I + m c^2` in [kg·m²]."""
        return self.inertia + self.mass * self.com**2


@dataclass(frozen=True)
class Limits:
    r"""Box limits of the robot, the same for every joint (paper, section 4).

    Attributes:
        q_max: Joint angle bound :math:`|\theta_i| \le q_{max}` in [rad], > 0.
        v_max: Joint velocity bound :math:`|\dot\theta_i| \le v_{max}` in [rad/s], > 0.
        tau_max: Torque bound :math:`|\tau_j| \le \tau_{max}` in [N·m], > 0.
    """

    q_max: float = math.pi
    v_max: float = 20.0
    tau_max: float = 30.0

    def __post_init__(self) -> None:
        self._validate("limits")

    def _validate(self, where: str) -> None:
        for f in fields(self):
            value = _number(f"{where}.{f.name}", getattr(self, f.name))
            if value <= 0.0:
                raise ParamsError(f"{where}.{f.name}", value, "must be > 0")
            object.__setattr__(self, f.name, value)


def _paper_links() -> tuple[LinkParams, LinkParams, LinkParams]:
    """Table 1 of the paper: masses, lengths and viscous friction of the three links."""
    return (
        LinkParams("support_arm", mass=1.5, length=1.0, damping=0.1),
        LinkParams("swing_arm", mass=1.5, length=1.0, damping=0.1),
        LinkParams("body", mass=2.0, length=1.5, damping=0.4),
    )


@dataclass(frozen=True)
class RobotParams:
    r"""Parameters of the 3-link brachiation robot.

    Attributes:
        links: The three links in order: support arm, swing arm, body.
        gravity: Gravitational acceleration :math:`g` in [m/s²], ≥ 0, acting along −y.
        limits: Joint angle, velocity and torque limits.
    """

    links: tuple[LinkParams, LinkParams, LinkParams] = field(default_factory=_paper_links)
    gravity: float = 9.81
    limits: Limits = field(default_factory=Limits)

    def __post_init__(self) -> None:
        links = self.links
        if not isinstance(links, (list, tuple)):
            raise ParamsError("links", links, "must be a list of 3 links")
        if len(links) != 3:
            raise ParamsError(
                "links", f"<{len(links)} links>", "must hold exactly 3 links: "
                "support arm, swing arm, body"
            )
        for i, link in enumerate(links):
            if not isinstance(link, LinkParams):
                raise ParamsError(f"links[{i}]", link, "must be a LinkParams")
        names = [link.name for link in links]
        if len(set(names)) != 3:
            raise ParamsError("links[].name", names, "link names must be distinct")
        object.__setattr__(self, "links", tuple(links))
        gravity = _number("gravity", self.gravity)
        if gravity < 0.0:
            raise ParamsError("gravity", self.gravity, "must be >= 0 [m/s²]")
        object.__setattr__(self, "gravity", gravity)
        if not isinstance(self.limits, Limits):
            raise ParamsError("limits", self.limits, "must be a Limits")

    # Constructors ---------------------------------------------------------------

    @classmethod
    def paper(cls) -> "RobotParams":
        """Table 1 of the paper with its limits: |θ| ≤ π, |θ̇| ≤ 20 rad/s, |τ| ≤ 30 N·m."""
        return cls()

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "RobotParams":
        """Build parameters from a mapping in the TOML layout of ``docs/design.md``.

        Args:
            data: Mapping with a ``links`` list of three tables (``name``, ``mass``,
                ``length``, ``damping``, optional ``com``, ``inertia`` and ``radius``), an optional
                ``gravity`` and an optional ``limits`` table (``q_max``, ``v_max``,
                ``tau_max``).

        Raises:
            ParamsError: A key is missing or unknown, or a value is refused; the
                message names the field, e.g. ``links[1].mass``.
        """
        if not isinstance(data, Mapping):
            raise ParamsError("<root>", data, "must be a table")
        _check_keys("<root>", data, required=("links",), allowed=_TOP_KEYS)
        raw_links = data["links"]
        if not isinstance(raw_links, Sequence) or isinstance(raw_links, str):
            raise ParamsError("links", raw_links, "must be an array of tables")
        if len(raw_links) != 3:
            raise ParamsError(
                "links", f"<{len(raw_links)} links>", "must hold exactly 3 links: "
                "support arm, swing arm, body"
            )
        links = []
        for i, raw in enumerate(raw_links):
            where = f"links[{i}]"
            if not isinstance(raw, Mapping):
                raise ParamsError(where, raw, "must be a table")
            _check_keys(where, raw, required=("name", "mass", "length"), allowed=_LINK_KEYS)
            link = LinkParams.__new__(LinkParams)
            for key in _LINK_KEYS:
                object.__setattr__(link, key, raw.get(key, _LINK_DEFAULTS.get(key)))
            link._validate(where)
            links.append(link)
        limits = Limits()
        if "limits" in data:
            raw = data["limits"]
            if not isinstance(raw, Mapping):
                raise ParamsError("limits", raw, "must be a table")
            _check_keys("limits", raw, required=(), allowed=_LIMIT_KEYS)
            limits = Limits.__new__(Limits)
            for key in _LIMIT_KEYS:
                object.__setattr__(limits, key, raw.get(key, getattr(Limits, key)))
            limits._validate("limits")
        return cls(links=tuple(links), gravity=data.get("gravity", 9.81), limits=limits)

    @classmethod
    def from_toml(cls, path: str | PathLike) -> "RobotParams":
        """Read parameters from a TOML file in the layout of ``docs/design.md``.

        Raises:
            ParamsError: The file is not UTF-8 text or not valid TOML (the message names
                the file), or :meth:`from_dict` refuses it.
            OSError: The file cannot be opened.
        """
        with open(path, "rb") as file:
            try:
                data = tomllib.load(file)
            except tomllib.TOMLDecodeError as error:
                raise ParamsError(str(path), "<file>", f"is not valid TOML: {error}") from None
            except UnicodeDecodeError as error:
                raise ParamsError(
                    str(path), "<file>", f"is not UTF-8 text (byte {error.start}: {error.reason})"
                ) from None
        return cls.from_dict(data)

    # Export ------------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """Return the parameters as a plain mapping that :meth:`from_dict` reads back."""
        return {
            "gravity": self.gravity,
            "links": [
                {key: getattr(link, key) for key in _LINK_KEYS} for link in self.links
            ],
            "limits": {key: getattr(self.limits, key) for key in _LIMIT_KEYS},
        }

    def to_toml(self, path: str | PathLike) -> None:
        """Write the parameters to a TOML file that :meth:`from_toml` reads back exactly.

        The layout is that of ``docs/design.md``: ``gravity``, one ``[[links]]`` table per
        link, then ``[limits]``. Floats are written with ``repr``, which round-trips.
        """
        with open(path, "w", encoding="utf-8") as file:
            file.write(self.to_toml_string())

    def to_toml_string(self) -> str:
        """Return the TOML text that :meth:`to_toml` writes."""
        data = self.to_dict()
        lines = [f"gravity = {data['gravity']!r}"]
        for link in data["links"]:
            lines += ["", "[[links]]"]
            lines += [
                f"{key} = {_toml_value(value)}" for key, value in link.items()
            ]
        lines += ["", "[limits]"]
        lines += [f"{key} = {value!r}" for key, value in data["limits"].items()]
        return "\n".join(lines) + "\n"

    def replace_link(self, index: int, **changes: Any) -> "RobotParams":
        """Return a copy with the fields of link ``index`` changed, e.g. ``mass=2.0``.

        Fields left at their defaults (``com``, ``inertia``) are recomputed from the
        new mass and length unless given.
        """
        links = list(self.links)
        link = links[index]
        keep = {}
        if "com" not in changes and link.com == link.length / 2.0 and "length" in changes:
            keep["com"] = None
        if "inertia" not in changes and (
            "mass" in changes or "length" in changes
        ) and math.isclose(link.inertia, link.mass * link.length**2 / 12.0):
            keep["inertia"] = None
        links[index] = replace(link, **{**keep, **changes})
        return replace(self, links=tuple(links))

    @property
    def total_mass(self) -> float:
        """Sum of the link masses in [kg]."""
        return sum(link.mass for link in self.links)


def _toml_value(value: Any) -> str:
    """Format a string or a float as a TOML value."""
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    return repr(float(value))


def _check_keys(
    where: str, table: Mapping[str, Any], required: Sequence[str], allowed: Sequence[str]
) -> None:
    """Raise a ParamsError for the first missing or unknown key of ``table``."""
    for key in required:
        if key not in table:
            prefix = "" if where == "<root>" else f"{where}."
            raise ParamsError(f"{prefix}{key}", None, "is missing")
    for key in table:
        if key not in allowed:
            prefix = "" if where == "<root>" else f"{where}."
            raise ParamsError(
                f"{prefix}{key}", table[key], f"is not a known key; expected one of {list(allowed)}"
            )
