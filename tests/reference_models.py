r"""Reference models built from third-party robot descriptions, shared by the tests.

Import it from any test module as ``from reference_models import ...``: ``tests/`` has
no ``__init__.py``, so pytest (``rootdir``-relative, ``prepend`` import mode) puts
``tests/`` itself on ``sys.path``.

The double pendulum of example-robot-data
-----------------------------------------
``double_pendulum_description/urdf/double_pendulum.urdf`` is a fixed ``base_link``, a
revolute ``joint1`` to ``link1`` and a revolute ``joint2`` to ``link2``, both joint
axes (1, 0, 0), all origins with ``rpy = 0``. It moves in the world (y, z) plane, z
up: the plane basis is :math:`e_1 = y`, :math:`e_2 = z`, a rotation about +x is
counter-clockwise in it, and the planar coordinates of a 3D point :math:`p` are
:math:`(p_y, p_z)`. Offsets along x lie along the joint axes and drop out of the planar
dynamics, and so do the products of inertia :math:`I_{xy}, I_{xz}` (they only load the
bearings): only :math:`I_{xx}` about each COM matters. In the zero configuration both
links point up (+z): the pendulum is inverted.

Facts about that file worth knowing:

- joint 1 is not at the world origin but at (x, y, z) = (0.0060872, 0, 0.035), i.e.
  planar base (0, 0.035); joint 2 is at (0.023, 0, 0.1) in link 1, planar (0, 0.1);
- the centres of mass are off the joint axes along x (out of the plane) and barely off
  the link line in the plane (y offsets 2.2e-6 m and 1.9e-10 m);
- both joints have ``<limit lower="0" upper="0" effort="0" velocity="0"/>`` and
  ``<dynamics damping="0.05"/>``.

The URDF has no end effector. :data:`DOUBLE_PENDULUM_TIP` is (0, 0.2) in the link-2
plane: in ``meshes/link2.stl`` the bar of link 2 ends in a face at z = 0.2 (only a
5 mm wide tab goes on to z = 0.22), and 0.2 is also twice the COM height, 0.10088.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from os import PathLike

import numpy as np

from brachio.analytic import TwoLink
from brachio.params import LinkParams, RobotParams

DOUBLE_PENDULUM_URDF = "double_pendulum_description/urdf/double_pendulum.urdf"
"""Path of the double pendulum URDF relative to example-robot-data's model directory."""

DOUBLE_PENDULUM_TIP = (0.0, 0.2)
"""End effector of the double pendulum in the link-2 plane (y, z) [m]: end of the bar."""

DOUBLE_PENDULUM_TIP_3D = (0.0, 0.0, 0.2)
"""The same point in the link-2 frame of the URDF, (x, y, z) [m]."""


def double_pendulum_urdf_path() -> str:
    """Return the absolute path of example-robot-data's ``double_pendulum.urdf``."""
    import example_robot_data

    return os.path.join(
        example_robot_data.getModelPath(DOUBLE_PENDULUM_URDF), DOUBLE_PENDULUM_URDF
    )


def _floats(text: str | None, default: str) -> np.ndarray:
    return np.array([float(x) for x in (text or default).split()])


def _origin(element: ET.Element | None, where: str) -> np.ndarray:
    """Return the ``xyz`` of an ``<origin>`` (zero if absent), refusing a rotation."""
    if element is None:
        return np.zeros(3)
    rpy = _floats(element.get("rpy"), "0 0 0")
    if np.any(rpy != 0.0):
        raise ValueError(f"{where}: rpy = {rpy} is not supported, only rpy = 0")
    return _floats(element.get("xyz"), "0 0 0")


def _planar(p: np.ndarray) -> tuple[float, float]:
    """Planar coordinates (e1, e2) = (y, z) of a 3D point of the URDF."""
    return (float(p[1]), float(p[2]))


def two_link_from_double_pendulum_urdf(
    path: str | PathLike,
    tip: tuple[float, float] = DOUBLE_PENDULUM_TIP,
    gravity_vector: tuple[float, float] = (0.0, -9.81),
) -> TwoLink:
    """Build the :class:`~brachio.analytic.TwoLink` of a double pendulum URDF.

    The URDF must be a chain root link → revolute joint → link → revolute joint →
    link, with joint axes (1, 0, 0) and no rotation in any origin; the plane is the
    world (y, z) plane (module docstring).

    Args:
        path: Path of the URDF file, e.g. :func:`double_pendulum_urdf_path`.
        tip: End effector in the link-2 plane (y, z) [m].
        gravity_vector: Gravity in the plane [m/s²]; world gravity (0, 0, −9.81)
            is (0, −9.81) in the (y, z) plane.

    Raises:
        ValueError: The URDF is not such a planar double pendulum.
    """
    root = ET.parse(path).getroot()
    links = {link.get("name"): link for link in root.findall("link")}
    joints = root.findall("joint")
    children = {joint.find("child").get("link") for joint in joints}
    roots = [name for name in links if name not in children]
    if len(joints) != 2 or len(roots) != 1:
        raise ValueError(f"{path}: expected a chain of 2 joints, got {len(joints)}")
    chain = []
    parent = roots[0]
    for _ in range(2):
        (joint,) = [j for j in joints if j.find("parent").get("link") == parent]
        name = joint.get("name")
        if joint.get("type") != "revolute":
            raise ValueError(f"{path}: joint {name} is {joint.get('type')}, not revolute")
        axis = joint.find("axis")
        axis = _floats(None if axis is None else axis.get("xyz"), "1 0 0")
        if np.any(axis != [1.0, 0.0, 0.0]):
            raise ValueError(f"{path}: joint {name} axis {axis} is not (1, 0, 0)")
        parent = joint.find("child").get("link")
        chain.append((joint, links[parent]))

    def damping(joint: ET.Element) -> float:
        dynamics = joint.find("dynamics")
        return 0.0 if dynamics is None else float(dynamics.get("damping", 0.0))

    def inertial(link: ET.Element) -> tuple[float, tuple[float, float], float]:
        element = link.find("inertial")
        where = f"{path}: link {link.get('name')} inertial"
        com = _origin(element.find("origin"), where)
        mass = float(element.find("mass").get("value"))
        ixx = float(element.find("inertia").get("ixx"))
        return mass, _planar(com), ixx

    (joint1, link1), (joint2, link2) = chain
    m1, c1, i1 = inertial(link1)
    m2, c2, i2 = inertial(link2)
    return TwoLink(
        mass=(m1, m2),
        com=(c1, c2),
        inertia=(i1, i2),
        joint_offset=_planar(_origin(joint2.find("origin"), f"{path}: joint2 origin")),
        tip=tip,
        damping=(damping(joint1), damping(joint2)),
        gravity_vector=gravity_vector,
        base=_planar(_origin(joint1.find("origin"), f"{path}: joint1 origin")),
    )


def random_robot_params(rng: np.random.Generator) -> RobotParams:
    """Random but physical parameters of the 3-link robot."""
    links = []
    for name in ("support_arm", "swing_arm", "body"):
        mass = rng.uniform(0.2, 5.0)
        length = rng.uniform(0.2, 2.0)
        links.append(
            LinkParams(
                name,
                mass=mass,
                length=length,
                damping=rng.uniform(0.0, 1.0),
                com=rng.uniform(0.0, length),
                inertia=rng.uniform(0.0, 0.3) * mass * length**2,
            )
        )
    return RobotParams(links=tuple(links), gravity=rng.uniform(1.0, 20.0))
