r"""A model-based state filter in front of a controller: less noise on the measured speeds.

Between two control calls the filter predicts the state with the controller's own model
(one RK4 step of the nominal robot under the torque it commanded, clipped to the
limits), then corrects the prediction with the measurement:

.. math::

    \hat\theta_k = \theta_k, \qquad
    \hat{\dot\theta}_k = \dot\theta^{pred}_k + L_v(\dot\theta_k - \dot\theta^{pred}_k)
        + \frac{L_q}{h}(\theta_k - \theta^{pred}_k)

with :math:`h` the time since the last call [s]. The angles are taken as measured (the
encoders' noise is negligible next to that of differentiated speeds); the angle
innovation, divided by :math:`h`, pulls the speed estimate back when the model drifts.
:math:`L_v = 1, L_q = 0` passes the measurement through.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from brachio.exceptions import ParamsError
from brachio.robot import Robot

from .wrapper import ControllerWrapper


class ModelStateFilter(ControllerWrapper):
    """Filters the measured state with the nominal model before ``inner`` sees it.

    Args:
        inner: The controller.
        robot: The nominal model (the controller's).
        speed_gain: :math:`L_v` in (0, 1].
        angle_gain: :math:`L_q` ≥ 0.
    """

    def __init__(self, inner: Any, robot: Robot, speed_gain: float = 0.3, angle_gain: float = 0.3) -> None:
        super().__init__(inner)
        if not (0.0 < float(speed_gain) <= 1.0):
            raise ParamsError("speed_gain", speed_gain, "must be in (0, 1]")
        if not (float(angle_gain) >= 0.0 and np.isfinite(angle_gain)):
            raise ParamsError("angle_gain", angle_gain, "must be a finite number >= 0")
        self.robot = robot
        self.speed_gain = float(speed_gain)
        self.angle_gain = float(angle_gain)
        self._x: np.ndarray | None = None
        self._u = np.zeros(robot.nu)
        self._t = 0.0

    def reset(self, x0: np.ndarray) -> None:
        self._x, self._u, self._t = None, np.zeros(self.robot.nu), 0.0
        super().reset(x0)

    def estimate(self, t: float, x: np.ndarray) -> np.ndarray:
        """The filtered state at time ``t`` [s] from the measurement ``x``."""
        x = np.asarray(x, dtype=float)
        nq = self.robot.nq
        h = t - self._t
        if self._x is None or h <= 0.0:
            return x.copy()
        predicted = self.robot.rk4_step(self._x, self._u, h)
        estimate = x.copy()
        estimate[nq:] = (
            predicted[nq:]
            + self.speed_gain * (x[nq:] - predicted[nq:])
            + self.angle_gain / h * (x[:nq] - predicted[:nq])
        )
        return estimate

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        estimate = self.estimate(t, x)
        u = super().__call__(t, estimate)
        self._x, self._t = estimate, t
        self._u = np.clip(u, -self.robot.tau_max, self.robot.tau_max)
        return u


__all__ = ["ModelStateFilter"]
