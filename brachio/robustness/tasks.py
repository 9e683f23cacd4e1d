"""Tasks a robustness campaign scores: what a run is, and when it succeeds.

A :class:`Task` is a small pluggable object: its starts, its duration, its default
preset, how it runs one start (by default :func:`brachio.simulate` with the NMPC of the
preset) and its success test. :data:`TASKS` holds the registered ones;
:func:`register_task` adds another (the ``line`` task registers itself this way).
"""

from __future__ import annotations

import abc
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from brachio.controllers import NMPC, NMPCSettings
from brachio.exceptions import ParamsError
from brachio.experiments import REACH_DISTANCE, REACH_SPEED
from brachio.robot import Robot
from brachio.scenarios import SCENARIOS
from brachio.simulate import simulate
from brachio.trajectory import Trajectory

from .departures import Disturbance
from .robust import RobustSettings, reach_robust, robust_controller


@dataclass(frozen=True)
class Outcome:
    """How one run went.

    Attributes:
        success: The task's test passed.
        reason: Why not (empty on success).
        figures: Named scalars of the run (errors [m], speeds [m/s], ...).
    """

    success: bool
    reason: str = ""
    figures: dict[str, float] = field(default_factory=dict)


class Task(abc.ABC):
    """A task: starts, a duration, a controller preset, a run and a success test.

    Attributes:
        name: Identifier (``brachio sweep robustness --task NAME``).
        preset: The controller preset used when a sweep names none.
        duration: Simulated time of a run [s].
        dt: Sampling time [s]; control_interval: the controller's period [s].
        robust: The margin and observer the task's controller adds to the preset's NMPC
            (:func:`~brachio.robustness.robust.robust_controller`); None is the bare NMPC.
    """

    name: str
    preset: str
    duration: float
    dt: float = 0.01
    control_interval: float = 0.02
    robust: RobustSettings | None = None

    @abc.abstractmethod
    def starts(self) -> dict[str, np.ndarray]:
        """Initial states (θ, θ̇) [rad, rad/s] by name; every one must succeed."""

    def controller(self, robot: Robot, preset: str) -> Any:
        """The controller of ``preset`` on the nominal ``robot``: its NMPC, behind ``robust`` when set."""
        settings = NMPCSettings.preset(preset)
        if settings.control_interval != self.control_interval:
            raise ParamsError("preset", preset, f"calls every {settings.control_interval} s, the task every {self.control_interval} s")
        return NMPC(robot, settings) if self.robust is None else robust_controller(robot, preset, self.robust)

    def run(self, plant: Robot, controller: Any, x0: np.ndarray, disturbance: Disturbance | None) -> Trajectory:
        """Simulate one start on ``plant`` (through :func:`brachio.simulate`)."""
        return simulate(
            plant, x0, controller, self.duration, dt=self.dt, control_interval=self.control_interval,
            disturbance=disturbance,
        )  # fmt: skip

    @abc.abstractmethod
    def evaluate(self, trajectory: Trajectory, robot: Robot) -> Outcome:
        """The success test of one run, against the nominal ``robot``'s limits."""

    def warm_up(self, robot: Robot) -> None:
        """Compile or load the kernels a run needs: 0.1 s of the first start, then one call from outside the limits.

        That call's state (angles at their upper bounds, speeds of 5 rad/s outwards)
        gives an infeasible QP, so that the NMPC's elastic (soft-limit) path is loaded
        too: its first solve took 0.9–2.5 s, in every forked run that met one.
        """
        x0 = next(iter(self.starts().values()))
        simulate(robot.copy(), x0, self.controller(robot, self.preset), 0.1, dt=self.dt,
                 control_interval=self.control_interval)  # fmt: skip
        outside = np.concatenate([np.where(np.isfinite(robot.q_upper), robot.q_upper - 1e-3, 0.0), np.full(robot.nv, 5.0)])
        controller = self.controller(robot, self.preset)
        reset = getattr(controller, "reset", None)
        if callable(reset):
            reset(outside)
        controller(0.0, outside)


