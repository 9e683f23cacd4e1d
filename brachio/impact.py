r"""The catch: a perfectly inelastic impact at the swing hand while the old grip opens.

At the catch the swing hand is stopped by an impulse of the line and the old grip
lets go at the same instant. Between the two, the robot is a free planar body chain:
its base (the old grip) may translate in the plane. On that *floating* model, with
generalised velocity :math:`\nu = (\dot p, \dot\theta)` (:math:`p` the old grip's
planar position [m]) and mass matrix :math:`M_f`, the velocity after the impact is the
projection of the velocity before onto the hand's constraint in the kinetic-energy
metric (Gauss's principle of least constraint for impulses):

.. math::

    \nu^+ = \arg\min_{J\nu = 0} \tfrac12\|\nu - \nu^-\|^2_{M_f}
          = \nu^- + M_f^{-1}J^T\Lambda, \qquad
    \Lambda = -(J M_f^{-1} J^T)^{-1} J\nu^-,

with :math:`J` (2 × 5) the in-plane rows of the swing hand's linear Jacobian and
:math:`\Lambda` [N·s] the line's impulse on the hand. The kinetic energy lost is
:math:`\tfrac12 (J\nu^-)^T (J M_f^{-1} J^T)^{-1} (J\nu^-) \ge 0`, and since the only
impulse acts at the hand, the angular momentum about the hand's point is conserved.
This is what ``pin.impulseDynamics(model, data, q, v, J, 0, 0)`` computes (the tests
compare the two); the projection is written here so that its terms (impulse, energy
lost) are at hand.

Pinocchio's pitfalls met here (``docs/design.md``): the impulse API differs between
versions (pin 4.1 takes the constraint Jacobian itself, or ``RigidConstraintModel`` s
after ``initConstraintDynamics``); a 3-D point contact on a planar chain has a zero row
(its out-of-plane direction), which makes :math:`JM^{-1}J^T` singular, hence only the
two in-plane rows here; and either needs a model whose base is free in the plane,
built here from the robot's own URDF with a root joint of two prismatic axes (x, z).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .reroot import reroot_angles, reroot_rates
from .robot import Robot

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True)
class Impact:
    """The result of a catch.

    Attributes:
        v_before: Floating-model velocity :math:`\\nu^-` (ṗx, ṗy, θ̇) [m/s, rad/s], shape (5,).
        v_after: Floating-model velocity :math:`\\nu^+`, shape (5,).
        impulse: Line's impulse on the hand, planar (x, y) [N·s], shape (2,).
        energy_before: Kinetic energy before [J].
        energy_after: Kinetic energy after [J].
        hand_speed: Speed of the catching hand before the impact [m/s].
        x_after: State (θ', θ̇') of the robot rooted at the new grip (:mod:`brachio.reroot`).
    """

    v_before: np.ndarray
    v_after: np.ndarray
    impulse: np.ndarray
    energy_before: float
    energy_after: float
    hand_speed: float
    x_after: np.ndarray

    @property
    def energy_lost(self) -> float:
        """Kinetic energy dissipated by the impact [J], ≥ 0."""
        return self.energy_before - self.energy_after


class FloatingRobot:
    """The robot's chain on a base free to translate in its plane (for impacts).

    Coordinates are :math:`(p_x, p_y, \\theta_1, \\theta_2, \\theta_3)`: the planar
    position [m] of the support hand and the robot's own angles [rad].

    Args:
        robot: The fixed-base robot whose URDF is reused.
    """

    def __init__(self, robot: Robot) -> None:
        root = pin.JointModelComposite()
        root.addJoint(pin.JointModelPX())  # world x: the plane's first axis
        root.addJoint(pin.JointModelPZ())  # world z: the plane's second axis (up)
        self.model = pin.buildModelFromXML(robot.urdf, root)
        self.model.gravity = robot.model.gravity.copy()
        self.data = self.model.createData()
        self.robot = robot
        self._hand_id = self.model.getFrameId(robot.end_effector_frame)
        self.plane = robot.plane

    def configuration(self, q: np.ndarray, grip: np.ndarray = (0.0, 0.0)) -> np.ndarray:
        """Floating coordinates of the fixed-base angles ``q`` with the support hand at ``grip`` [m]."""
        return np.concatenate([np.asarray(grip, dtype=float), np.asarray(q, dtype=float)])

    def mass_matrix(self, qf: np.ndarray) -> np.ndarray:
        """:math:`M_f` [kg, kg·m, kg·m²], full and symmetric, shape (5, 5)."""
        upper = np.triu(pin.crba(self.model, self.data, qf))
        return upper + np.triu(upper, 1).T

    def hand_jacobian(self, qf: np.ndarray) -> np.ndarray:
        """In-plane rows of the swing hand's linear Jacobian [m/rad, 1], shape (2, 5)."""
        jacobian = pin.computeFrameJacobian(self.model, self.data, qf, self._hand_id, _LWA)
        return self.plane @ jacobian[:3]

    def kinetic_energy(self, qf: np.ndarray, vf: np.ndarray) -> float:
        """:math:`\\tfrac12\\nu^T M_f\\nu` [J]."""
        return float(pin.computeKineticEnergy(self.model, self.data, qf, vf))

    def angular_momentum(self, qf: np.ndarray, vf: np.ndarray, point: np.ndarray) -> float:
        r"""Angular momentum [kg·m²/s] about the planar ``point`` [m], counter-clockwise positive.

        :math:`L_p = L_G + (c - p)\times m\dot c`, from Pinocchio's centroidal momentum.
        """
        momentum = pin.computeCentroidalMomentum(self.model, self.data, qf, vf)
        com = self.data.com[0]
        p = self.plane.T @ np.asarray(point, dtype=float)
        L = momentum.angular + np.cross(com - p, momentum.linear)
        normal = np.cross(self.plane[0], self.plane[1])
        return float(normal @ L)

    def catch(self, q: np.ndarray, v: np.ndarray) -> Impact:
        r"""The impact that stops the swing hand while the grip opens, from the fixed-base state.

        Args:
            q: Angles [rad] of the robot rooted at its support hand, shape (3,).
            v: Their rates [rad/s] (the support hand at rest), shape (3,).

        Returns:
            The :class:`Impact`, with the state of the robot rooted at the new grip.
        """
        qf = self.configuration(q)
        vf = np.concatenate([np.zeros(2), np.asarray(v, dtype=float)])
        M = self.mass_matrix(qf)
        J = self.hand_jacobian(qf)
        Minv_Jt = np.linalg.solve(M, J.T)
        hand_velocity = J @ vf
        impulse = -np.linalg.solve(J @ Minv_Jt, hand_velocity)
        v_after = vf + Minv_Jt @ impulse
        x_after = np.concatenate([reroot_angles(q), reroot_rates(v_after[2:])])
        return Impact(
            v_before=vf,
            v_after=v_after,
            impulse=impulse,
            energy_before=0.5 * float(vf @ M @ vf),
            energy_after=0.5 * float(v_after @ M @ v_after),
            hand_speed=float(np.linalg.norm(hand_velocity)),
            x_after=x_after,
        )


__all__ = ["FloatingRobot", "Impact"]
