"""Named travel scenarios along a line, and the one function that runs one.

``line-regular``: Table 1's robot, 25 grasp points 1.0 m apart. ``line-irregular``:
25 grasp points with spacings drawn from [0.5, 1.7] m by a seed. ``line``: any robot on
any line from TOML files. Each runs :class:`brachio.controllers.Brachiate` in
:func:`brachio.travel.travel` and summarises with :func:`brachio.line_metrics.summarize_travel`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

from .line import Gripper, Line
from .line_metrics import summarize_travel
from .params import RobotParams
from .trajectory import Trajectory

LINE_SCENARIOS = ("line-regular", "line-irregular", "line")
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
    """

    name: str
    params: RobotParams
    line: Line
    gripper: Gripper
    duration: float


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
    elif line is None:
        from .exceptions import ParamsError

        raise ParamsError("line", None, "the 'line' scenario needs --line FILE.toml")
    line.check_reachable(params)
    duration = travel_duration(line) if duration is None else duration
    return LineRun(name, params, line, Gripper() if gripper is None else gripper, duration)


def run_line(run: LineRun, progress: Callable[[int, int], None] | None = None) -> tuple[Trajectory, dict[str, Any]]:
    """Travel ``run`` with the gait layer; returns the trajectory and its summary."""
    from .controllers.brachiate import Brachiate
    from .travel import travel

    controller = Brachiate(run.line)
    trajectory = travel(run.params, run.line, controller, run.duration, gripper=run.gripper, progress=progress)
    trajectory.meta["swings"] = summarize_travel(trajectory, run.params)["swings"]
    return trajectory, summarize_travel(trajectory, run.params)


__all__ = ["GRASPS", "LINE_SCENARIOS", "LineRun", "line_run", "run_line", "travel_duration"]
