r"""How the plant departs from the controller's model: one :class:`Departure` per kind.

The controller keeps the nominal robot; a departure changes the world around it in up
to three places, each a hook with a do-nothing default:

- :meth:`Departure.plant`: the robot that is simulated (model error);
- :meth:`Departure.wrap`: what stands between the controller and the plant (noisy or
  late sensors, noisy or slow actuators, :mod:`brachio.robustness.wrappers`);
- :meth:`Departure.disturbance`: external joint torques, :func:`brachio.simulate`'s
  ``disturbance(t, x)`` hook (Coulomb friction, pushes).

:meth:`Departure.apply` calls the three and returns the :class:`World` one run meets.

Every departure is a frozen dataclass of plain numbers that checks itself, so a case
of a sweep can name it, ship it to a Dask worker and rebuild it there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from brachio.exceptions import ParamsError
from brachio.robot import Robot

from .wrappers import DelayedState, FirstOrderActuator, NoisyTorque, NoisyVelocity

Disturbance = Callable[[float, np.ndarray], np.ndarray]
LINK_FIELDS = ("mass", "com", "inertia")
"""The link parameters that :class:`LinkScale` can scale."""


def _finite(name: str, value: Any, low: float = -math.inf) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ParamsError(name, value, "must be a number")
    value = float(value)
    if not (math.isfinite(value) and value >= low):
        raise ParamsError(name, value, f"must be a finite number >= {low}")
    return value


def _index(name: str, value: Any, size: int) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 0 <= value < size:
        raise ParamsError(name, value, f"must be an integer in [0, {size})")


@dataclass(frozen=True)
class Departure:
    """The nominal world: the plant is the model, sensors and actuators are ideal.

    Subclasses override the hooks they need. ``seed`` feeds the random ones.
    """

    def plant(self, robot: Robot) -> Robot:
        """The robot to simulate, given the controller's nominal ``robot``."""
        return robot

    def wrap(self, controller: Any, robot: Robot, rng: np.random.Generator) -> Any:
        """The controller as the plant meets it (through its sensors and actuators)."""
        return controller

    def disturbance(self, robot: Robot, rng: np.random.Generator, dt: float) -> Disturbance | None:
        """External joint torques ``τ_ext(t, x)`` [N·m], held over each sample of ``dt`` [s]."""
        return None

    def apply(self, robot: Robot, controller: Any, rng: np.random.Generator, dt: float) -> "World":
        """The three hooks at once: the world one run meets."""
        return World(self.plant(robot), self.wrap(controller, robot, rng), self.disturbance(robot, rng, dt))


@dataclass(frozen=True)
class World:
    """What one run simulates: the plant, the controller as the plant meets it, the disturbance.

    Attributes:
        plant: The simulated robot.
        controller: The controller wrapped in the departure's sensors and actuators.
        disturbance: ``τ_ext(t, x)`` [N·m] for :func:`brachio.simulate`, or None.
    """

    plant: Robot
    controller: Any
    disturbance: Disturbance | None


Nominal = Departure
"""No departure at all (the level "none" of every axis)."""


@dataclass(frozen=True)
class LinkScale(Departure):
    """One inertial parameter of one link scaled: mass, centre of mass or inertia.

    Attributes:
        link: Link index (0 support arm, 1 swing arm, 2 body).
        field: ``"mass"``, ``"com"`` or ``"inertia"``; the others keep their values.
        scale: Factor on the nominal value, > 0.
    """

    link: int
    field: str
    scale: float

    def __post_init__(self) -> None:
        _index("link", self.link, 3)
        if self.field not in LINK_FIELDS:
            raise ParamsError("field", self.field, f"must be one of {LINK_FIELDS}")
        if _finite("scale", self.scale) <= 0.0:
            raise ParamsError("scale", self.scale, "must be > 0")

    def plant(self, robot: Robot) -> Robot:
        link = robot.params.links[self.link]
        kept = {name: getattr(link, name) for name in LINK_FIELDS}  # one parameter at a time
        kept[self.field] = kept[self.field] * self.scale
        return Robot(robot.params.replace_link(self.link, **kept))


