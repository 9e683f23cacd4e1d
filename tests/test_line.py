"""Specification of brachio.line: the line, its grasp points, the gripper, and their TOML."""

import math

import numpy as np
import pytest

from brachio import ParamsError, RobotParams
from brachio.line import Gripper, Line, load_toml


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
