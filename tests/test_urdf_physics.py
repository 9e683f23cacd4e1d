"""Specification of brachio.urdf_physics: a URDF with unphysical numbers is refused, naming the link or joint."""

import pytest

from brachio import Robot, URDFError, urdf
from brachio.urdf_physics import check_urdf_physics
from reference_models import double_pendulum_urdf_path

GOOD = urdf.build()


def _with(old: str, new: str, count: int = 1) -> str:
    assert old in GOOD
    return GOOD.replace(old, new, count)


def test_brachio_and_example_robot_data_urdfs_pass():
    """The brachiator's URDF (slender rods: a zero moment about their axis) and the double pendulum pass."""
    check_urdf_physics(GOOD)
    with open(double_pendulum_urdf_path(), encoding="utf-8") as file:
        check_urdf_physics(file.read())


@pytest.mark.parametrize(
    "old, new, match",
    [
        ('<mass value="1.5"/>', '<mass value="-1.5"/>', r"link 'support_arm': mass = -1.5: must be > 0"),
        ('<mass value="1.5"/>', '<mass value="nan"/>', r"link 'support_arm': mass = 'nan': must be finite"),
        ('<mass value="1.5"/>', '<mass value="0"/>', r"link 'support_arm': mass = 0.0"),
        ('iyy="0.125"', 'iyy="-0.125"', r"link 'support_arm': inertia .* positive semidefinite"),
        ('ixy="0.0"', 'ixy="1.0"', r"link 'support_arm': inertia .* positive semidefinite"),
        ('<axis xyz="0.0 -1.0 0.0"/>', '<axis xyz="0 0 0"/>', r"joint 'joint1': axis = \[0.0, 0.0, 0.0\]: must be a non-zero"),
        ('<axis xyz="0.0 -1.0 0.0"/>', '<axis xyz="nan 1 0"/>', r"joint 'joint1': axis = 'nan 1 0': must be finite"),
        (
            'lower="-3.141592653589793" upper="3.141592653589793"',
            'lower="3.0" upper="-3.0"',
            r"joint 'joint1': limit lower = 3.0 > upper = -3.0",
        ),
    ],
)
def test_unphysical_values_are_refused_naming_the_link_or_joint(old, new, match):
    """A mass ≤ 0 or not finite, an inertia not PSD, a zero or NaN axis, reversed limits: URDFError naming where."""
    with pytest.raises(URDFError, match=match):
        check_urdf_physics(_with(old, new))


def test_a_moved_link_without_inertial_is_refused():
    """A link that a revolute joint moves needs an <inertial>; a fixed frame link (a hand) does not."""
    start = GOOD.index("<inertial>")
    end = GOOD.index("</inertial>") + len("</inertial>")
    with pytest.raises(URDFError, match=r"link 'support_arm' has no <inertial>"):
        check_urdf_physics(GOOD[:start] + GOOD[end:])


def test_robot_from_urdf_refuses_unphysical_files_naming_the_file(tmp_path):
    """Robot.from_urdf runs the check first; the error names the file it read."""
    path = tmp_path / "bad.urdf"
    path.write_text(_with('<mass value="2.0"/>', '<mass value="-2"/>'), encoding="utf-8")
    with pytest.raises(URDFError, match=r"bad\.urdf: link 'body': mass = -2.0"):
        Robot.from_urdf(path, end_effector="swing_hand")
