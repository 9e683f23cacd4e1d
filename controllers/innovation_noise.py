r"""How much of an observer's speed innovation is torque noise, and how much speed noise.

With exact angles, the speed innovation left once the angle innovation has taken out the
previous estimate's speed error (:mod:`brachio.controllers.observer`) is, over a control
interval of :math:`h` [s],

.. math::

    r = (\dot\theta - \dot\theta^{pred}) - \frac{\theta - \theta^{pred}}{h} = A w + n,
    \qquad A = S_{\dot\theta} - S_\theta / h \approx \tfrac{h}{2} M^{-1} B,

with :math:`w` [N·m] the actuated torque the model missed over the interval (held, as a
zero-order-held torque noise is), :math:`S` the sensitivities of the predicted speeds and
angles to it, and :math:`n` [rad/s] the noise of the measured speeds. Taking
:math:`w \sim \mathcal N(0, \sigma_w^2 I)`, :math:`n \sim \mathcal N(0, \sigma_v^2 I)`,
the estimate of the true speed is :math:`\hat{\dot\theta} = \dot\theta^{pred} + (\theta -
\theta^{pred})/h + A\hat w` with the MAP torque

.. math:: \hat w = (A^T A + \lambda I)^{-1} A^T r, \qquad \lambda = \sigma_v^2 / \sigma_w^2:

:math:`\lambda \to 0` takes the measured speeds' part in the range of :math:`A` (exact
speeds, a torque noise: the speeds as measured), :math:`\lambda \to \infty` ignores them
(speed noise, no torque noise: the speeds from the angles alone).

Neither variance is known to the controller; both are read from the innovations. With
:math:`A = QR` (thin QR) and :math:`U` an orthonormal basis of the rest of the speed
space, :math:`p = \lVert U^T r \rVert^2 / (n_v - n_u)` has mean :math:`\sigma_v^2`
(the torques cannot reach there), and :math:`q = \lVert R^{-1} Q^T r \rVert^2 / n_u`
(the least-squares torque) has mean :math:`\sigma_w^2 + \sigma_v^2 t` with :math:`t =
\mathrm{tr}((A^T A)^{-1}) / n_u`. Running means with forgetting :math:`\beta` per call
give :math:`\hat\sigma_v^2 = \bar p` and :math:`\hat\sigma_w^2 = \max(0, \bar q - c\,\bar
p\,\bar t)`, the factor :math:`c \ge 1` (``margin``) leaving the speeds from the angles in
place until the torque's share stands clear of the estimate's own scatter. Until the means
have a weight of ``min_weight`` calls, :math:`\hat w = 0`. A model error is counted in
both variances (in :math:`\sigma_v^2` where the torques cannot explain it), so it only
makes the estimate keep to the angles.
"""

from __future__ import annotations

import numpy as np

from brachio.exceptions import ParamsError


class InnovationNoise:
    """Running variances of torque noise and speed noise in the innovation, and the MAP torque :math:`\\hat w`.

    Args:
        forgetting: :math:`\\beta` in (0, 1] of the running means (per control call).
        margin: :math:`c` ≥ 1, how many times the speed noise's share of :math:`\\bar q` is
            taken off it before the rest is counted as torque noise.
        min_weight: Σ β^i (calls) before :math:`\\hat w` is used, > 0.
    """

    def __init__(self, forgetting: float = 0.98, margin: float = 1.5, min_weight: float = 10.0) -> None:
        for name, value, ok, rule in (
            ("forgetting", forgetting, 0.0 < forgetting <= 1.0, "must be in (0, 1]"),
            ("margin", margin, margin >= 1.0, "must be >= 1"),
            ("min_weight", min_weight, min_weight > 0.0, "must be > 0 (calls)"),
        ):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (np.isfinite(value) and ok):
                raise ParamsError(name, value, rule)
        self.forgetting, self.margin, self.min_weight = float(forgetting), float(margin), float(min_weight)
        self.reset()

    def reset(self) -> None:
        """Forget the running means."""
        self._weight = 0.0
        self._p = self._q = self._t = 0.0

    @property
    def speed_variance(self) -> float:
        """:math:`\\hat\\sigma_v^2` [(rad/s)²] (0 before any update)."""
        return self._p / self._weight if self._weight else 0.0

    @property
    def torque_variance(self) -> float:
        """:math:`\\hat\\sigma_w^2` [(N·m)²] (0 before any update)."""
        if not self._weight:
            return 0.0
        return max(0.0, (self._q - self.margin * self.speed_variance * self._t) / self._weight)

    def update(self, sensitivity: np.ndarray, innovation: np.ndarray) -> np.ndarray:
        """Take in one interval's :math:`A` (nv × nu) and :math:`r` [rad/s]; return :math:`\\hat w` [N·m] (nu,)."""
        a = np.asarray(sensitivity, dtype=float)
        r = np.asarray(innovation, dtype=float)
        nv, nu = a.shape
        if not (nv > nu and r.shape == (nv,)):
            raise ParamsError("sensitivity", a.shape, f"must be (nv, nu) with nv > nu and match the innovation's {r.shape}")
        q_full, r_full = np.linalg.qr(a, mode="complete")
        tri = r_full[:nu]
        if not np.all(np.isfinite(tri)) or np.min(np.abs(np.diag(tri))) <= 1e-12 * max(1.0, np.max(np.abs(tri))):
            return np.zeros(nu)  # the torques do not move the speeds apart: nothing to split
        inverse = np.linalg.inv(tri)
        least_squares = inverse @ (q_full[:, :nu].T @ r)
        beta = self.forgetting
        self._weight = beta * self._weight + 1.0
        self._p = beta * self._p + float(np.sum((q_full[:, nu:].T @ r) ** 2)) / (nv - nu)
        self._q = beta * self._q + float(least_squares @ least_squares) / nu
        self._t = beta * self._t + float(np.sum(inverse**2)) / nu  # tr((AᵀA)⁻¹) = ‖R⁻¹‖²_F
        torque = self.torque_variance
        if self._weight < self.min_weight or torque <= 0.0:
            return np.zeros(nu)
        ratio = self.speed_variance / torque
        return np.linalg.solve(a.T @ a + ratio * np.eye(nu), a.T @ r)