@dataclass(frozen=True)
class DampingShift(Departure):
    """One joint's viscous friction shifted, :math:`b_j \\leftarrow \\max(0, b_j + \\Delta b)`.

    Attributes:
        joint: Joint index (0 the grip, 1 and 2 the shoulders).
        shift: :math:`\\Delta b` [N·m·s/rad].
    """

    joint: int
    shift: float

    def __post_init__(self) -> None:
        _index("joint", self.joint, 3)
        _finite("shift", self.shift)

    def plant(self, robot: Robot) -> Robot:
        damping = max(0.0, robot.params.links[self.joint].damping + self.shift)
        return Robot(robot.params.replace_link(self.joint, damping=damping))


@dataclass(frozen=True)
class CoulombFriction(Departure):
    r"""Coulomb friction on every joint, :math:`\tau_j = -F_c \tanh(\dot\theta_j / \dot\theta_\epsilon)`.

    The smooth sign keeps the explicit (held over a sample) friction from chattering
    about zero speed.

    Attributes:
        force: :math:`F_c` [N·m], ≥ 0.
        speed_scale: :math:`\dot\theta_\epsilon` [rad/s], > 0.
    """

    force: float
    speed_scale: float = 0.05

    def __post_init__(self) -> None:
        _finite("force", self.force, 0.0)
        if _finite("speed_scale", self.speed_scale) <= 0.0:
            raise ParamsError("speed_scale", self.speed_scale, "must be > 0 [rad/s]")

    def disturbance(self, robot: Robot, rng: np.random.Generator, dt: float) -> Disturbance:
        nq, force, scale = robot.nq, self.force, self.speed_scale
        return lambda t, x: -force * np.tanh(x[nq:] / scale)


@dataclass(frozen=True)
class _Noise(Departure):
    """Gaussian noise of standard deviation ``sigma`` (≥ 0) somewhere between controller and plant."""

    sigma: float

    def __post_init__(self) -> None:
        _finite("sigma", self.sigma, 0.0)


@dataclass(frozen=True)
class VelocityNoise(_Noise):
    """Gaussian noise of ``sigma`` [rad/s] on the measured joint speeds (:class:`NoisyVelocity`)."""

    def wrap(self, controller: Any, robot: Robot, rng: np.random.Generator) -> Any:
        return NoisyVelocity(controller, self.sigma, robot.nq, rng)


@dataclass(frozen=True)
class TorqueNoise(_Noise):
    """Gaussian noise of ``sigma`` [N·m] on the applied torques (:class:`NoisyTorque`)."""

    def wrap(self, controller: Any, robot: Robot, rng: np.random.Generator) -> Any:
        return NoisyTorque(controller, self.sigma, rng)


@dataclass(frozen=True)
class TorqueResponse(Departure):
    """A first-order actuator of gain ``gain`` per control call (:class:`FirstOrderActuator`)."""

    gain: float

    def __post_init__(self) -> None:
        if _finite("gain", self.gain) <= 0.0:
            raise ParamsError("gain", self.gain, "must be > 0")

    def wrap(self, controller: Any, robot: Robot, rng: np.random.Generator) -> Any:
        return FirstOrderActuator(controller, self.gain, robot.tau_max)


@dataclass(frozen=True)
class Delay(Departure):
    """The controller sees the state ``delay`` [s] late (:class:`DelayedState`).

    The wrapper learns the plant's samples through the disturbance hook, which only
    records them (:meth:`DelayedState.record`) and adds no torque. A controller with an
    ``expect_delay(delay)`` method is told the delay, as the benchmarks let it know.
    """

    delay: float

    def __post_init__(self) -> None:
        _finite("delay", self.delay, 0.0)

    def apply(self, robot: Robot, controller: Any, rng: np.random.Generator, dt: float) -> "World":
        expect_delay = getattr(controller, "expect_delay", None)
        if callable(expect_delay):  # the delay is known to the controller (a StateObserver predicts over it)
            expect_delay(self.delay)
        wrapped = DelayedState(controller, self.delay, robot.nq)
        zero = np.zeros(robot.nv)

        def record(t: float, x: np.ndarray) -> np.ndarray:
            wrapped.record(t, x)
            return zero

        return World(robot, wrapped, record)


__all__ = [
    "CoulombFriction",
    "DampingShift",
    "Delay",
    "Departure",
    "Disturbance",
    "LINK_FIELDS",
    "LinkScale",
    "Nominal",
    "TorqueNoise",
    "TorqueResponse",
    "VelocityNoise",
    "World",
]
