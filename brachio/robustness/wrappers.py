r"""Sensors and actuators that depart from the ideal: what sits between the controller and the plant.

Each is a :class:`~brachio.controllers.wrapper.ControllerWrapper` around the (nominal)
controller, so the controller keeps its model and meets the departure as it would on
hardware:

- :class:`NoisyVelocity`: the measured joint speeds carry Gaussian noise, drawn anew
  at every control call;
- :class:`DelayedState`: the controller sees the state of ``delay`` seconds ago;
- :class:`NoisyTorque`: the applied torques carry Gaussian noise, drawn at every
  control call and held with the torque (zero-order hold);
- :class:`FirstOrderActuator`: the torque follows the command to first order,
  :math:`\tau \leftarrow \tau + k(\tau_{cmd} - \tau)` per control call.

On a line (:func:`brachio.travel.travel`) the state's coordinates change at each catch
(the plant is re-rooted at the new grip, :mod:`brachio.reroot`): the wrappers that keep
a state carry it over in ``on_grip``, as the plant's do.
"""

from __future__ import annotations

import bisect
from typing import Any

import numpy as np

from brachio.controllers.wrapper import ControllerWrapper
from brachio.exceptions import ParamsError
from brachio.reroot import P, reroot_state


def _check_nonnegative(name: str, value: float) -> float:
    value = float(value)
    if not (np.isfinite(value) and value >= 0.0):
        raise ParamsError(name, value, "must be a finite number >= 0")
    return value


class NoisyVelocity(ControllerWrapper):
    r"""The controller measures :math:`\dot\theta + n`, :math:`n \sim \mathcal N(0, \sigma^2 I)`.

    Args:
        inner: The controller.
        sigma: Standard deviation of the noise [rad/s], ≥ 0.
        nq: Number of joint angles (the speeds follow them in the state).
        rng: Generator of the noise.
    """

    def __init__(self, inner: Any, sigma: float, nq: int, rng: np.random.Generator) -> None:
        super().__init__(inner)
        self.sigma = _check_nonnegative("sigma", sigma)
        self.nq = nq
        self.rng = rng

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        measured = np.array(x, dtype=float)
        measured[self.nq :] += self.sigma * self.rng.standard_normal(measured.shape[0] - self.nq)
        return super().__call__(t, measured)


class NoisyTorque(ControllerWrapper):
    r"""The plant receives :math:`u + n`, :math:`n \sim \mathcal N(0, \sigma^2 I)` [N·m].

    Args:
        inner: The controller.
        sigma: Standard deviation of the noise [N·m], ≥ 0.
        rng: Generator of the noise.
    """

    def __init__(self, inner: Any, sigma: float, rng: np.random.Generator) -> None:
        super().__init__(inner)
        self.sigma = _check_nonnegative("sigma", sigma)
        self.rng = rng

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        u = super().__call__(t, x)
        return u + self.sigma * self.rng.standard_normal(u.shape)


class FirstOrderActuator(ControllerWrapper):
    r"""A torque that follows its command to first order, once per control call.

    .. math:: \tau_{k} = \mathrm{clip}\left(\tau_{k-1} + k(\tau_{cmd,k} - \tau_{k-1}),
              -\tau_{max}, \tau_{max}\right), \qquad \tau_{-1} = 0

    :math:`k = 1` is the ideal actuator, :math:`k < 1` a slow one, :math:`1 < k < 2` one
    that overshoots.

    Args:
        inner: The controller.
        gain: :math:`k`, > 0.
        tau_max: Torque limits [N·m] at which the actuator saturates, shape (nu,).
    """

    def __init__(self, inner: Any, gain: float, tau_max: np.ndarray) -> None:
        super().__init__(inner)
        gain = float(gain)
        if not (np.isfinite(gain) and gain > 0.0):
            raise ParamsError("gain", gain, "must be a finite number > 0")
        self.gain = gain
        self.tau_max = np.asarray(tau_max, dtype=float)
        self.tau = np.zeros_like(self.tau_max)

    def reset(self, x0: np.ndarray) -> None:
        self.tau = np.zeros_like(self.tau_max)
        super().reset(x0)

    def on_grip(self, grip: Any) -> None:
        """After a catch the held torque is the same generalised force in the new root, :math:`P^T\tau`."""
        self.tau = np.clip((P.T @ np.concatenate([[0.0], self.tau]))[1:], -self.tau_max, self.tau_max)
        super().on_grip(grip)

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        command = super().__call__(t, x)
        self.tau = np.clip(self.tau + self.gain * (command - self.tau), -self.tau_max, self.tau_max)
        return self.tau.copy()


class DelayedState(ControllerWrapper):
    r"""The controller sees the state :math:`x(t - d)` at time :math:`t`.

    The plant's samples reach the wrapper through :meth:`record`, which
    :func:`brachio.simulate` calls as its ``disturbance(t, x)`` hook (it returns no
    torque), and through the control calls themselves. Between samples the angles are
    interpolated by cubic Hermite splines (their derivatives are the sampled speeds)
    and the speeds linearly; before the first sample the state is the initial one (a
    robot at rest before the run).

    Args:
        inner: The controller.
        delay: :math:`d` [s], ≥ 0.
        nq: Number of joint angles.
    """

    def __init__(self, inner: Any, delay: float, nq: int) -> None:
        super().__init__(inner)
        self.delay = _check_nonnegative("delay", delay)
        self.nq = nq
        self._t: list[float] = []
        self._x: list[np.ndarray] = []

    def reset(self, x0: np.ndarray) -> None:
        self._t, self._x = [], []
        super().reset(x0)

    def on_grip(self, grip: Any) -> None:
        """After a catch the recorded states are those of the new root (:func:`brachio.reroot.reroot_state`),
        the angles unwrapped over the record so that they join the new root's present one."""
        if self._x and self.nq == 3:
            mapped = np.array([reroot_state(x) for x in self._x])
            unwrapped = np.unwrap(mapped[:, :3], axis=0)
            mapped[:, :3] = unwrapped - (unwrapped[-1] - mapped[-1, :3])
            self._x = list(mapped)
        super().on_grip(grip)

    def record(self, t: float, x: np.ndarray) -> None:
        """Keep the plant's state ``x`` at time ``t`` [s] (times must not decrease)."""
        if self._t and t <= self._t[-1]:
            return
        self._t.append(float(t))
        self._x.append(np.array(x, dtype=float))

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        self.record(t, x)
        return super().__call__(t, self.state_at(t - self.delay))

    def state_at(self, t: float) -> np.ndarray:
        """The recorded state interpolated at time ``t`` [s], clamped to the recorded span."""
        times = self._t
        if t <= times[0]:
            return self._x[0].copy()
        if t >= times[-1]:
            return self._x[-1].copy()
        i = bisect.bisect_right(times, t) - 1
        t0, t1 = times[i], times[i + 1]
        x0, x1 = self._x[i], self._x[i + 1]
        h = t1 - t0
        s = (t - t0) / h
        nq = self.nq
        q0, q1, v0, v1 = x0[:nq], x1[:nq], x0[nq:], x1[nq:]
        h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
        q = h00 * q0 + h10 * h * v0 + h01 * q1 + h11 * h * v1
        v = (1 - s) * v0 + s * v1
        return np.concatenate([q, v])


__all__ = ["DelayedState", "FirstOrderActuator", "NoisyTorque", "NoisyVelocity"]
