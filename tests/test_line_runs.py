"""Specification of brachio.line_runs for the sphere runs: a sphere passed, measured at every plant step."""

import numpy as np

from brachio import RobotParams
from brachio.collision import plant_clearance
from brachio.line import Gripper
from brachio.line_runs import LineRun, run_line, travel_duration
from brachio.sphere_lines import SPHERE_MARGIN, sphere_line


def test_a_line_sphere_run_passes_its_sphere_and_reports_the_clearance_of_every_plant_step():
    """Five grasps, the 0.91 m sphere between the fourth and the fifth: three catches take the robot past it;
    the summary's min_clearance is the smallest over every RK4 substep (at least 1 cm), with its time."""
    params = RobotParams.paper()
    line = sphere_line(params, count=5)
    run = LineRun("line-sphere", params, line, Gripper(), travel_duration(line), SPHERE_MARGIN)
    trajectory, summary = run_line(run)
    assert summary["catches"] == 3 and summary["misses"] == 0
    assert summary["spheres_passed"] == summary["spheres"] == 1
    times, clearance = plant_clearance(trajectory, params, line)
    assert summary["min_clearance"] == clearance.min() >= 0.01
    assert summary["min_clearance_time"] == times[np.argmin(clearance)]
    assert np.abs(trajectory.u).max() <= 30.0