def limits_outcome(trajectory: Trajectory, robot: Robot) -> tuple[str, dict[str, float]]:
    """Whether the run kept the joint, speed and torque limits: (reason or "", figures)."""
    figures = {
        "max_abs_q": float(np.max(np.abs(trajectory.q))),
        "max_abs_v": float(np.max(np.abs(trajectory.v))),
        "max_abs_u": float(np.max(np.abs(trajectory.u))) if trajectory.u.size else 0.0,
        "fallbacks": float(len(trajectory.failed_steps)),
    }
    tolerance = 1e-9
    if not trajectory.success:
        return "; ".join(trajectory.failures), figures
    if np.any(trajectory.q > robot.q_upper + tolerance) or np.any(trajectory.q < robot.q_lower - tolerance):
        return f"joint limit: max |θ| = {figures['max_abs_q']:.4f} rad", figures
    if np.any(np.abs(trajectory.v) > robot.v_max + tolerance):
        return f"speed limit: max |θ̇| = {figures['max_abs_v']:.3f} rad/s", figures
    if trajectory.u.size and np.any(np.abs(trajectory.u) > robot.tau_max + tolerance):
        return f"torque limit: max |τ| = {figures['max_abs_u']:.3f} N·m", figures
    return "", figures


class ReachTask(Task):
    """``reach``: from the paper's two states, the hand at the grip at the end, limits kept.

    Its controller is the preset's NMPC behind ``robust``: by default the state
    observer with the actuator estimate and the joint angle bounds held 0.2 rad off
    their limits until the pushes are over (:func:`~brachio.robustness.robust.reach_robust`
    of the duration); ``reach-nmpc`` is the same task with the bare NMPC,
    ``reach-constant`` with the observer and the preset's constant margin.

    Success: after ``duration`` seconds the swing hand is within ``distance`` [m] of the
    target (the grip, (0, 0)) and slower than ``speed`` [m/s], and no joint angle, joint
    speed or torque ever left its limit, and the plant did not diverge.
    """

    preset = "reach"

    def __init__(
        self, duration: float = 5.0, distance: float = REACH_DISTANCE, speed: float = REACH_SPEED,
        target: tuple[float, float] = (0.0, 0.0), name: str = "reach",
        robust: RobustSettings | None | str = "scheduled",
    ) -> None:  # fmt: skip
        self.name = name
        if isinstance(robust, str) and robust == "scheduled":
            robust = reach_robust(duration) if isinstance(duration, (int, float)) else RobustSettings()
        if robust is not None and not isinstance(robust, RobustSettings):
            raise ParamsError("robust", robust, "must be a RobustSettings, None or \"scheduled\"")
        self.robust = robust
        for label, value in (("duration", duration), ("distance", distance), ("speed", speed)):
            if not (isinstance(value, (int, float)) and np.isfinite(value) and value > 0):
                raise ParamsError(label, value, "must be a positive number")
        self.duration = float(duration)
        self.distance = float(distance)
        self.speed = float(speed)
        self.target = np.asarray(target, dtype=float)

    def __repr__(self) -> str:
        return (
            f"ReachTask(duration={self.duration!r}, distance={self.distance!r}, speed={self.speed!r}, "
            f"target={tuple(self.target.tolist())!r}, name={self.name!r}, robust={self.robust!r})"
        )

    def starts(self) -> dict[str, np.ndarray]:
        return {name: SCENARIOS[name].initial_state for name in ("paper-1", "paper-2")}

    def evaluate(self, trajectory: Trajectory, robot: Robot) -> Outcome:
        reason, figures = limits_outcome(trajectory, robot)
        error = float(np.linalg.norm(trajectory.ee[-1] - self.target))
        speed = float(np.linalg.norm(trajectory.ee_vel[-1]))
        figures.update(final_error=error, final_speed=speed)
        if not reason and trajectory.duration < self.duration - 1e-9:
            reason = f"ended early at {trajectory.duration:.3f} s"
        if not reason and error > self.distance:
            reason = f"hand {error:.4f} m from the target"
        if not reason and speed > self.speed:
            reason = f"hand at {speed:.4f} m/s"
        return Outcome(not reason, reason, figures)


TASKS: dict[str, Task] = {}
"""The registered tasks by name."""


def register_task(task: Task) -> Task:
    """Add ``task`` to :data:`TASKS` under its name (replacing one of the same name)."""
    if not isinstance(task, Task):
        raise ParamsError("task", task, "must be a brachio.robustness.Task")
    TASKS[task.name] = task
    return task


def get_task(name: "str | Task") -> Task:
    """The registered task called ``name`` (a :class:`Task` itself is returned as it is).

    Raises:
        ParamsError: No task has that name.
    """
    if isinstance(name, Task):
        return name
    if name not in TASKS:
        raise ParamsError("task", name, f"must be one of {sorted(TASKS)}")
    return TASKS[name]


register_task(ReachTask())
register_task(ReachTask(name="reach-nmpc", robust=None))  # the bare NMPC, to measure what the observer and margin add
register_task(ReachTask(name="reach-constant", robust=RobustSettings()))  # the observer, the preset's constant margin

__all__ = ["Outcome", "ReachTask", "TASKS", "Task", "get_task", "limits_outcome", "register_task"]
