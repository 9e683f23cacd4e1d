r"""The dynamics of a planar robot of revolute joints on Pinocchio: eq. (1), (2) and the steps of eq. (19).

.. math::

    M(\theta)\ddot\theta + V(\theta, \dot\theta)\dot\theta + G(\theta)
        = B\tau - F_v\dot\theta, \qquad F_v = \mathrm{diag}(b),

with :math:`B` selecting the actuated joints (eq. 4) and :math:`b` the joints' viscous
friction. :class:`Dynamics` is what :class:`brachio.robot.Robot` adds to a Pinocchio
model for the equations of motion; it reads the robot's ``model``, ``data``, ``B``,
``damping``, ``actuated``, ``nq``, ``nv`` and ``nu``. Pinocchio's pitfalls handled here
(``docs/design.md``): ``aba``, ``rnea`` and ``nonLinearEffects`` ignore ``model.damping``
(the damping torque is added to the input, and :math:`-M^{-1}F_v` to
:math:`\partial\ddot\theta/\partial\dot\theta`); ``crba`` and ``computeMinverse`` may fill
only the upper triangle (symmetrised). A step's derivatives are the N = 1 rollout
(:mod:`brachio.rollout`).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from . import rollout


def _symmetrize_upper(matrix: np.ndarray) -> np.ndarray:
    """Return the symmetric matrix whose upper triangle is that of ``matrix``."""
    upper = np.triu(matrix)
    return upper + np.triu(upper, 1).T


class Dynamics:
    """Dynamics, state-space form, steps and energy of a robot (a base of :class:`brachio.robot.Robot`)."""

    model: pin.Model
    data: pin.Data
    B: np.ndarray
    damping: np.ndarray
    actuated: np.ndarray
    nq: int
    nv: int
    nu: int

    # Dynamics, eq. (1) --------------------------------------------------------------

    def torque(self, u: np.ndarray) -> np.ndarray:
        r"""Joint torques :math:`B\tau` [N·m] of the actuated torques ``u``, shape (nv,)."""
        return self.B @ u

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        r"""Joint-space inertia :math:`M(\theta)` [kg·m²], full and symmetric (CRBA)."""
        return _symmetrize_upper(pin.crba(self.model, self.data, q))

    def coriolis(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        r"""Coriolis and centrifugal torques :math:`V(\theta, \dot\theta)\dot\theta` [N·m]."""
        nle = pin.nonLinearEffects(self.model, self.data, q, v)
        return nle - pin.computeGeneralizedGravity(self.model, self.data, q)

    def gravity(self, q: np.ndarray) -> np.ndarray:
        r"""Gravity torques :math:`G(\theta) = \partial U / \partial\theta` [N·m]."""
        return pin.computeGeneralizedGravity(self.model, self.data, q).copy()

    def friction(self, v: np.ndarray) -> np.ndarray:
        r"""Viscous friction torques :math:`F_v\dot\theta = \mathrm{diag}(b)\dot\theta` [N·m]."""
        return self.damping * v

    def forward_dynamics(
        self, q: np.ndarray, v: np.ndarray, u: np.ndarray, tau_ext: np.ndarray | None = None
    ) -> np.ndarray:
        r"""Joint accelerations [rad/s²] of eq. (1), by ABA with the joint damping.

        .. math::

            \ddot\theta = M^{-1}(\theta)\left(B u - V(\theta,\dot\theta)\dot\theta
                - G(\theta) - F_v\dot\theta\right)

        Args:
            q: Joint angles [rad], shape (nq,).
            v: Joint velocities [rad/s], shape (nv,).
            u: Torques of the actuated joints [N·m], shape (nu,).
            tau_ext: Optional external joint torques [N·m], shape (nv,), added to
                the right-hand side (a push, a disturbance).
        """
        tau = self.B @ u - self.damping * v
        if tau_ext is not None:
            tau = tau + tau_ext
        return pin.aba(self.model, self.data, q, v, tau).copy()

    def inverse_dynamics(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        r"""Joint torques [N·m] that produce accelerations ``a`` [rad/s²] (RNEA with damping).

        .. math:: \tau = M(\theta)a + V(\theta,\dot\theta)\dot\theta + G(\theta) + F_v\dot\theta

        Returns all nv torques; the passive joints' entries are what the grip would
        have to supply, zero only for a motion the robot can make unaided.
        """
        return pin.rnea(self.model, self.data, q, v, a) + self.damping * v

    def dynamics_derivatives(
        self, q: np.ndarray, v: np.ndarray, u: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r"""Partial derivatives of :math:`\ddot\theta` (analytic, ``computeABADerivatives``).

        With :math:`\tau = Bu - F_v\dot\theta`,

        .. math::

            \frac{\partial\ddot\theta}{\partial\dot\theta}
                = \left.\frac{\partial\,\mathrm{ABA}}{\partial\dot\theta}\right|_\tau
                  - M^{-1}F_v, \qquad
            \frac{\partial\ddot\theta}{\partial u} = M^{-1}B.

        Returns:
            ``(ddq_dq, ddq_dv, ddq_du)`` of shapes (nv, nq), (nv, nv), (nv, nu).
        """
        tau = self.B @ u - self.damping * v
        ddq_dq, ddq_dv, minv = pin.computeABADerivatives(self.model, self.data, q, v, tau)
        minv = _symmetrize_upper(minv)
        return ddq_dq.copy(), ddq_dv - minv * self.damping, minv[:, self.actuated]

    # State space, eq. (2) and (19) --------------------------------------------------

    def f(self, x: np.ndarray) -> np.ndarray:
        r"""Drift of eq. (2): :math:`f(x) = [\dot\theta;\ -M^{-1}(V\dot\theta + G + F_v\dot\theta)]`."""
        q, v = x[: self.nq], x[self.nq :]
        return np.concatenate([v, self.forward_dynamics(q, v, np.zeros(self.nu))])

    def g(self, x: np.ndarray) -> np.ndarray:
        r"""Input matrix of eq. (2): :math:`g(x) = [0;\ M^{-1}(\theta)B]`, shape (2nv, nu).

        With it, :math:`\dot x = f(x) + g(x)u` for the actuated torques ``u`` [N·m].
        """
        minv = pin.computeMinverse(self.model, self.data, x[: self.nq])
        minv = _symmetrize_upper(minv)
        return np.vstack([np.zeros((self.nv, self.nu)), minv[:, self.actuated]])

    def state_derivative(
        self, x: np.ndarray, u: np.ndarray, tau_ext: np.ndarray | None = None
    ) -> np.ndarray:
        r""":math:`\dot x = [\dot\theta;\ \ddot\theta]` for the state ``x = (θ, θ̇)`` and torques ``u``."""
        q, v = x[: self.nq], x[self.nq :]
        return np.concatenate([v, self.forward_dynamics(q, v, u, tau_ext)])

    def euler_step(self, x: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
        r"""One explicit Euler step of eq. (19): :math:`x_{k+1} = x_k + T(f(x_k) + g(x_k)u_k)`.

        Args:
            x: State ``(θ, θ̇)`` in [rad] and [rad/s], shape (2nv,).
            u: Actuated torques [N·m], held over the step.
            dt: Step :math:`T` in [s].
        """
        return x + dt * self.state_derivative(x, u)

    def rk4_step(
        self, x: np.ndarray, u: np.ndarray, dt: float, tau_ext: np.ndarray | None = None
    ) -> np.ndarray:
        r"""One classical Runge–Kutta step of :math:`\dot x = f(x) + g(x)u`, over ``dt`` [s].

        ``u`` (and the optional external joint torque ``tau_ext``) is held over the step.
        Four ABA calls; the stages' arithmetic is compiled (:func:`brachio.rollout.rk4_step_into`).
        """
        out = np.empty(self.nq + self.nv)
        rollout.rk4_step_into(self, np.asarray(x, dtype=float), self._joint_torque(u, tau_ext), dt, out)
        return out

    def _joint_torque(self, u: np.ndarray, tau_ext: np.ndarray | None = None) -> np.ndarray:
        """:math:`Bu` (+ ``tau_ext``) [N·m], shape (nv,)."""
        tau_u = self.B @ u
        return tau_u if tau_ext is None else tau_u + tau_ext

    # Energy -------------------------------------------------------------------------

    def kinetic_energy(self, q: np.ndarray, v: np.ndarray) -> float:
        r"""Kinetic energy :math:`\tfrac12\dot\theta^T M\dot\theta` [J]."""
        return float(pin.computeKineticEnergy(self.model, self.data, q, v))

    def potential_energy(self, q: np.ndarray) -> float:
        """Potential energy in gravity [J], zero for every centre of mass on the line."""
        return float(pin.computePotentialEnergy(self.model, self.data, q))

    def energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """Total mechanical energy [J]."""
        return self.kinetic_energy(q, v) + self.potential_energy(q)

    # Prediction model for optimal control (eq. 19) ----------------------------------

    def continuous_derivatives(
        self, x: np.ndarray, u: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r"""State derivative :math:`\dot x` and its Jacobians, in one ABA-derivatives pass.

        .. math::

            F_x = \begin{bmatrix} 0 & I \\ \partial\ddot\theta/\partial\theta &
                \partial\ddot\theta/\partial\dot\theta \end{bmatrix}, \qquad
            F_u = \begin{bmatrix} 0 \\ M^{-1}B \end{bmatrix}

        with the damping handled as in :meth:`dynamics_derivatives`.

        Returns:
            ``(xdot, Fx, Fu)`` of shapes (2nv,), (2nv, 2nv), (2nv, nu).
        """
        nq = self.nq
        v = x[nq:]
        ddq_dq, ddq_dv, ddq_du = self.dynamics_derivatives(x[:nq], v, u)
        nx = nq + self.nv
        Fx = np.zeros((nx, nx))
        Fx[:nq, nq:] = np.eye(nq)
        Fx[nq:, :nq] = ddq_dq
        Fx[nq:, nq:] = ddq_dv
        Fu = np.zeros((nx, self.nu))
        Fu[nq:] = ddq_du
        # computeABADerivatives also left θ̈ itself in data.ddq.
        return np.concatenate([v, self.data.ddq]), Fx, Fu

    def euler_step_derivatives(
        self, x: np.ndarray, u: np.ndarray, dt: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r"""One Euler step of eq. (19) and its Jacobians: the N = 1 rollout without frames.

        .. math::

            x_{k+1} = x_k + T\dot x(x_k, u_k), \qquad
            A = \partial x_{k+1}/\partial x_k = I + T F_x, \qquad
            B = \partial x_{k+1}/\partial u_k = T F_u.

        Args:
            x: State ``(θ, θ̇)`` [rad, rad/s], shape (2nv,).
            u: Actuated torques [N·m], shape (nu,).
            dt: Step :math:`T` [s].

        Returns:
            ``(x_next, A, B)`` of shapes (2nv,), (2nv, 2nv), (2nv, nu).
        """
        xs, A, B = rollout.euler_derivatives(self, x, np.reshape(u, (1, self.nu)), dt, ())[:3]
        return xs[1], A[0], B[0]

    def rk4_step_derivatives(
        self, x: np.ndarray, u: np.ndarray, dt: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r"""One classical RK4 step (as :meth:`rk4_step`) and its Jacobians: the N = 1 rollout without frames.

        With :math:`k_1 = \dot x(x)`, :math:`k_2 = \dot x(x + \tfrac{T}{2}k_1)`,
        :math:`k_3 = \dot x(x + \tfrac{T}{2}k_2)`, :math:`k_4 = \dot x(x + Tk_3)`, each
        stage's Jacobians follow from the previous stage's:
        :math:`\partial k_2/\partial x = F_x^{(2)}(I + \tfrac{T}{2}\partial k_1/\partial x)`, ...
        (Pinocchio's ABA derivatives at each stage; :func:`brachio.rollout.rk4_step_into`).

        Returns:
            ``(x_next, A, B)`` of shapes (2nv,), (2nv, 2nv), (2nv, nu).
        """
        xs, A, B = rollout.rk4_derivatives(self, x, np.reshape(u, (1, self.nu)), dt, ())[:3]
        return xs[1], A[0], B[0]


__all__ = ["Dynamics"]
