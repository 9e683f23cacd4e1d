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
With ``persistent`` the defect :math:`\delta = M(\hat\theta)(\hat{\dot\theta} - \dot\theta^{pred})/h`
is weighed per component by :math:`g \in [0, 1]`, how far its fast mean stands above its
white noise (:class:`~brachio.controllers.innovation_noise.PersistentShare`), and
:math:`\hat d \leftarrow \hat d + L_d(g\,\delta - (1 - g)\,\hat d)`: a push is taken in
at the full gain, a white torque noise of one call not (taken in and cancelled at the next
call, where it is no longer, it would add noise), and where the defect is white
:math:`\hat d` decays instead of holding what it took in (held, a push's estimate
outlived the push).
With exact angles the angle term is dead-beat on the previous estimate's speed error
:math:`e`: :math:`\theta - \theta^{pred} = h e + \tfrac{h^2}{2}\Delta a + O(h^3)`, so
:math:`\hat{\dot\theta} - \dot\theta = -(1 - L_v)\tfrac{h}{2}\Delta a + L_v n` to first
order (:math:`\Delta a` the model's acceleration error, :math:`n` the speed noise): a
weight :math:`L_v > 0` only passes noise. A torque noise :math:`w` held over the
interval is such an error, :math:`\Delta a = M^{-1}Bw`: the speeds from the angles miss
half the speed change it makes, where the measured speeds may have it exactly. With
``torque_noise`` the speed correction adds :math:`A\hat w`, the part of the measured speeds
that a torque explains, weighted by the variances of torque and speed noise that the
innovations show (:mod:`brachio.controllers.innovation_noise`). The first estimate fuses the measured speeds
with the prior :math:`x_0` given to :meth:`StateObserver.reset` (when the measured angles
are still those of :math:`x_0`), :math:`\hat{\dot\theta} = \dot\theta_0 + L_v(\dot\theta
- \dot\theta_0)`; without a prior it takes the measurement.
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

from .actuator_estimate import FirstOrderActuatorEstimate
from .innovation_noise import InnovationNoise, PersistentShare
from .wrapper import ControllerWrapper


@dataclass(frozen=True)
class ObserverGains:
    """Gains of :class:`StateObserver`.

    Attributes:
        speed: :math:`L_v` in [0, 1], weight of the measured speeds.
        angle: :math:`L_q` ≥ 0, speed correction per rad of angle innovation, times h.
        offset: :math:`L_d` in [0, 1], fraction of the acceleration defect taken into :math:`\\hat d`.
        persistent: Take into :math:`\\hat d` only the share :math:`g` of each component of
            the defect that stands above its white noise
            (:class:`~brachio.controllers.innovation_noise.PersistentShare`), and let
            :math:`\\hat d` decay by the rest: :math:`\\hat d \\leftarrow \\hat d + L_d(g\\,\\delta - (1 - g)\\,\\hat d)`.
        cancel: Take the actuated part of :math:`\\hat d` off the command.
        actuator: Learn a first-order actuator and command through its inverse
            (:class:`~brachio.controllers.actuator_estimate.FirstOrderActuatorEstimate`),
            the applied torque read from the angle and speed innovations (with no sensor delay only).
        actuator_gate: Largest residual [rad/s] of that reading, and of its running mean
            (factor 0.8 per call), for it to be learnt from.
        torque_noise: Add to the speeds the part of the measured ones that a torque the
            model missed explains, weighted by the running variances of torque noise and
            speed noise read from the innovations
            (:class:`~brachio.controllers.innovation_noise.InnovationNoise`; derived for
            ``speed=0, angle=1``).
        max_step: Longest RK4 step of the predictions [s].
    """

    speed: float = 0.05
    angle: float = 1.0
    offset: float = 0.0
    persistent: bool = False
    cancel: bool = False
    actuator: bool = False
    actuator_gate: float = 0.01
    torque_noise: bool = False
    max_step: float = 0.01

    def __post_init__(self) -> None:
        for name, low, high in (("speed", 0.0, 1.0), ("angle", 0.0, math.inf), ("offset", 0.0, 1.0), ("actuator_gate", 0.0, math.inf)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (low <= value <= high):
                raise ParamsError(f"gains.{name}", value, f"must be a number in [{low}, {high}]")
        if not (isinstance(self.max_step, (int, float)) and math.isfinite(self.max_step) and self.max_step > 0):
            raise ParamsError("gains.max_step", self.max_step, "must be a positive number of seconds")
        for name in ("persistent", "cancel", "actuator", "torque_noise"):
            if not isinstance(getattr(self, name), bool):
                raise ParamsError(f"gains.{name}", getattr(self, name), "must be True or False")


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
        self._restart()

    def _clear(self) -> None:
        self._x: np.ndarray | None = None
        self._s = 0.0
        self._t0 = 0.0
        self.offset = np.zeros(self.robot.nv)
        self._times: list[float] = []
        self._torques: list[np.ndarray] = []
        self.actuator = FirstOrderActuatorEstimate(self.robot.tau_max) if self.gains.actuator else None
        self.noise = InnovationNoise() if self.gains.torque_noise else None
        self.persistence = PersistentShare() if self.gains.persistent else None
        self._residual: float | None = None  # running mean of the actuator reading's residual [rad/s]
        self._prior: np.ndarray | None = None  # the state given to reset, before any measurement

    def _restart(self) -> None:
        self._called = False  # a call has been made since reset
        self._caught = False  # a catch since the last call
        self._catch_time: float | None = None  # the first call after the last catch [s]

    def expect_delay(self, delay: float) -> None:
        """Tell the observer that measurements arrive ``delay`` [s] late (≥ 0)."""
        if isinstance(delay, bool) or not isinstance(delay, (int, float)) or not (math.isfinite(delay) and delay >= 0):
            raise ParamsError("delay", delay, "must be a finite number of seconds >= 0")
        self.delay = float(delay)

    def reset(self, x0: np.ndarray) -> None:
        """Forget the run; ``x0`` is the prior of the first estimate (:meth:`estimate`)."""
        self._clear()
        self._restart()
        self._prior = np.array(x0, dtype=float)
        super().reset(x0)

    def on_grip(self, grip: Any) -> None:
        """A catch (:func:`brachio.travel.travel`): the plant is re-rooted at the new grip through an impact.

        The state's coordinates and speeds jump there, so the estimate restarts, on
        ``grip.robot`` (the controller's nominal robot of the holding hand: put the
        observer inside :class:`~brachio.robustness.line_task.NominalGrip`), from the
        first measurement taken after the catch: with a delay δ, the measurements of the
        calls in the δ after the first call :math:`t_c` that follows the catch are from
        before it (or across it) and pass through as they are; from :math:`t - δ ≥ t_c`
        on, the estimate restarts from the measurement at :math:`t - δ` and is carried over
        the delay with the torques sent since :math:`t_c`. The actuator gain learnt so far
        is kept, its last torque reading dropped. The grip told before the first call
        keeps the prior of :meth:`reset`.
        """
        robot = getattr(grip, "robot", None)
        if isinstance(robot, Robot) and robot.params != self.robot.params:
            self.robot = robot.copy()
        self._caught = self._caught or self._called
        super().on_grip(grip)

    def _after_catch(self, t: float) -> None:
        """At the first call after a catch: forget the estimate and the torques sent (in the old root's coordinates)."""
        actuator, noise, persistence = self.actuator, self.noise, self.persistence
        self._clear()
        if persistence is not None:
            persistence.restart()
            self.persistence = persistence  # the white power is the same after a catch
        if actuator is not None:
            actuator.skip()
            self.actuator = actuator
        self.noise = noise  # the sensors' and actuators' noise is the same after a catch
        self._caught, self._catch_time, self._t0 = False, t, t

    def predict(self, x: np.ndarray, start: float, end: float, nudge: np.ndarray | None = None) -> np.ndarray:
        """The model's state at ``end`` [s] from ``x`` at ``start``, under the torques sent and :math:`\\hat d`.

        The torque sent at call time :math:`t_i` is held until :math:`t_{i+1}`; before the
        first call it is zero. ``nudge`` [N·m] (nu,) is added to the actuated torques throughout.
        """
        x = np.asarray(x, dtype=float)
        offset = self.offset if nudge is None else self.offset + self.robot.B @ nudge
        times, torques = self._times, self._torques
        cuts = sorted({start, end, *(t for t in times if start < t < end)})
        for a, b in zip(cuts[:-1], cuts[1:]):
            held = [u for t, u in zip(times, torques) if t <= a + 1e-12]
            u = held[-1] if held else np.zeros(self.robot.nu)
            steps = max(1, math.ceil((b - a) / self.gains.max_step - 1e-9))
            for _ in range(steps):
                x = self.robot.rk4_step(x, u, (b - a) / steps, offset)
        return x

    def estimate(self, t: float, y: np.ndarray) -> np.ndarray:
        """Update the estimate with the measurement ``y`` seen at ``t`` (taken at ``t - delay``); the state at ``t``."""
        y = np.asarray(y, dtype=float)
        nq, gains = self.robot.nq, self.gains
        self._called = True
        if self._caught:
            self._after_catch(t)
        if self._catch_time is not None and self._x is None and t - self.delay < self._catch_time - 1e-12:
            return y.copy()  # a measurement from before the catch (on_grip)
        if self._x is None and self._catch_time is None:
            self._t0 = t
        s = max(t - self.delay, self._t0)  # before the first call the robot was held at rest
        h = s - self._s
        if self._x is None:
            estimate = y.copy()
            prior = self._prior
            if prior is not None and prior.shape == y.shape and np.allclose(prior[:nq], y[:nq], rtol=0.0, atol=1e-9):
                # the robot has not moved since reset: fuse the measured speeds into the prior's
                estimate[nq:] = prior[nq:] + gains.speed * (y[nq:] - prior[nq:])
        elif h <= 0.0:
            estimate = self._x.copy()
        else:
            predicted = self.predict(self._x, self._s, s)
            reads_actuator = self.actuator is not None and not self.delay
            if reads_actuator or self.noise is not None:
                sensitivity = self._sensitivity(predicted, s)
                innovation = (y[nq:] - predicted[nq:]) - (y[:nq] - predicted[:nq]) / h
            if reads_actuator:
                applied, residual = self._applied_torque(sensitivity, innovation)
                # only what the actuated torques explain, in a run whose readings keep explaining it
                # (a noisy speed reading has by chance a small residual now and then)
                self._residual = residual if self._residual is None else 0.8 * self._residual + 0.2 * residual
                if max(residual, self._residual) <= gains.actuator_gate:
                    self.actuator.observe(applied)
                else:
                    self.actuator.skip()
            estimate = y.copy()
            v_pred = predicted[nq:]
            estimate[nq:] = v_pred + gains.speed * (y[nq:] - v_pred) + gains.angle / h * (y[:nq] - predicted[:nq])
            if self.noise is not None:
                estimate[nq:] += sensitivity @ self.noise.update(sensitivity, innovation)
            if gains.offset:
                inertia = self.robot.mass_matrix(estimate[:nq])
                defect = inertia @ (estimate[nq:] - v_pred) / h
                if self.persistence is not None:
                    share = self.persistence.update(defect)
                    defect = share * defect - (1.0 - share) * self.offset
                self.offset = self.offset + gains.offset * defect
        if self._x is None or h > 0.0:
            self._x, self._s = estimate, s
        return self.predict(estimate, s, t) if t > s else estimate.copy()

    def _sensitivity(self, predicted: np.ndarray, s: float) -> np.ndarray:
        r"""How a torque error :math:`\delta` held since the last estimate moves the speed innovation: :math:`S_{\dot\theta} - S_\theta/h`.

        A speed error :math:`e` of the last estimate moves the predicted angles by
        :math:`he` and the speeds by :math:`e`; :math:`\delta` moves them by
        :math:`S_\theta\delta` and :math:`S_{\dot\theta}\delta` (finite differences of
        1 N·m on each actuated joint, over :math:`h = s - s_{prev}`). So
        :math:`(\dot\theta - \dot\theta^{pred}) - (\theta - \theta^{pred})/h \approx
        (S_{\dot\theta} - S_\theta/h)\,\delta`, free of :math:`e` (nv × nu).
        """
        nq, h = self.robot.nq, s - self._s
        sensitivity = np.empty((nq, self.robot.nu))
        for j in range(self.robot.nu):
            moved = self.predict(self._x, self._s, s, np.eye(self.robot.nu)[j]) - predicted
            sensitivity[:, j] = moved[nq:] - moved[:nq] / h
        return sensitivity

    def _applied_torque(self, sensitivity: np.ndarray, innovation: np.ndarray) -> tuple[np.ndarray, float]:
        """The torque held over the last interval (no delay): the one expected plus :math:`\\delta`.

        :math:`\\delta` solves ``sensitivity @ δ = innovation`` (:meth:`_sensitivity`) by least
        squares (nv equations, nu unknowns); also returned, the largest residual [rad/s]:
        large when the speeds are noisy or something else than the actuated torques departs.
        """
        delta = np.linalg.lstsq(sensitivity, innovation, rcond=None)[0]
        return self._torques[-1] + delta, float(np.max(np.abs(sensitivity @ delta - innovation)))

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        state = self.estimate(t, x)
        u = super().__call__(t, state)
        if self.gains.cancel:
            u = u - self.robot.B.T @ self.offset
        u = np.clip(u, -self.robot.tau_max, self.robot.tau_max)
        expected = u
        if self.actuator is not None and not self.delay:
            u, expected = self.actuator.command(u)
        horizon = t - self.delay - 1e-9
        while len(self._times) > 1 and self._times[1] <= horizon:  # keep what the next prediction needs
            del self._times[0], self._torques[0]
        self._times.append(float(t))
        self._torques.append(expected.copy())
        return u


__all__ = ["ObserverGains", "StateObserver"]
