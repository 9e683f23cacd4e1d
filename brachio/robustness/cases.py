"""One run of a sweep: a :class:`Case` (plain, picklable data) and :func:`run_case`, its row.

A case names a task, one of its starts, a departure, a seed, a controller preset and
the nominal robot; :func:`run_case` builds everything from it through the public API
(``Robot``, the task's controller, :func:`brachio.simulate`) and returns one row of the
results table. A run never raises: an error becomes a failed row that says why.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import socket
import time
import zlib
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from brachio.params import RobotParams
from brachio.robot import Robot

from .budget import BudgetExceeded, call_with_budget
from .departures import Departure, Nominal
from .tasks import Outcome, Task, get_task

FIGURES = ("final_error", "final_speed", "max_abs_q", "max_abs_v", "max_abs_u", "fallbacks")
"""Figures every row has a column for (NaN when the task does not report one)."""


@dataclass(frozen=True)
class Case:
    """One run: a start of a task, on a plant departing from the model, with a seed.

    Attributes:
        task: Name of a registered task (:data:`brachio.robustness.tasks.TASKS`), or a
            task itself (which the workers then need not have registered).
        start: Name of one of the task's starts.
        departure: How the plant departs (:class:`~brachio.robustness.departures.Departure`).
        seed: Seed of the departure's random draws.
        preset: Controller preset; ``""`` is the task's own.
        robot: The nominal robot's parameters; None is Table 1.
        axis, parameter, level, value: Where the case sits in a campaign (labels only).
    """

    task: str | Task
    start: str
    departure: Departure = field(default_factory=Nominal)
    seed: int = 0
    preset: str = ""
    robot: RobotParams | None = None
    axis: str = ""
    parameter: str = ""
    level: int = 0
    value: float = 0.0

    @property
    def case_id(self) -> str:
        """A stable identifier of everything that makes the run (16 hex digits)."""
        robot = "" if self.robot is None else self.robot.to_toml_string()
        text = "|".join(map(str, (self.task, self.start, repr(self.departure), self.seed, self.preset, robot,
                                  self.axis, self.parameter, self.level, self.value)))  # fmt: skip
        return hashlib.sha1(text.encode()).hexdigest()[:16]

    def rng(self) -> np.random.Generator:
        """The generator of the departure's draws: the same for every start of a trial."""
        labels = (zlib.crc32(self.axis.encode()), zlib.crc32(self.parameter.encode()), self.level, self.seed)
        return np.random.default_rng([int(v) & 0xFFFFFFFF for v in labels])


_ROBOTS: dict[str, Robot] = {}


def _nominal(params: RobotParams | None) -> Robot:
    """The nominal robot, built once per process."""
    key = "" if params is None else params.to_toml_string()
    if key not in _ROBOTS:
        _ROBOTS[key] = Robot(params)
    return _ROBOTS[key]


RUN_BUDGET = 60.0
"""Default wall-time budget of a run [s]: a 5 s task whose controller needs more than
this (on average over 0.2 s a call of 20 ms) has failed as a real-time controller."""


def _outcome(case: Case) -> Outcome:
    """Simulate ``case`` and test it."""
    task = get_task(case.task)
    robot = _nominal(case.robot)
    controller = task.controller(robot, case.preset or task.preset)
    world = case.departure.apply(robot, controller, case.rng(), task.dt)
    plant = robot.copy() if world.plant is robot else world.plant
    trajectory = task.run(plant, world.controller, task.starts()[case.start], world.disturbance)
    return task.evaluate(trajectory, robot)


def run_case(case: Case, budget: float | None = RUN_BUDGET) -> dict[str, Any]:
    """Run ``case`` and return its row: the case, the outcome, the figures, where and how long.

    Args:
        case: The run.
        budget: Wall-time budget [s] (:func:`~brachio.robustness.budget.call_with_budget`);
            a run over it fails with the reason ``"timeout: ..."``. None runs in this
            process, unbounded.
    """
    start = time.perf_counter()
    try:
        outcome = _outcome(case) if budget is None else call_with_budget(_outcome, case, budget)
    except BudgetExceeded as error:
        outcome = Outcome(False, f"timeout: {error}")
    except Exception as error:  # a run never kills a sweep: it is a failed row
        outcome = Outcome(False, f"error: {type(error).__name__}: {error}"[:300])
    row: dict[str, Any] = {
        "case_id": case.case_id,
        "task": case.task.name if isinstance(case.task, Task) else case.task,
        "preset": case.preset,
        "axis": case.axis,
        "parameter": case.parameter,
        "level": int(case.level),
        "value": float(case.value),
        "seed": int(case.seed),
        "start": case.start,
        "departure": repr(case.departure),
        "success": bool(outcome.success),
        "reason": outcome.reason,
    }
    for name in FIGURES:
        row[name] = float(outcome.figures.get(name, math.nan))
    row["figures"] = json.dumps(outcome.figures)
    row["wall_time"] = time.perf_counter() - start
    row["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    row["finished_at"] = time.time()
    return row


__all__ = ["Case", "FIGURES", "RUN_BUDGET", "run_case"]
