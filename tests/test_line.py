"""Specification of brachio.line: the line, its grasp points, the gripper, and their TOML."""

import math

import numpy as np
import pytest

from brachio import ParamsError, RobotParams
from brachio.line import Gripper, Line, Sphere, load_toml


def test_line_holds_its_grasps_and_height():
    """A Line keeps its grasp points as floats, its height, and derives spacings and length."""
    line = Line([0, 1.0, 2.1, 2.9, 4.2], y=0.5)
    assert line.grasps == (0.0, 1.0, 2.1, 2.9, 4.2)
    assert line.y == 0.5
    assert line.count == 5
    np.testing.assert_allclose(line.spacings, [1.0, 1.1, 0.8, 1.3])
    assert line.length == pytest.approx(4.2)
    np.testing.assert_array_equal(line.point(2), [2.1, 0.5])


@pytest.mark.parametrize(
    "grasps, field, value",
    [
        ([0.0, 1.0, 1.0], "line.grasps[2]", 1.0),
        ([0.0, 2.0, 1.5], "line.grasps[2]", 1.5),
        ([0.0], "line.grasps", [0.0]),
        ([0.0, math.nan], "line.grasps[1]", math.nan),
        ([0.0, math.inf], "line.grasps[1]", math.inf),
        ([0.0, "a"], "line.grasps[1]", "a"),
    ],
)
def test_bad_grasps_are_refused_naming_index_and_value(grasps, field, value):
    """Grasps not increasing, fewer than two, or not finite numbers: a ParamsError naming the index and value."""
    with pytest.raises(ParamsError) as error:
        Line(grasps)
    assert error.value.field == field
    if isinstance(value, float) and math.isnan(value):
        assert math.isnan(error.value.value)
    else:
        assert error.value.value == value


def test_a_spacing_the_arms_cannot_span_is_refused_with_both_numbers():
    """check_reachable names the grasp, the spacing and both arm lengths."""
    params = RobotParams.paper().replace_link(0, length=0.8).replace_link(1, length=0.9)
    Line([0.0, 1.0, 2.6]).check_reachable(params)  # 1.0 and 1.6 < 1.7
    with pytest.raises(ParamsError) as error:
        Line([0.0, 1.0, 2.75]).check_reachable(params)
    assert error.value.field == "line.grasps[2]"
    message = str(error.value)
    assert "1.75" in message and "0.8 m" in message and "0.9 m" in message and "1.7" in message


def test_the_gripper_defaults_and_checks():
    """The gripper closes within 2 cm at 0.3 m/s by default; a bad setting names its field."""
    gripper = Gripper()
    assert (gripper.capture_radius, gripper.capture_speed) == (0.02, 0.3)
    assert gripper.holds(0.019, 0.29)
    assert not gripper.holds(0.021, 0.1)
    assert not gripper.holds(0.01, 0.31)
    with pytest.raises(ParamsError, match=r"gripper.capture_speed = -1.0"):
        Gripper(capture_speed=-1.0)


def test_toml_round_trip_is_exact(tmp_path):
    """to_toml_string then load_toml gives back the same line and gripper."""
    line = Line.irregular(seed=3, count=6)
    gripper = Gripper(0.03, 0.25)
    path = tmp_path / "line.toml"
    path.write_text(line.to_toml_string(gripper))
    assert load_toml(path) == (line, gripper)
    assert Line.from_toml(path) == line


def test_toml_errors_name_the_field(tmp_path):
    """An unknown key, a missing table or a bad grasp in a TOML file is a ParamsError naming it."""
    path = tmp_path / "line.toml"
    path.write_text("[line]\ngrasps = [0.0, 1.0]\nobstacles = 3\n")
    with pytest.raises(ParamsError, match="line.obstacles"):
        load_toml(path)
    path.write_text("[gripper]\ncapture_radius = 0.1\n")
    with pytest.raises(ParamsError, match="^line = None: is missing"):
        load_toml(path)
    path.write_text("[line]\ngrasps = [0.0, 1.0, 0.5]\n")
    with pytest.raises(ParamsError, match=r"line.grasps\[2\] = 0.5"):
        load_toml(path)


