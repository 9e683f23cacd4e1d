r"""The recovery's push away from the spheres: torques that turn a link near a sphere away from it.

While no swing can be planned the gait brakes the actuated joints
(:func:`~controllers.recovery.brake_and_return`), and a braked arm is carried wherever the
passive support arm swings it: on ``line-spheres`` seed 1 the swing arm, braked against
the grip's swing, went 2.8 cm into the sphere ahead (``docs/obstacles.md``). With spheres
near, the gait adds to the brake a push on the actuated joints along the gradient of
every clearance :math:`d_k` within a reach :math:`\rho` of its sphere, a spring on the depth
into that band and a damper on the speed toward the sphere:

.. math::

    \tau_a = \sum_{k:\ d_k < \rho} f_k\,\Big(\frac{\partial d_k}{\partial\theta_a}\Big)^T,
    \qquad f_k = \max\big(0,\ k_p(\rho - d_k) - k_d\min(0, \dot d_k)\big),
    \qquad \dot d_k = \frac{\partial d_k}{\partial\theta}\dot\theta,

a force f_k [N] along the link's outward normal mapped to the joints by the transpose of
the clearance's Jacobian (:class:`brachio.collision.Clearance`). The passive joint has no
torque: the support arm's own clearance is helped only through the other links.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from brachio.collision import Clearance
from brachio.exceptions import ParamsError
from brachio.robot import Robot


@dataclass(frozen=True)
class PushOff:
    """Gains of the push away from the spheres (module docstring).

    Attributes:
        reach: ρ [m]: a link nearer a sphere than this is pushed away.
        stiffness: k_p [N/m] on the depth into that band.
        damping: k_d [N·s/m] on the speed toward the sphere.
    """

    reach: float = 0.10
    stiffness: float = 600.0
    damping: float = 60.0

    def __post_init__(self) -> None:
        for name, unit in (("reach", "m"), ("stiffness", "N/m"), ("damping", "N·s/m")):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
                raise ParamsError(f"push_off.{name}", value, f"must be a finite number >= 0 [{unit}]")

    def torques(self, robot: Robot, clearance: Clearance, x: np.ndarray) -> np.ndarray:
        """τ_a [N·m] of the module docstring at the state ``x`` (θ, θ̇), shape (nu,); not clipped."""
        q, v = x[: robot.nq], x[robot.nq :]
        if clearance.size == 0:
            return np.zeros(robot.nu)
        d, jacobian = clearance.distances_and_jacobian(q)
        speed = jacobian @ v
        force = np.maximum(self.stiffness * (self.reach - d) - self.damping * np.minimum(speed, 0.0), 0.0)
        force[d >= self.reach] = 0.0
        return jacobian[:, robot.actuated].T @ force


__all__ = ["PushOff"]
