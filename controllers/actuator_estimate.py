r"""A first-order actuator learnt online, and the command that makes it deliver a torque.

The actuator is taken to follow its command :math:`c` once per control call,

.. math:: \tau_k = \tau_{k-1} + \kappa (c_k - \tau_{k-1}),

with an unknown gain :math:`\kappa` (1: ideal; below: slow; 1–2: overshooting).
Given the applied torques :math:`\hat\tau` that an observer reads from the motion,
:class:`FirstOrderActuatorEstimate` fits :math:`\kappa` by least squares with
forgetting over the pairs :math:`(c_k - \hat\tau_{k-1},\ \hat\tau_k - \hat\tau_{k-1})`
of every joint, leaving out saturated samples, and inverts the model: to get
:math:`\tau^*` it sends :math:`c = \hat\tau + (\tau^* - \hat\tau)/\hat\kappa`, clipped to
the torque box. Until the fit has seen ``min_excitation`` [(N·m)²] it takes
:math:`\hat\kappa = 1` and passes :math:`\tau^*` through, and also while the fit does
not tell the gain from 1: while :math:`|\hat\kappa - 1| \le z\,s` with :math:`s^2 =
\frac{S_{yy} - S_{xy}^2/S_{xx}}{(N - 1) S_{xx}}` the gain's standard error (:math:`N` the
weighted count of the pairs, :math:`z` = ``significance``). A torque noise :math:`w`
read as applied torque is such a case: with :math:`\kappa = 1` the pairs are
:math:`(\Delta c - w_{k-1},\ \Delta c + w_k - w_{k-1})`, whose fit scatters around 1
by :math:`\sim 1/\sqrt N`; inverting that scatter only feeds the noise back into the
commands. A real lag or overshoot (κ = 0.1, 2) is read from exact readings, far outside
its standard error.
"""

from __future__ import annotations

import numpy as np

from brachio.exceptions import ParamsError


class FirstOrderActuatorEstimate:
    """Online estimate of :math:`\\kappa` and the inverse command.

    Args:
        tau_max: Torque limits [N·m], shape (nu,).
        forgetting: λ in (0, 1] of the least squares (per control call).
        min_excitation: Σ λ^i (c − τ̂)² [(N·m)²] before the fit is used.
        bounds: (low, high) that :math:`\\hat\\kappa` is kept within.
        significance: :math:`z` ≥ 0, standard errors by which the fit must differ from 1 to be used.
    """

    def __init__(
        self, tau_max: np.ndarray, forgetting: float = 0.98, min_excitation: float = 1.0,
        bounds: tuple[float, float] = (0.05, 2.5), significance: float = 3.0,
    ) -> None:  # fmt: skip
        if not (0.0 < forgetting <= 1.0):
            raise ParamsError("forgetting", forgetting, "must be in (0, 1]")
        if not (min_excitation > 0.0):
            raise ParamsError("min_excitation", min_excitation, "must be > 0 [(N·m)²]")
        if not (0.0 < bounds[0] <= 1.0 <= bounds[1]):
            raise ParamsError("bounds", bounds, "must be (low, high) with 0 < low <= 1 <= high")
        if not (np.isfinite(significance) and significance >= 0.0):
            raise ParamsError("significance", significance, "must be a finite number >= 0 (standard errors)")
        self.significance = float(significance)
        self.tau_max = np.asarray(tau_max, dtype=float)
        self.forgetting, self.min_excitation, self.bounds = float(forgetting), float(min_excitation), bounds
        self.reset()

    def reset(self) -> None:
        """Forget the fit and the last torques."""
        self._sxx, self._sxy, self._syy, self._count = 0.0, 0.0, 0.0, 0.0
        self.applied: np.ndarray | None = None  # τ̂ of the last interval
        self._command: np.ndarray | None = None  # c sent at the start of that interval

    @property
    def gain(self) -> float:
        """:math:`\\hat\\kappa` (1 until the fit has seen enough excitation)."""
        if self._sxx < self.min_excitation:
            return 1.0
        fit = self._sxy / self._sxx
        if self.significance and self._count > 1.0:
            spread = max(self._syy - self._sxy * fit, 0.0) / ((self._count - 1.0) * self._sxx)
            if (fit - 1.0) ** 2 <= self.significance**2 * spread:
                return 1.0
        return float(np.clip(fit, *self.bounds))

    def observe(self, applied: np.ndarray) -> None:
        """Learn from ``applied`` [N·m], the torque the actuator held over the interval just ended."""
        applied = np.asarray(applied, dtype=float)
        if self.applied is not None and self._command is not None:
            free = (np.abs(applied) < 0.95 * self.tau_max) & (np.abs(self.applied) < 0.95 * self.tau_max)
            x = (self._command - self.applied)[free]
            y = (applied - self.applied)[free]
            self._sxx = self.forgetting * self._sxx + float(x @ x)
            self._sxy = self.forgetting * self._sxy + float(x @ y)
            self._syy = self.forgetting * self._syy + float(y @ y)
            self._count = self.forgetting * self._count + float(x.size)
        self.applied = applied

    def skip(self) -> None:
        """No reading this interval: the next pair starts from the next reading."""
        self.applied = None

    def command(self, wanted: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The command that delivers ``wanted`` [N·m], and the torque it is expected to deliver."""
        wanted = np.asarray(wanted, dtype=float)
        gain, tau = self.gain, self.applied
        if tau is None or gain == 1.0:
            command = np.clip(wanted, -self.tau_max, self.tau_max)
            expected = command
        else:
            command = np.clip(tau + (wanted - tau) / gain, -self.tau_max, self.tau_max)
            expected = np.clip(tau + gain * (command - tau), -self.tau_max, self.tau_max)
        self._command = command
        return command, expected


__all__ = ["FirstOrderActuatorEstimate"]
