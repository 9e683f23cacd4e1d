"""The controller interface: ``u = controller(t, x)``, torques from the state."""

from __future__ import annotations

import abc
from typing import Any, Mapping

import numpy as np


class Controller(abc.ABC):
    r"""Base class of brachio's controllers.

    A controller maps the time :math:`t` [s] and the state
    :math:`x = (\theta, \dot\theta)` [rad, rad/s] to the torques ``u`` [N·m] of the
    actuated joints, :math:`u = (\tau_2, \tau_3)` for the brachiator (eq. 3).
    :func:`brachio.simulate` calls :meth:`reset` once, then the controller every
    control interval, then :meth:`step_info` to record what the call did.
    """

    def reset(self, x0: np.ndarray) -> None:
        """Forget any state kept from a previous run; ``x0`` is the initial state."""

    @abc.abstractmethod
    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        """Return the actuated torques [N·m] to hold from time ``t`` [s] in state ``x``."""

    def step_info(self) -> Mapping[str, Any]:
        """Scalars describing the last call (cost, iterations, status, ...)."""
        return {}


class ZeroTorque(Controller):
    """Applies no torque: the robot swings freely under gravity and friction.

    Args:
        nu: Number of actuated joints (2 for the brachiator).
    """

    def __init__(self, nu: int = 2) -> None:
        self.nu = nu

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        return np.zeros(self.nu)
