"""Specification of brachio.sphere_lines: lines with warning spheres the robot can pass."""

import math

import numpy as np
import pytest

from brachio import RobotParams
from brachio.line import catch_clearance, Sphere
from brachio.sphere_lines import LARGE, SMALL, SPHERE_MARGIN, passing_spacing, sphere_line, spheres_line

PAPER = RobotParams.paper()


def test_equal_arms_pass_at_a_half_spacing_of_l_over_root_two():
    """For arms of 1 m, the catch clearance peaks at a spacing of √2 m, where it is 0.5 m less both radii."""
    assert passing_spacing(PAPER, LARGE) == pytest.approx(math.sqrt(2.0), abs=1e-3)
    best, _ = catch_clearance(PAPER.links[0], PAPER.links[1], -math.sqrt(0.5), math.sqrt(0.5), Sphere(0.0, 0.0, LARGE))
    assert best == pytest.approx(0.5 - LARGE - 0.03, abs=1e-12)


def test_line_sphere_has_one_large_sphere_the_robot_can_pass():
    """line-sphere: 1 m spacing, one 0.91 m sphere midway between grasps √2 m apart, passable at the margin."""
    line = sphere_line(PAPER)
    assert line.count == 25 and len(line.obstacles) == 1 and line.obstacles[0].radius == LARGE
    spacings = line.spacings
    assert np.sum(np.abs(spacings - 1.0) > 1e-12) == 1
    line.check_passable(PAPER, margin=SPHERE_MARGIN)


@pytest.mark.parametrize("seed", range(5))
def test_line_spheres_is_seeded_with_three_passable_spheres(seed):
    """line-spheres: the same line for the same seed, three spheres of 0.51–0.91 m, each passable."""
    line = spheres_line(seed, PAPER)
    assert line == spheres_line(seed, PAPER)
    assert len(line.obstacles) == 3
    assert all(SMALL <= s.radius <= LARGE for s in line.obstacles)
    line.check_reachable(PAPER)
    line.check_passable(PAPER, margin=SPHERE_MARGIN)
