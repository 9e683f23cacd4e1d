"""Robustness campaigns: the six axes of the underactuated-robot benchmarks, run on Dask.

The plant departs from the model (``departures``, ``wrappers``, ``pushes``) while the
controller keeps the nominal one; a task (``tasks``) says what a run is and when it
succeeds; a campaign (``campaign``) lays the axes (``axes``) out as cases (``cases``),
runs them on Dask distributed (``engine``) into a Parquet store (``store``), and
scores them (``scores``, ``figures``).
"""

from .axes import AXIS_NAMES, Axis, robustness_axes
from .campaign import parse_axes, robustness_cases, sweep_robustness
from .cases import Case, run_case
from .departures import (
    CoulombFriction,
    DampingShift,
    Delay,
    Departure,
    LinkScale,
    Nominal,
    TorqueNoise,
    TorqueResponse,
    VelocityNoise,
    World,
)
from .engine import SweepReport, WarmKernels, run_sweep
from .pushes import Pulse, PulseTrain, Pushes
from .scores import axis_scores, scores_table
from .store import ResultStore
from .tasks import TASKS, Outcome, ReachTask, Task, get_task, register_task
from .line_task import LineTask  # registers the line task

__all__ = [
    "AXIS_NAMES",
    "Axis",
    "Case",
    "CoulombFriction",
    "DampingShift",
    "Delay",
    "Departure",
    "LineTask",
    "LinkScale",
    "Nominal",
    "Outcome",
    "Pulse",
    "PulseTrain",
    "Pushes",
    "ReachTask",
    "ResultStore",
    "SweepReport",
    "TASKS",
    "Task",
    "TorqueNoise",
    "TorqueResponse",
    "VelocityNoise",
    "WarmKernels",
    "World",
    "axis_scores",
    "get_task",
    "parse_axes",
    "register_task",
    "robustness_axes",
    "robustness_cases",
    "run_case",
    "run_sweep",
    "scores_table",
    "sweep_robustness",
]
