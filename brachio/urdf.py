r"""Build the brachiation robot's URDF from its parameters, with yourdfpy.

The robot moves in the world x–z plane with z up (``docs/design.md``), so that Pinocchio's
default gravity :math:`(0, 0, -9.81)` m/s² holds. Every joint turns about
:math:`(0, -1, 0)`, which makes positive angles counter-clockwise in the (x, z) view,
as in the paper. Each link's frame has its x axis along the link, so a link of
length :math:`l` ends at :math:`(l, 0, 0)` in its own frame.

Tree (joint names in brackets)::

    world ─[joint1: θ1, passive]─ support_arm ─┬─[joint2: θ2]─ swing_arm ─ swing_hand
                                  └─ support_hand  └─[joint3: θ3]─ body

Frames ``support_hand`` (at the grip, on joint 1) and ``swing_hand`` (at the tip of
the swing arm) are fixed joints to massless links, so that Pinocchio sees them as
frames. This module does not compute dynamics.
"""

from __future__ import annotations

from os import PathLike
from pathlib import Path

import numpy as np
import yourdfpy
from lxml import etree

from .params import RobotParams

AXIS = np.array([0.0, -1.0, 0.0])
"""Axis of every joint in the world frame: positive angles turn x towards z."""

JOINT_NAMES = ("joint1", "joint2", "joint3")
"""Names of the three revolute joints, in the order of q: θ1, θ2, θ3 (the paper's joints
1–3). Pinocchio orders sibling joints by name, so these names also fix its q order."""

SUPPORT_HAND = "support_hand"
SWING_HAND = "swing_hand"

LINK_COLORS = {
    0: (0.12, 0.47, 0.71, 1.0),  # support arm: blue
    1: (0.84, 0.15, 0.16, 1.0),  # swing arm: red
    2: (0.17, 0.63, 0.17, 1.0),  # body: green
}
"""RGBA colour of each link's visual, in link order; distinct so a picture tells them apart."""

HAND_COLOR = (1.0, 0.6, 0.0, 1.0)
"""RGBA colour of the hand spheres: orange."""

LINK_RADIUS = 0.03
"""Radius of each link's visual cylinder [m]."""

HAND_RADIUS = 0.06
"""Radius of each hand's visual sphere [m]."""


def _translation(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> np.ndarray:
    """Return the 4×4 homogeneous transform of a pure translation [m]."""
    transform = np.eye(4)
    transform[:3, 3] = (x, y, z)
    return transform


def _along_x_cylinder(length: float) -> np.ndarray:
    """Pose of a URDF cylinder (axis z) laid along +x from 0 to ``length`` [m]."""
    pose = _translation(length / 2.0)
    pose[:3, :3] = [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]
    return pose


def _material(name: str, rgba: tuple[float, float, float, float]) -> yourdfpy.Material:
    return yourdfpy.Material(name=name, color=yourdfpy.Color(rgba=np.array(rgba)))


def _hand_link(name: str) -> yourdfpy.Link:
    """A massless link that carries a hand's sphere: Pinocchio reads it as a frame."""
    visual = yourdfpy.Visual(
        name=f"{name}_visual",
        origin=np.eye(4),
        geometry=yourdfpy.Geometry(sphere=yourdfpy.Sphere(radius=HAND_RADIUS)),
        material=_material("hand", HAND_COLOR),
    )
    return yourdfpy.Link(name=name, visuals=[visual])


def build_robot(params: RobotParams) -> yourdfpy.Robot:
    """Return the yourdfpy description of the robot with the given parameters.

    Args:
        params: Masses, lengths, centres of mass, inertias, damping and limits.

    Returns:
        A ``yourdfpy.Robot`` with links ``world``, the three arms, and the two hands.
    """
    limits = params.limits
    links = [yourdfpy.Link(name="world")]
    joints = []
    parents = ("world", params.links[0].name, params.links[0].name)
    origins = (np.eye(4), _translation(params.links[0].length), _translation(params.links[0].length))
    for i, link in enumerate(params.links):
        # A slender rod along x: no inertia about its own axis, I about y and z.
        inertia = np.diag([0.0, link.inertia, link.inertia])
        inertial = yourdfpy.Inertial(
            origin=_translation(link.com), mass=link.mass, inertia=inertia
        )
        visual = yourdfpy.Visual(
            name=f"{link.name}_visual",
            origin=_along_x_cylinder(link.length),
            geometry=yourdfpy.Geometry(
                cylinder=yourdfpy.Cylinder(radius=LINK_RADIUS, length=link.length)
            ),
            material=_material(f"{link.name}_color", LINK_COLORS[i]),
        )
        # The collision shape: a cylinder along the link, read as a capsule of the
        # link's radius by brachio.collision (the URDF has no capsule element).
        collision = yourdfpy.Collision(
            name=f"{link.name}_collision",
            origin=_along_x_cylinder(link.length),
            geometry=yourdfpy.Geometry(cylinder=yourdfpy.Cylinder(radius=link.radius, length=link.length)),
        )
        links.append(
            yourdfpy.Link(name=link.name, inertial=inertial, visuals=[visual], collisions=[collision])
        )
        joints.append(
            yourdfpy.Joint(
                name=JOINT_NAMES[i],
                type="revolute",
                parent=parents[i],
                child=link.name,
                origin=origins[i],
                axis=AXIS.copy(),
                dynamics=yourdfpy.Dynamics(damping=link.damping, friction=0.0),
                limit=yourdfpy.Limit(
                    effort=0.0 if i == 0 else limits.tau_max,
                    velocity=limits.v_max,
                    lower=-limits.q_max,
                    upper=limits.q_max,
                ),
            )
        )
    links += [_hand_link(SUPPORT_HAND), _hand_link(SWING_HAND)]
    joints += [
        yourdfpy.Joint(
            name=f"{SUPPORT_HAND}_fixed",
            type="fixed",
            parent=params.links[0].name,
            child=SUPPORT_HAND,
            origin=np.eye(4),
        ),
        yourdfpy.Joint(
            name=f"{SWING_HAND}_fixed",
            type="fixed",
            parent=params.links[1].name,
            child=SWING_HAND,
            origin=_translation(params.links[1].length),
        ),
    ]
    return yourdfpy.Robot(name="brachiator", links=links, joints=joints)


def build(params: RobotParams | None = None) -> str:
    """Return the URDF text of the robot, built with yourdfpy.

    Args:
        params: Robot parameters; Table 1 of the paper when omitted.

    Returns:
        The URDF as a string, with an XML declaration.
    """
    params = RobotParams.paper() if params is None else params
    urdf = yourdfpy.URDF(robot=build_robot(params), build_scene_graph=False, load_meshes=False)
    # write_xml_string() is broken in yourdfpy (docs/design.md): serialise with lxml.
    text = etree.tostring(
        urdf.write_xml(), pretty_print=True, xml_declaration=True, encoding="utf-8"
    )
    return text.decode("utf-8")


def write(params: RobotParams | None, path: str | PathLike) -> Path:
    """Write the URDF of :func:`build` to ``path`` and return the path."""
    path = Path(path)
    path.write_text(build(params), encoding="utf-8")
    return path
