"""A robot's visual and collision geometry, from its URDF, on its Pinocchio model (for viewers and clearances).

The meshes' ``package://`` paths are resolved in the robot's ``package_dirs`` and may not
leave them (:mod:`brachio.mesh_paths`); the links' capsules are read by :mod:`brachio.collision`.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import pinocchio as pin

from .exceptions import URDFError
from .mesh_paths import check_mesh_paths

if TYPE_CHECKING:  # pragma: no cover
    from .robot import Robot


def geometry_model(robot: "Robot", kind: pin.GeometryType) -> pin.GeometryModel:
    """The URDF's geometry of ``kind`` (VISUAL or COLLISION) on the robot's model.

    Raises:
        URDFError: A mesh of the URDF cannot be found in ``robot.package_dirs``, or its
            path leaves the allowed folders.
    """
    check_mesh_paths(robot.urdf, robot.package_dirs, None if robot.urdf_path is None else Path(robot.urdf_path).parent)
    try:
        return pin.buildGeomFromUrdfString(robot.model, robot.urdf, kind, package_dirs=robot.package_dirs)
    except ValueError as error:  # Pinocchio's word for a mesh it cannot find
        raise URDFError(
            f"{error} (looked in package_dirs = {robot.package_dirs}; pass "
            "Robot.from_urdf(..., package_dirs=[...]))"
        ) from None


__all__ = ["geometry_model"]
