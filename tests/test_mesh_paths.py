"""Specification of brachio.mesh_paths: a URDF's meshes come only from its folder, package_dirs and installed robot data."""

import os

import pytest

from brachio import Robot, URDFError, urdf
from brachio.mesh_paths import check_mesh_paths, default_package_dirs, installed_share_dirs
from reference_models import double_pendulum_urdf_path


def _urdf_with_mesh(filename: str) -> str:
    text = urdf.build()
    return text.replace('<cylinder radius="0.03" length="1.0"/>', f'<mesh filename="{filename}"/>', 1)


@pytest.fixture
def folder(tmp_path):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "arm.stl").write_bytes(b"solid arm\nendsolid arm\n")
    (tmp_path / "meshes" / "escape.stl").symlink_to("/etc/hostname")
    return tmp_path


def test_meshes_in_the_urdfs_folder_or_a_package_dir_are_allowed(folder):
    """A relative path below the URDF's folder and a package:// path in package_dirs pass."""
    check_mesh_paths(_urdf_with_mesh("meshes/arm.stl"), [], folder)
    check_mesh_paths(_urdf_with_mesh("package://meshes/arm.stl"), [folder], None)


@pytest.mark.parametrize(
    "filename, match",
    [
        ("../../../etc/hostname", r"'\.\.' is not allowed"),
        ("package://meshes/../../../../etc/hostname", r"'\.\.' is not allowed"),
        ("/etc/hostname", "resolves outside the allowed folders"),
        ("file:///etc/hostname", "resolves outside the allowed folders"),
        ("meshes/escape.stl", "resolves outside the allowed folders"),  # a symbolic link out
    ],
)
def test_a_mesh_path_out_of_the_allowed_folders_is_refused(folder, filename, match):
    """'..', an absolute path elsewhere or a link out is a URDFError naming the path, never the file's bytes."""
    with pytest.raises(URDFError, match=match) as caught:
        check_mesh_paths(_urdf_with_mesh(filename), [folder], folder)
    assert filename in str(caught.value)
    assert open("/etc/hostname").read().strip() not in str(caught.value).replace(filename, "")


def test_the_viewer_model_refuses_a_urdf_reaching_outside(folder):
    """Robot.visual_model checks the paths before Pinocchio opens any mesh."""
    path = folder / "robot.urdf"
    path.write_text(_urdf_with_mesh("/etc/hostname"), encoding="utf-8")
    robot = Robot.from_urdf(path, end_effector="swing_hand")
    with pytest.raises(URDFError, match="outside the allowed folders"):
        robot.visual_model()


def test_default_package_dirs_are_the_urdfs_folder_and_installed_robot_data():
    """No longer every folder up to '/': the URDF's folder and example-robot-data's share folder, which the double pendulum needs."""
    path = double_pendulum_urdf_path()
    dirs = default_package_dirs(path)
    assert dirs[0] == os.path.dirname(os.path.realpath(path)) and dirs[1:] == installed_share_dirs()
    assert "/" not in dirs
    assert Robot.from_urdf(path, end_effector="link2").visual_model().ngeoms == 3