class PersistentShare:
    r"""How much of each component of a defect persists beyond its white noise: a weight in [0, 1].

    The observer's acceleration defect :math:`\delta_k` [N·m] (:mod:`brachio.controllers.observer`)
    is taken as :math:`\delta_k = p_k + w_k`: a part :math:`p` that lasts several calls (a
    push of 5–10 calls, a friction) and a white part :math:`w` (a torque noise of one call),
    per component. Two rates:

    - the white power, from lag-0 and lag-1 moments with a long memory :math:`\beta`,
      :math:`\hat\sigma_w^2 = \max(0, s_0 - s_1) / \sum_i \beta^i` with
      :math:`s_0 = \sum_i \beta^i \delta_{k-i}^2`, :math:`s_1 = \sum_i \beta^i \delta_{k-i}\delta_{k-i-1}`
      (a part that lasts from one call to the next counts in both, and cancels);
    - the defect now, a fast mean :math:`m_k = (1 - a) m_{k-1} + a\,\delta_k`, whose
      spread under white noise alone is :math:`\sigma_m^2 = \hat\sigma_w^2\, a / (2 - a)`.

    The weight is :math:`g_k = r^4 / (r^4 + c^4)`, :math:`r = m_k^2 / \sigma_m^2`:
    :math:`r` is a :math:`\chi^2_1` under white noise, so :math:`g < 0.06` until :math:`|m|`
    passes :math:`\sqrt{c/2}\,\sigma_m` and :math:`g > 0.94` past :math:`\sqrt{2c}\,\sigma_m`
    (with :math:`c = 16`: 2.8 and 5.7 σ). A push on a quiet defect (small :math:`\hat\sigma_w`)
    has :math:`g \approx 1` from its first calls. The fast mean restarts at a catch; the
    white power is kept (the sensors and actuators are the same).

    Args:
        forgetting: :math:`\beta` in (0, 1) of the white power (per call).
        margin: :math:`c` > 0.
        fast: :math:`a` in (0, 1] of the fast mean.
    """

    def __init__(self, forgetting: float = 0.98, margin: float = 16.0, fast: float = 0.5) -> None:
        for name, value, ok, rule in (
            ("forgetting", forgetting, 0.0 < forgetting < 1.0, "must be in (0, 1)"),
            ("margin", margin, margin > 0.0, "must be > 0"),
            ("fast", fast, 0.0 < fast <= 1.0, "must be in (0, 1]"),
        ):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (np.isfinite(value) and ok):
                raise ParamsError(name, value, rule)
        self.forgetting, self.margin, self.fast = float(forgetting), float(margin), float(fast)
        self._weight = 0.0
        self._s0 = self._s1 = 0.0  # broadcast to the defect's shape at the first update
        self.restart()

    def restart(self) -> None:
        """Forget the fast mean and the last defect (a catch); keep the white power."""
        self._mean = self._last = 0.0

    @property
    def white_power(self) -> np.ndarray | float:
        """:math:`\\hat\\sigma_w^2` per component [the defect's unit squared] (0 before any update)."""
        return np.maximum(self._s0 - self._s1, 0.0) / self._weight if self._weight else 0.0

    def update(self, defect: np.ndarray) -> np.ndarray:
        """Take in one call's defect (any shape, its unit); return :math:`g_k` (same shape, in [0, 1])."""
        defect = np.asarray(defect, dtype=float)
        beta, a = self.forgetting, self.fast
        self._s0 = beta * self._s0 + defect**2
        self._s1 = beta * self._s1 + defect * self._last
        self._weight = beta * self._weight + 1.0
        self._last = defect.copy()
        self._mean = (1.0 - a) * self._mean + a * defect
        spread = self.white_power * a / (2.0 - a)
        with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
            ratio = np.where(spread > 0.0, self._mean**2 / spread, np.where(self._mean != 0.0, np.inf, 0.0))
            quiet = (self.margin / ratio) ** 4  # inf where ratio is 0
        return 1.0 / (1.0 + quiet)


__all__ = ["InnovationNoise", "PersistentShare"]
