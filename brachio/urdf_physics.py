r"""Physical validity of a URDF before it becomes a model: masses, inertias, axes, limits.

Pinocchio reads whatever numbers a URDF holds: a negative or NaN mass, a link without
``<inertial>`` (mass 0), a zero joint axis (normalised to NaN), a lower limit above
the upper one. The model it builds then diverges at the first step, or slips NaN
through later checks. :func:`check_urdf_physics` reads the URDF's own text and refuses,
with a :class:`~brachio.exceptions.URDFError` naming the link or the joint:

- a link moved by a joint (the child of a non-fixed joint) without ``<inertial>``;
- a mass that is not finite or not > 0 [kg], on any link that declares one;
- an inertia tensor [kg·m²] with a non-finite entry, or not positive semidefinite
  (an eigenvalue below :math:`-10^{-12}\max(1, \lambda_{max})`). Semidefinite, not
  definite: a slender rod's zero moment about its own axis (brachio's own links,
  ``docs/design.md``) is physical;
- a joint axis that is not finite or has zero length;
- a ``<limit>`` whose bounds are not finite, or whose ``lower`` is above ``upper``.
  (Equal bounds stay what ``Robot.from_urdf`` reads them as: no limit.)
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np

from .exceptions import URDFError

_MOVING = ("revolute", "continuous", "prismatic", "planar", "floating")


def _floats(text: str | None, count: int, what: str, default: str | None = None) -> np.ndarray:
    """Parse ``count`` numbers from an attribute, or raise URDFError naming ``what``."""
    raw = default if text is None else text
    if raw is None:
        raise URDFError(f"{what} is missing")
    try:
        values = np.array([float(v) for v in raw.split()])
    except ValueError:
        raise URDFError(f"{what} = {raw!r}: must be {count} numbers") from None
    if values.shape != (count,):
        raise URDFError(f"{what} = {raw!r}: must be {count} numbers")
    if not np.all(np.isfinite(values)):
        raise URDFError(f"{what} = {raw!r}: must be finite")
    return values


def _check_link(link: ET.Element, moved: bool) -> None:
    name = link.get("name")
    inertial = link.find("inertial")
    if inertial is None:
        if moved:
            raise URDFError(f"link {name!r} has no <inertial>: a link moved by a joint needs a mass and an inertia")
        return
    mass_tag = inertial.find("mass")
    mass = float(_floats(None if mass_tag is None else mass_tag.get("value"), 1, f"link {name!r}: mass")[0])
    if not mass > 0.0:
        raise URDFError(f"link {name!r}: mass = {mass!r}: must be > 0 [kg]")
    tensor = inertial.find("inertia")
    if tensor is None:
        raise URDFError(f"link {name!r}: <inertial> has no <inertia>")
    keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    entries = {key: float(_floats(tensor.get(key), 1, f"link {name!r}: inertia {key}")[0]) for key in keys}
    matrix = np.array(
        [
            [entries["ixx"], entries["ixy"], entries["ixz"]],
            [entries["ixy"], entries["iyy"], entries["iyz"]],
            [entries["ixz"], entries["iyz"], entries["izz"]],
        ]
    )
    eigenvalues = np.linalg.eigvalsh(matrix)
    if eigenvalues[0] < -1e-12 * max(1.0, eigenvalues[-1]):
        raise URDFError(
            f"link {name!r}: inertia {entries}: must be positive semidefinite "
            f"(eigenvalues {np.round(eigenvalues, 12).tolist()} [kg·m²])"
        )


def _check_joint(joint: ET.Element) -> None:
    name, kind = joint.get("name"), joint.get("type")
    if kind not in _MOVING:
        return
    axis_tag = joint.find("axis")
    axis = _floats(None if axis_tag is None else axis_tag.get("xyz"), 3, f"joint {name!r}: axis", default="1 0 0")
    if not np.linalg.norm(axis) > 1e-12:
        raise URDFError(f"joint {name!r}: axis = {axis.tolist()}: must be a non-zero vector")
    limit = joint.find("limit")
    if limit is None:
        return
    bounds = {}
    for key in ("lower", "upper"):
        raw = limit.get(key)
        if raw is not None:
            bounds[key] = float(_floats(raw, 1, f"joint {name!r}: limit {key}")[0])
    lower, upper = bounds.get("lower", -math.inf), bounds.get("upper", math.inf)
    if lower > upper:
        raise URDFError(f"joint {name!r}: limit lower = {lower!r} > upper = {upper!r}: the bounds are reversed")


def check_urdf_physics(text: str, where: object = None) -> None:
    """Refuse a URDF whose masses, inertias, axes or limits are not physical (see the module).

    Args:
        text: The URDF's XML text.
        where: The file it came from, named in the error when given.

    Raises:
        URDFError: The first invalid value, naming its link or joint (and the file).
    """
    try:
        _check(text)
    except URDFError as error:
        if where is None:
            raise
        raise URDFError(f"{where}: {error}") from None


def _check(text: str) -> None:
    try:
        root = ET.fromstring(text)
    except ET.ParseError as error:
        raise URDFError(f"cannot parse URDF: not well-formed XML: {error}") from None
    moved = set()
    for joint in root.iter("joint"):
        _check_joint(joint)
        child = joint.find("child")
        if joint.get("type") in _MOVING and child is not None:
            moved.add(child.get("link"))
    for link in root.iter("link"):
        _check_link(link, link.get("name") in moved)


__all__ = ["check_urdf_physics"]
