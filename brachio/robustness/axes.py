r"""The six robustness axes of the underactuated-robot benchmarks, set for brachio's robot.

Each axis is a grid of *trials*: a (parameter, level) at which the plant departs from
the model in one way, run at ``seeds`` seeds. A seed succeeds when every start of the
task succeeds; a trial passes when more than half its seeds succeed (with one seed:
when it succeeds). An axis' score is the fraction of its trials that pass.

The benchmarks' ranges are set for 6 N·m motors; the factor :math:`\tau_{max}/6`
carries them over to the robot's own torque limit (5 for the 30 N·m of Table 1).

=================  =====================================================  ===============
axis               departure at a level                                    trials × seeds
=================  =====================================================  ===============
model_error        mass, centre of mass, inertia of each link × 0.75–1.25  13 × 21 levels
                   (one at a time); each joint's damping −0.1…+0.1
                   N·m·s/rad; Coulomb friction 0…0.2·τmax/6 N·m on every
                   joint
velocity_noise     Gaussian σ = 0…0.5 rad/s on the measured speeds          21 × 10
torque_noise       Gaussian σ = 0…1.1·τmax/6 N·m on the applied torques     21 × 10
torque_response    τ ← τ + k(τ_cmd − τ) per call, k = 0.1…2.0               21
delay              the state seen 0…40 ms late                              21
pushes             3 pulses per joint and a push on the body, random        50
=================  =====================================================  ===============
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from brachio.exceptions import ParamsError
from brachio.robot import Robot

from .departures import (
    LINK_FIELDS,
    CoulombFriction,
    DampingShift,
    Delay,
    Departure,
    LinkScale,
    TorqueNoise,
    TorqueResponse,
    VelocityNoise,
)
from .pushes import Pushes

AXIS_NAMES = ("model_error", "velocity_noise", "torque_noise", "torque_response", "delay", "pushes")
"""The six axes, in the benchmarks' order."""


@dataclass(frozen=True)
class Axis:
    """One axis: its trials' parameters and levels, the seeds per trial, and the departure of each.

    Attributes:
        name: One of :data:`AXIS_NAMES` (or a user's own).
        grids: Per parameter that departs (``"mass[1]"``, ...; ``""`` when only one),
            its levels: the departure's size from none to the largest.
        seeds: Runs per trial (random departures); a trial passes when more than half succeed.
        make: ``make(parameter, value) -> Departure``.
        unit: Unit of the levels, for tables and figures.
    """

    name: str
    grids: tuple[tuple[str, tuple[float, ...]], ...]
    seeds: int
    make: Callable[[str, float], Departure]
    unit: str = ""

    def __post_init__(self) -> None:
        if not self.grids or not all(levels for _, levels in self.grids):
            raise ParamsError(f"{self.name}.grids", self.grids, "an axis needs a parameter and a level")
        if not (isinstance(self.seeds, int) and self.seeds >= 1):
            raise ParamsError(f"{self.name}.seeds", self.seeds, "must be an integer >= 1")

    @property
    def trials(self) -> int:
        """Number of trials (levels of every parameter)."""
        return sum(len(levels) for _, levels in self.grids)


def _model_error(parameter: str, value: float) -> Departure:
    kind, joint = parameter.rstrip("]").split("[") if "[" in parameter else (parameter, "0")
    if kind in LINK_FIELDS:
        return LinkScale(int(joint), kind, value)
    if kind == "damping":
        return DampingShift(int(joint), value)
    return CoulombFriction(value)


def robustness_axes(
    robot: Robot | None = None,
    duration: float = 5.0,
    levels: int = 21,
    noise_seeds: int = 10,
    push_runs: int = 50,
) -> dict[str, Axis]:
    """The six axes for ``robot`` (Table 1 when None) and a task of ``duration`` [s].

    Args:
        robot: The nominal robot, whose torque limit scales the torque ranges.
        duration: The task's duration [s]: pushes come between 0.5 s and 1.5 s before the end.
        levels: Levels per axis (21 in the benchmarks; fewer for quick checks), ≥ 2.
        noise_seeds: Seeds per level of the two noise axes (10).
        push_runs: Runs of the push axis (50).
    """
    robot = Robot() if robot is None else robot
    if not (isinstance(levels, int) and levels >= 2):
        raise ParamsError("levels", levels, "must be an integer >= 2")
    scale = float(np.max(robot.tau_max)) / 6.0

    def grid(low: float, high: float) -> tuple[float, ...]:
        return tuple(float(v) for v in np.linspace(low, high, levels))

    model = tuple((f"{field}[{link}]", grid(0.75, 1.25)) for field in LINK_FIELDS for link in range(3))
    model += tuple((f"damping[{joint}]", grid(-0.1, 0.1)) for joint in range(3))
    model += (("coulomb", grid(0.0, 0.2 * scale)),)
    pushes = Pushes(window=(0.5, duration - 1.5), amplitudes=(0.5 * scale, 5.0 * scale))
    axes = [
        Axis("model_error", model, 1, _model_error, "× / N·m·s/rad / N·m"),
        Axis("velocity_noise", (("", grid(0.0, 0.5)),), noise_seeds, lambda p, v: VelocityNoise(v), "rad/s"),
        Axis("torque_noise", (("", grid(0.0, 1.1 * scale)),), noise_seeds, lambda p, v: TorqueNoise(v), "N·m"),
        Axis("torque_response", (("", grid(0.1, 2.0)),), 1, lambda p, v: TorqueResponse(v), "k"),
        Axis("delay", (("", grid(0.0, 0.04)),), 1, lambda p, v: Delay(v), "s"),
        Axis("pushes", (("", tuple(float(i) for i in range(push_runs))),), 1, lambda p, v: pushes, "run"),
    ]
    return {axis.name: axis for axis in axes}


__all__ = ["AXIS_NAMES", "Axis", "robustness_axes"]
