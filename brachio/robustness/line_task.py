"""The ``line`` task: ten catches in a row along ``line-regular``, while the plant departs from the model.

A run is :func:`brachio.travel.travel` of the line scenario's gait layer
(:class:`~brachio.controllers.brachiate.Brachiate`, as ``brachio simulate line-regular``
runs it) from the scenario's start, for ``duration`` seconds (1.5 s a swing and 2 s
more: 17 s for ten). The departures reach it as they reach a reach run: the plant's
parameters (model error), the wrappers between controller and plant (noise, a slow
actuator, a delay; they carry their state over a catch, :mod:`brachio.robustness.wrappers`),
and the disturbance hook (friction, pushes). The controller keeps the nominal model:
:class:`NominalGrip` gives it the nominal robot of the holding hand at every grip,
where :func:`~brachio.travel.travel` tells it the plant's. The registered ``line`` puts
reach's state observer (:data:`LINE_GAINS`) inside :class:`NominalGrip`, in front of the
gait layer; ``line-gait`` is the gait layer alone (``docs/robustness.md``).

Success: at least ``catches`` catches with no miss between
(:func:`brachio.line_metrics.summarize_travel`'s ``consecutive_catches``), no torque
or speed over its limit, no divergence. The joint angle limits are not tested: the
line's swings turn the arms through ±π (the angles are wrapped at each re-rooting).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from brachio.controllers.brachiate import Brachiate, BrachiateSettings
from brachio.controllers.observer import ObserverGains, StateObserver
from brachio.controllers.wrapper import ControllerWrapper
from brachio.exceptions import ParamsError
from brachio.line_metrics import summarize_travel
from brachio.line_runs import line_run
from brachio.robot import Robot
from brachio.trajectory import Trajectory
from brachio.travel import other_root, start_state, travel

from .departures import Disturbance
from .robust import REACH_GAINS
from .tasks import Outcome, Task, register_task

LINE_PRESET = "brachiate"
"""The line task's one controller: the gait layer with its default settings."""


class NominalGrip(ControllerWrapper):
    """Tells ``inner`` of each grip with the nominal robot of the holding hand instead of the plant's.

    Args:
        inner: The gait layer.
        robot: The nominal robot rooted at hand A; hand B's is :func:`brachio.travel.other_root` of it.
    """

    def __init__(self, inner: Any, robot: Robot) -> None:
        super().__init__(inner)
        self.roots = (robot, other_root(robot))

    def on_grip(self, grip: Any) -> None:
        super().on_grip(dataclasses.replace(grip, robot=self.roots[grip.hand]))

    def expect_delay(self, delay: float) -> None:
        """Tell ``inner`` the sensor delay [s] when it can predict over it (a StateObserver); else nothing."""
        expect_delay = getattr(self.inner, "expect_delay", None)
        if callable(expect_delay):
            expect_delay(delay)


