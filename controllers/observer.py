r"""A state observer in front of a controller: speeds from the model, a torque offset, a known delay.

Between two control calls the observer predicts the state with the nominal model (RK4
steps of at most ``max_step`` under the torques it sent and its offset estimate
:math:`\hat d`), then corrects the prediction with the measurement :math:`y = (\theta,
\dot\theta)` taken at time :math:`s = t - \delta` (:math:`\delta` the sensor delay, known
to the controller, :meth:`StateObserver.expect_delay`):

.. math::

    \hat\theta = \theta, \qquad
    \hat{\dot\theta} = \dot\theta^{pred} + L_v(\dot\theta - \dot\theta^{pred})
        + \frac{L_q}{h}(\theta - \theta^{pred}), \qquad
    \hat d \leftarrow \hat d + L_d\, M(\hat\theta)\,\frac{\hat{\dot\theta} - \dot\theta^{pred}}{h}

with :math:`h = s - s_{prev}` [s]. The angles are taken as measured (encoders), the speeds
mostly from the angles through the model (:math:`L_v` small), and :math:`\hat d` [N·m]
integrates the joint torque the model misses (friction, a slow actuator, a push).
The estimate at :math:`s` is then carried over the delay to the present :math:`t` with
the torques already sent, and the inner controller gets that. With ``cancel`` the
actuated part of :math:`\hat d` is taken off the command, :math:`u = u_{inner} -
B^T\hat d`, so that the plant meets :math:`u_{inner}` plus what the estimate misses.

:math:`L_v = 1, L_q = L_d = 0, \delta = 0` passes the measurement through.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from brachio.exceptions import ParamsError
from brachio.robot import Robot

from .wrapper import ControllerWrapper


@dataclass(frozen=True)
class ObserverGains:
    """Gains of :class:`StateObserver`.

    Attributes:
        speed: :math:`L_v` in [0, 1], weight of the measured speeds.
        angle: :math:`L_q` ≥ 0, speed correction per rad of angle innovation, times h.
        offset: :math:`L_d` in [0, 1], fraction of the acceleration defect taken into :math:`\\hat d`.
        cancel: Take the actuated part of :math:`\\hat d` off the command.
        max_step: Longest RK4 step of the predictions [s].
    """

    speed: float = 0.05
    angle: float = 1.0
    offset: float = 0.0
    cancel: bool = False
    max_step: float = 0.01

    def __post_init__(self) -> None:
        for name, low, high in (("speed", 0.0, 1.0), ("angle", 0.0, math.inf), ("offset", 0.0, 1.0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (low <= value <= high):
                raise ParamsError(f"gains.{name}", value, f"must be a number in [{low}, {high}]")
        if not (isinstance(self.max_step, (int, float)) and math.isfinite(self.max_step) and self.max_step > 0):
            raise ParamsError("gains.max_step", self.max_step, "must be a positive number of seconds")
        if not isinstance(self.cancel, bool):
            raise ParamsError("gains.cancel", self.cancel, "must be True or False")


class StateObserver(ControllerWrapper):
    """Estimates the present state (and a joint torque offset) before ``inner`` sees it.

    Args:
        inner: The controller.
        robot: The nominal model (the controller's); the observer works on a copy.
        gains: The observer's gains.
        delay: :math:`\\delta`, how late the measurements are [s], ≥ 0.
    """

    def __init__(self, inner: Any, robot: Robot, gains: ObserverGains | None = None, delay: float = 0.0) -> None:
        super().__init__(inner)
        self.robot = robot.copy()  # its own Pinocchio data: the inner controller keeps state in the model's
        self.gains = ObserverGains() if gains is None else gains
        if not isinstance(self.gains, ObserverGains):
            raise ParamsError("gains", gains, "must be an ObserverGains")
        self.delay = 0.0
        self.expect_delay(delay)
        self._clear()

    def _clear(self) -> None:
        self._x: np.ndarray | None = None
        self._s = 0.0
        self._t0 = 0.0
        self.offset = np.zeros(self.robot.nv)
        self._times: list[float] = []
        self._torques: list[np.ndarray] = []

    def expect_delay(self, delay: float) -> None:
        """Tell the observer that measurements arrive ``delay`` [s] late (≥ 0)."""
        if isinstance(delay, bool) or not isinstance(delay, (int, float)) or not (math.isfinite(delay) and delay >= 0):
            raise ParamsError("delay", delay, "must be a finite number of seconds >= 0")
        self.delay = float(delay)

    def reset(self, x0: np.ndarray) -> None:
        self._clear()
        super().reset(x0)

    def predict(self, x: np.ndarray, start: float, end: float) -> np.ndarray:
        """The model's state at ``end`` [s] from ``x`` at ``start``, under the torques sent and :math:`\\hat d`.

        The torque sent at call time :math:`t_i` is held until :math:`t_{i+1}`; before the
        first call it is zero.
        """
        x = np.asarray(x, dtype=float)
        times, torques = self._times, self._torques
        cuts = sorted({start, end, *(t for t in times if start < t < end)})
        for a, b in zip(cuts[:-1], cuts[1:]):
            held = [u for t, u in zip(times, torques) if t <= a + 1e-12]
            u = held[-1] if held else np.zeros(self.robot.nu)
            steps = max(1, math.ceil((b - a) / self.gains.max_step - 1e-9))
            for _ in range(steps):
                x = self.robot.rk4_step(x, u, (b - a) / steps, self.offset)
        return x

    def estimate(self, t: float, y: np.ndarray) -> np.ndarray:
        """Update the estimate with the measurement ``y`` seen at ``t`` (taken at ``t - delay``); the state at ``t``."""
        y = np.asarray(y, dtype=float)
        nq, gains = self.robot.nq, self.gains
        if self._x is None:
            self._t0 = t
        s = max(t - self.delay, self._t0)  # before the first call the robot was held at rest
        h = s - self._s
        if self._x is None:
            estimate = y.copy()
        elif h <= 0.0:
            estimate = self._x.copy()
        else:
            predicted = self.predict(self._x, self._s, s)
            estimate = y.copy()
            v_pred = predicted[nq:]
            estimate[nq:] = v_pred + gains.speed * (y[nq:] - v_pred) + gains.angle / h * (y[:nq] - predicted[:nq])
            if gains.offset:
                inertia = self.robot.mass_matrix(estimate[:nq])
                self.offset = self.offset + gains.offset * inertia @ (estimate[nq:] - v_pred) / h
        if self._x is None or h > 0.0:
            self._x, self._s = estimate, s
        return self.predict(estimate, s, t) if t > s else estimate.copy()

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        state = self.estimate(t, x)
        u = super().__call__(t, state)
        if self.gains.cancel:
            u = u - self.robot.B.T @ self.offset
        u = np.clip(u, -self.robot.tau_max, self.robot.tau_max)
        horizon = t - self.delay - 1e-9
        while len(self._times) > 1 and self._times[1] <= horizon:  # keep what the next prediction needs
            del self._times[0], self._torques[0]
        self._times.append(float(t))
        self._torques.append(u.copy())
        return u


__all__ = ["ObserverGains", "StateObserver"]
