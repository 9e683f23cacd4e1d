"""Specification of brachio.geometry: a URDF's meshes on the robot's model."""

from __future__ import annotations

import pytest
from reference_models import double_pendulum_urdf_path

from brachio import Robot, URDFError


def test_meshes_are_found_beside_the_urdf_or_named_when_missing():
    """The double pendulum's package:// meshes resolve from its file; a wrong package_dirs is named."""
    path = double_pendulum_urdf_path()
    assert Robot.from_urdf(path, end_effector="link2").visual_model().ngeoms == 3
    robot = Robot.from_urdf(path, end_effector="link2", package_dirs=["/nonexistent"])
    with pytest.raises(URDFError, match=r"base_link\.stl.*/nonexistent"):
        robot.visual_model()