class LineTask(Task):
    """``line``: ``catches`` consecutive catches along a line scenario (``line-regular``).

    Args:
        scenario: The line scenario (:func:`brachio.line_runs.line_run`).
        catches: Catches in a row that make a success, ≥ 1.
        name: The task's name.
    """

    preset = LINE_PRESET
    control_interval = 0.02

    def __init__(
        self, scenario: str = "line-regular", catches: int = 10, name: str = "line", observer: ObserverGains | None = None
    ) -> None:
        if isinstance(catches, bool) or not isinstance(catches, int) or catches < 1:
            raise ParamsError("catches", catches, "must be an integer >= 1")
        if observer is not None and not isinstance(observer, ObserverGains):
            raise ParamsError("observer", observer, "must be an ObserverGains or None")
        self.scenario, self.catches, self.name, self.observer = scenario, catches, name, observer
        self.line = line_run(scenario).line
        if catches > self.line.count - 2:
            raise ParamsError("catches", catches, f"must leave the line's {self.line.count} grasps room (<= {self.line.count - 2})")
        self.duration = 1.5 * catches + 2.0

    def __repr__(self) -> str:
        return f"LineTask(scenario={self.scenario!r}, catches={self.catches!r}, name={self.name!r}, observer={self.observer!r})"

    def starts(self) -> dict[str, np.ndarray]:
        from brachio.params import RobotParams

        return {self.scenario: start_state(RobotParams.paper(), self.line)}

    def controller(self, robot: Robot, preset: str) -> Any:
        """The gait layer (``preset`` must be :data:`LINE_PRESET`) on the nominal ``robot``, behind ``observer`` when set.

        The observer sits inside :class:`NominalGrip`, so that it too gets the nominal
        robot of the holding hand at each catch (where its estimate restarts).
        """
        if preset != LINE_PRESET:
            raise ParamsError("preset", preset, f"the line task has one controller, {LINE_PRESET!r}")
        gait = Brachiate(self.line, BrachiateSettings())
        return NominalGrip(gait if self.observer is None else StateObserver(gait, robot, self.observer), robot)

    def run(
        self, plant: Robot, controller: Any, x0: np.ndarray, disturbance: Disturbance | None, duration: float | None = None
    ) -> Trajectory:
        """Travel the line on ``plant``'s parameters (:func:`brachio.travel.travel`), for the task's duration [s] by default."""
        duration = self.duration if duration is None else duration
        return travel(plant.params, self.line, controller, duration, x0=x0, dt=self.dt,
                      control_interval=self.control_interval, disturbance=disturbance)  # fmt: skip

    def warm_up(self, robot: Robot) -> None:
        """0.1 s of travel from the start: the gait layer's first plan loads its kernels."""
        self.run(robot, self.controller(robot, self.preset), next(iter(self.starts().values())), None, duration=0.1)

    def evaluate(self, trajectory: Trajectory, robot: Robot) -> Outcome:
        summary = summarize_travel(trajectory, robot.params)
        figures = {
            "catches": float(summary["catches"]),
            "misses": float(summary["misses"]),
            "consecutive_catches": float(summary["consecutive_catches"]),
            "max_abs_v": float(np.max(np.abs(trajectory.v))),
            "max_abs_u": float(np.max(np.abs(trajectory.u))) if trajectory.u.size else 0.0,
            "fallbacks": float(summary["fallbacks"]),
        }
        tolerance = 1e-9
        reason = ""
        if not trajectory.success:
            reason = "; ".join(trajectory.failures)
        elif np.any(np.abs(trajectory.v) > robot.v_max + tolerance):
            reason = f"speed limit: max |θ̇| = {figures['max_abs_v']:.3f} rad/s"
        elif trajectory.u.size and np.any(np.abs(trajectory.u) > robot.tau_max + tolerance):
            reason = f"torque limit: max |τ| = {figures['max_abs_u']:.3f} N·m"
        elif summary["consecutive_catches"] < self.catches:
            reason = f"{summary['consecutive_catches']} catches in a row ({summary['catches']} caught, {summary['misses']} missed)"
        return Outcome(not reason, reason, figures)


LINE_GAINS = dataclasses.replace(REACH_GAINS, offset=0.5, persistent=True, cancel=True)
"""The ``line`` task's observer: reach's (speeds from the exact angles through the model and the measured ones
where a torque noise shows, the actuator estimate), and a torque-offset estimate d̂ taken off the commands
that learns only the part of the defect that persists from call to call (a push, not a white torque noise:
``persistent``; pushes 0.65 → 0.90 on runs 0–19, torque noise unchanged on 10 seeds, ``docs/robustness.md``)."""

register_task(LineTask(observer=LINE_GAINS))
register_task(LineTask(name="line-gait"))  # the gait layer alone, to measure what the observer adds

__all__ = ["LINE_GAINS", "LINE_PRESET", "LineTask", "NominalGrip"]
