"""Specification of brachio.urdf: the URDF built with yourdfpy from RobotParams."""

import io
from pathlib import Path

import numpy as np
import pytest
import yourdfpy

from brachio import LinkParams, Limits, RobotParams, urdf

ROOT = Path(__file__).resolve().parents[1]


def _load(text: str) -> yourdfpy.URDF:
    return yourdfpy.URDF.load(io.BytesIO(text.encode()), build_scene_graph=False, load_meshes=False)


@pytest.fixture(scope="module")
def custom_params():
    return RobotParams(
        links=(
            LinkParams("arm_a", 1.2, 0.9, 0.05, com=0.3, inertia=0.02),
            LinkParams("arm_b", 1.1, 1.2, 0.07),
            LinkParams("torso", 2.5, 1.3, 0.3, com=0.9, inertia=0.2),
        ),
        limits=Limits(q_max=2.0, v_max=10.0, tau_max=15.0),
    )


def test_committed_urdf_is_table_1():
    """urdf/brachiator.urdf is exactly what build(RobotParams.paper()) gives."""
    committed = (ROOT / "urdf" / "brachiator.urdf").read_text(encoding="utf-8")
    assert committed == urdf.build(RobotParams.paper())


def test_joints_are_revolute_with_limits_and_damping(custom_params):
    """Three revolute joints about (0, −1, 0) carry the limits and each link's damping."""
    robot = _load(urdf.build(custom_params)).robot
    joints = {joint.name: joint for joint in robot.joints}
    for i, name in enumerate(urdf.JOINT_NAMES):
        joint = joints[name]
        assert joint.type == "revolute"
        np.testing.assert_array_equal(joint.axis, [0.0, -1.0, 0.0])
        assert float(joint.dynamics.damping) == custom_params.links[i].damping
        assert joint.limit.lower == -2.0 and joint.limit.upper == 2.0
        assert joint.limit.velocity == 10.0
        assert joint.limit.effort == (0.0 if i == 0 else 15.0)
    assert joints["joint2"].parent == joints["joint3"].parent == "arm_a"
    np.testing.assert_allclose(joints["joint2"].origin[:3, 3], [0.9, 0.0, 0.0])
    np.testing.assert_allclose(joints["joint3"].origin[:3, 3], [0.9, 0.0, 0.0])


def test_inertials_come_from_params(custom_params):
    """Each link's mass, centre of mass and inertia about the joint axis are the parameters'."""
    robot = _load(urdf.build(custom_params)).robot
    links = {link.name: link for link in robot.links}
    for params in custom_params.links:
        inertial = links[params.name].inertial
        assert inertial.mass == params.mass
        np.testing.assert_allclose(inertial.origin[:3, 3], [params.com, 0.0, 0.0])
        assert inertial.inertia[1, 1] == pytest.approx(params.inertia)


def test_hand_frames_and_visuals():
    """A cylinder per link in distinct colours, an orange sphere per hand, hand frames in place."""
    robot = _load(urdf.build()).robot
    links = {link.name: link for link in robot.links}
    colours = set()
    for params in RobotParams.paper().links:
        (visual,) = links[params.name].visuals
        assert visual.geometry.cylinder.length == params.length
        colours.add(tuple(visual.material.color.rgba))
    assert len(colours) == 3
    for hand in (urdf.SUPPORT_HAND, urdf.SWING_HAND):
        (visual,) = links[hand].visuals
        assert visual.geometry.sphere.radius == urdf.HAND_RADIUS
    joints = {joint.name: joint for joint in robot.joints}
    np.testing.assert_allclose(joints["swing_hand_fixed"].origin[:3, 3], [1.0, 0.0, 0.0])
    assert joints["swing_hand_fixed"].parent == "swing_arm"
    assert joints["support_hand_fixed"].parent == "support_arm"


def test_write_creates_the_file(tmp_path):
    """write() saves the text of build() and returns the path."""
    path = urdf.write(None, tmp_path / "robot.urdf")
    assert path.read_text(encoding="utf-8") == urdf.build()