def test_irregular_lines_are_seeded_and_within_range():
    """Line.irregular draws spacings in [low, high] and the same seed gives the same line."""
    line = Line.irregular(seed=0, count=25)
    assert line == Line.irregular(seed=0, count=25)
    assert line != Line.irregular(seed=1, count=25)
    assert np.all((line.spacings >= 0.5) & (line.spacings <= 1.7))
    assert Line.regular(1.0, 25).grasps[-1] == 24.0


def test_obstacles_sit_on_the_line_and_round_trip_through_toml(tmp_path):
    """[[obstacles]] tables give spheres centred on the line, and the TOML round trip is exact."""
    line = Line([0.0, 1.0, 2.4, 3.4], y=0.2, obstacles=(Sphere(1.7, radius=0.455),))
    assert line.obstacles == (Sphere(1.7, 0.2, 0.455),)
    path = tmp_path / "line.toml"
    path.write_text(line.to_toml_string())
    assert Line.from_toml(path) == line


@pytest.mark.parametrize(
    "text, field",
    [
        ("[[obstacles]]\nx = 1.0\n", "obstacles[0].radius"),
        ("[[obstacles]]\nx = 1.0\nradius = -0.2\n", "obstacles[0].radius"),
        ("[[obstacles]]\nx = 1.0\nradius = 0.2\nheight = 3\n", "obstacles[0].height"),
        ("obstacles = 3\n", "obstacles"),
    ],
)
def test_bad_obstacle_tables_name_the_field(tmp_path, text, field):
    """A missing, refused or unknown key of an obstacle is a ParamsError naming it."""
    path = tmp_path / "line.toml"
    path.write_text(text + "\n[line]\ngrasps = [0.0, 2.0]\n")
    with pytest.raises(ParamsError) as error:
        load_toml(path)
    assert error.value.field == field


def test_a_grasp_too_close_to_a_sphere_is_refused_naming_both():
    """A grasp point within the sphere's radius plus the hand's room is a ParamsError naming the grasp and the sphere."""
    with pytest.raises(ParamsError, match=r"obstacles\[0\]") as error:
        Line([0.0, 1.0, 1.5], obstacles=(Sphere(1.2, radius=0.255),))
    assert error.value.field == "line.grasps[1]"


def test_a_sphere_the_arms_cannot_hold_around_is_refused_with_the_numbers():
    """Table 1 cannot hold grasps 0.51 m either side of a 0.91 m sphere (an arm crosses it); 0.7 m either
    side it keeps 1.5 cm, the most its 1 m arms and 3 cm capsules allow."""
    params = RobotParams.paper()
    tight = Line([0.0, 0.99, 2.01, 3.0], obstacles=(Sphere(1.5, radius=0.455),))
    with pytest.raises(ParamsError, match=r"cannot be passed.*grasps 1 and 2") as error:
        tight.check_passable(params)
    assert error.value.field == "obstacles[0]"
    wide = Line([0.0, 1.0, 2.4, 3.4], obstacles=(Sphere(1.7, radius=0.455),))
    wide.check_passable(params, margin=0.01)  # 1.5 cm at best: a·√(1 − a²) ≤ 0.5 m for arms of 1 m
    with pytest.raises(ParamsError, match="0.0149 m from it, where 0.02 m"):
        wide.check_passable(params, margin=0.02)


def test_a_sphere_is_between_two_grasp_points_when_its_centre_is_strictly_between_them():
    """spheres_between(i, j): a swing from grasp i to grasp j passes a sphere (either order)."""
    line = Line([0.0, 1.0, 2.5, 3.5], obstacles=[Sphere(1.75, 0.0, 0.3)])
    assert line.spheres_between(1, 2) and line.spheres_between(2, 1)
    assert not line.spheres_between(0, 1) and not line.spheres_between(2, 3)
    assert not Line([0.0, 1.0]).spheres_between(0, 1)
