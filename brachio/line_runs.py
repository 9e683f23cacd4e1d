"""Named travel scenarios along a line, and the one function that runs one.

``line-regular``: Table 1's robot, 25 grasp points 1.0 m apart. ``line-irregular``:
25 grasp points with spacings drawn from [0.5, 1.7] m by a seed. ``line``: any robot on
any line from TOML files. Each runs :class:`brachio.controllers.Brachiate` in
:func:`brachio.travel.travel` and summarises with :func:`brachio.line_metrics.summarize_travel`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Callable

import numpy as np

from .collision import plant_clearance
from .controllers.brachiate import Brachiate, BrachiateSettings
from .exceptions import ParamsError
from .line import Gripper, Line
from .sphere_lines import SPHERE_MARGIN, sphere_line, spheres_line
from .line_metrics import summarize_travel
from .params import RobotParams
from .trajectory import Trajectory
from .travel import travel

LINE_SCENARIOS = ("line-regular", "line-irregular", "line-sphere", "line-spheres", "line")
"""Scenario names of the ``brachio simulate`` command that travel along a line."""

GRASPS = 25
"""Grasp points of the two built-in lines."""


@dataclass(frozen=True)
class LineRun:
    """A travel to run: robot, line, gripper and duration.

    Attributes:
        name: Scenario name.
        params: The robot.
        line: The line.
        gripper: Capture radius and speed.
        duration: Simulated time [s].
        margin: Clearance [m] the swing keeps from the line's spheres.
    """

    name: str
    params: RobotParams
    line: Line
    gripper: Gripper
    duration: float
    margin: float = 0.02


def travel_duration(line: Line) -> float:
    """Default simulated time [s] of a travel: 1.5 s per swing (a planned swing is 1 s) and 2 s more."""
    return 1.5 * (line.count - 1) + 2.0


def line_run(
    name: str,
    seed: int = 0,
    params: RobotParams | None = None,
    line: Line | None = None,
    gripper: Gripper | None = None,
    duration: float | None = None,
) -> LineRun:
    """The :class:`LineRun` of a scenario name (``line`` needs ``line``; ``params`` defaults to Table 1)."""
    params = RobotParams.paper() if params is None else params
    if name == "line-regular":
        line = Line.regular(1.0, GRASPS)
    elif name == "line-irregular":
        line = Line.irregular(seed, GRASPS)
    elif name == "line-sphere":
        line = sphere_line(params, GRASPS)
    elif name == "line-spheres":
        line = spheres_line(seed, params, GRASPS)
    elif line is None:
        raise ParamsError("line", None, "the 'line' scenario needs --line FILE.toml")
    line.check_reachable(params)
    margin = SPHERE_MARGIN if name in ("line-sphere", "line-spheres") else 0.02
    line.check_passable(params, margin=margin)  # says so at the start, with the numbers
    duration = travel_duration(line) if duration is None else duration
    return LineRun(name, params, line, Gripper() if gripper is None else gripper, duration, margin)


def run_line(run: LineRun, progress: Callable[[int, int], None] | None = None) -> tuple[Trajectory, dict[str, Any]]:
    """Travel ``run`` with the gait layer; returns the trajectory and its summary (:func:`summarize_run`)."""
    settings = BrachiateSettings()
    controller = Brachiate(run.line, replace(settings, nmpc=replace(settings.nmpc, clearance_margin=run.margin)))
    trajectory = travel(run.params, run.line, controller, run.duration, gripper=run.gripper, progress=progress)
    return trajectory, summarize_run(run, trajectory)


def summarize_run(run: LineRun, trajectory: Trajectory) -> dict[str, Any]:
    """The summary of a travel ``trajectory`` of ``run`` (:func:`brachio.line_metrics.summarize_travel`) and,
    on a line with spheres, ``min_clearance`` [m] over every plant step and its time [s],
    ``spheres_passed`` (spheres behind the farthest grip), ``spheres`` and ``soft_qps``.
    Sets ``trajectory.meta["swings"]`` (and ``["min_clearance"]``)."""
    summary = summarize_travel(trajectory, run.params)
    trajectory.meta["swings"] = summary["swings"]
    if run.line.obstacles:  # at every plant step (RK4 substep), not only at the samples
        times, clearance = plant_clearance(trajectory, run.params, run.line)
        lowest = int(np.argmin(clearance))
        summary["min_clearance"] = float(clearance[lowest])
        summary["min_clearance_time"] = float(times[lowest])
        trajectory.meta["min_clearance"] = summary["min_clearance"]
        reached = float(np.max(trajectory.grip[:, 0]))  # the farthest grip held
        summary["spheres_passed"] = sum(sphere.x < reached for sphere in run.line.obstacles)
        summary["spheres"] = len(run.line.obstacles)
        soft = trajectory.stats.get("soft_qps")
        summary["soft_qps"] = 0 if soft is None else int(np.nansum(soft))
    return summary


__all__ = ["GRASPS", "LINE_SCENARIOS", "LineRun", "line_run", "run_line", "summarize_run", "travel_duration"]
