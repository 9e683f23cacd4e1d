r"""Pinocchio model of a planar brachiation robot: dynamics, derivatives, hand kinematics.

:class:`Robot` wraps a Pinocchio ``Model`` and its ``Data`` with what the paper adds
to a rigid-body tree (eq. 1):

.. math::

    M(\theta)\ddot\theta + V(\theta, \dot\theta)\dot\theta + G(\theta)
        = B\tau - F_v\dot\theta, \qquad F_v = \mathrm{diag}(b),

where :math:`B` selects the actuated joints (eq. 4) and :math:`b` holds the joints'
viscous friction coefficients (URDF ``<dynamics damping>``).

Every public method speaks the paper's planar coordinates: a point's (x, y) are its
coordinates along the plane's basis (e1, e2), which for the brachiator of
``docs/design.md`` are the world x and z axes, so that y = 0 is the line.

Pinocchio's pitfalls (``docs/design.md``) are handled here and nowhere else:

- ``aba``, ``rnea`` and ``nonLinearEffects`` ignore ``model.damping``: the damping
  torque :math:`-F_v\dot\theta` is added to the input torque, and
  :math:`-M^{-1}F_v` to :math:`\partial\ddot\theta/\partial\dot\theta`;
- ``crba`` may fill only the upper triangle: the mass matrix is symmetrised;
- frame velocities are asked for in ``LOCAL_WORLD_ALIGNED``;
- ``getFrameVelocityDerivatives`` in ``LOCAL_WORLD_ALIGNED`` misses the frame's
  rotation: the derivatives are taken in ``LOCAL`` and rotated here.
"""

from __future__ import annotations

import os
from os import PathLike
from pathlib import Path
from typing import Sequence

import numpy as np
import pinocchio as pin

from . import kernels
from . import urdf as urdf_module
from .exceptions import FrameNotFound, URDFError
from .params import RobotParams
from .mesh_paths import check_mesh_paths, default_package_dirs
from .urdf_physics import check_urdf_physics

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_REVOLUTE = {
    "JointModelRX",
    "JointModelRY",
    "JointModelRZ",
    "JointModelRevoluteUnaligned",
}


def _symmetrize_upper(matrix: np.ndarray) -> np.ndarray:
    """Return the symmetric matrix whose upper triangle is that of ``matrix``."""
    upper = np.triu(matrix)
    return upper + np.triu(upper, 1).T


class Robot:
    r"""A planar robot of revolute joints, some of them passive, on Pinocchio.

    Build the brachiator of the paper with ``Robot(params)``, or load any planar
    revolute robot with :meth:`from_urdf`.

    Attributes:
        model: Pinocchio model; its ``damping`` holds :math:`b` in [N·m·s/rad].
        data: Pinocchio data, scratch space for every call.
        urdf: URDF text the model was built from.
        package_dirs: Folders searched for the URDF's ``package://`` meshes.
        params: The :class:`RobotParams` of a brachiator, or None for a loaded URDF.
        nq: Number of joint coordinates, equal to ``nv``.
        nv: Number of joint velocities.
        nu: Number of actuated joints, the length of ``u``.
        actuated: Indices in ``v`` of the actuated joints.
        B: Input selection matrix of eq. (4), shape (nv, nu).
        damping: Viscous friction coefficients :math:`b`, shape (nv,), [N·m·s/rad].
        plane: Rows e1, e2 of the plane's basis in the world frame, shape (2, 3):
            planar (x, y) of a world point p are ``plane @ p``.
        q_lower, q_upper: Joint angle bounds [rad], shape (nq,); ±inf where none.
        v_max: Joint speed bounds [rad/s], shape (nv,); inf where none.
        tau_max: Torque bounds of the actuated joints [N·m], shape (nu,); inf where none.
        end_effector_frame: Name of the end effector's frame (the swing hand).
        support_frame: Name of the support hand's frame, or None.
    """

    def __init__(self, params: RobotParams | None = None) -> None:
        """Build the brachiator with the given parameters (Table 1 when omitted).

        The model goes through the URDF of :func:`brachio.urdf.build`, so that what
        Pinocchio simulates is exactly what the URDF file says.
        """
        params = RobotParams.paper() if params is None else params
        text = urdf_module.build(params)
        model = pin.buildModelFromXML(text)
        model.gravity.linear = np.array([0.0, 0.0, -params.gravity])
        self._setup(
            model,
            text,
            end_effector=urdf_module.SWING_HAND,
            support=urdf_module.SUPPORT_HAND,
            passive=(0,),
        )
        self.params = params
        self.q_lower = np.full(self.nq, -params.limits.q_max)
        self.q_upper = np.full(self.nq, params.limits.q_max)
        self.v_max = np.full(self.nv, params.limits.v_max)
        self.tau_max = np.full(self.nu, params.limits.tau_max)
        names = [self.model.names[i] for i in range(1, self.model.njoints)]
        if names != list(urdf_module.JOINT_NAMES):  # pragma: no cover - a URDF bug
            raise URDFError(f"joint order {names} is not {list(urdf_module.JOINT_NAMES)}")

    @classmethod
    def from_toml(cls, path: str | PathLike) -> "Robot":
        """The brachiator with the parameters of a TOML file (``RobotParams.from_toml``)."""
        return cls(RobotParams.from_toml(path))

    @classmethod
    def from_urdf(
        cls,
        source: str | PathLike,
        *,
        end_effector: str,
        end_effector_offset: Sequence[float] | None = None,
        support: str | None = None,
        passive: Sequence[int] = (0,),
        gravity: float | None = None,
        package_dirs: Sequence[str | PathLike] | None = None,
    ) -> "Robot":
        r"""Load a planar robot of revolute joints from a URDF file or string.

        Args:
            source: Path to a URDF file, or the URDF text itself.
            end_effector: Name of the frame (link or joint) of the end effector.
            end_effector_offset: Position [m] of the end effector point in that
                frame; when given, a frame ``f"{end_effector}_tip"`` is added there.
            support: Name of the support hand's frame, if the URDF has one.
            passive: Indices in ``v`` of the unactuated joints (default: the first).
            gravity: Gravitational acceleration in [m/s²] along world −z; Pinocchio's
                default (9.81) when omitted.
            package_dirs: Folders in which ``package://NAME/...`` mesh paths are
                looked up (as ``NAME/...``); by default, the URDF file's own folder and
                the installed robot data's share folder
                (:func:`brachio.mesh_paths.default_package_dirs`). No mesh path may
                leave these folders.

        Returns:
            The robot, with limits read from the URDF (a zero range or zero effort
            means "no limit" and becomes ±inf).

        Raises:
            URDFError: The URDF cannot be parsed, its physics is invalid (a mass
                ≤ 0, an inertia not positive semidefinite, a zero axis, reversed
                limits: :mod:`brachio.urdf_physics`), a joint is not revolute, the joint
                axes are not parallel (the robot is not planar), or ``passive``
                names a joint that does not exist.
            FrameNotFound: ``end_effector`` or ``support`` is not a frame of the model.
        """
        text, path = _read_urdf(source)
        check_urdf_physics(text, path)
        options = {  # how to load it again (brachio.robot_record)
            "end_effector": end_effector,
            "end_effector_offset": None if end_effector_offset is None else [float(c) for c in end_effector_offset],
            "support": support,
            "passive": [int(i) for i in passive],
            "gravity": None if gravity is None else float(gravity),
        }
        try:
            model = pin.buildModelFromXML(text)
        except Exception as error:  # Pinocchio raises ValueError or RuntimeError
            where = f" {path}" if path else ""
            raise URDFError(f"cannot parse URDF{where}: {error}") from None
        if gravity is not None:
            model.gravity.linear = np.array([0.0, 0.0, -float(gravity)])
        robot = cls.__new__(cls)
        if end_effector_offset is not None:
            parent = _frame_id(model, end_effector)
            frame = model.frames[parent]
            offset = np.asarray(end_effector_offset, dtype=float).reshape(3)
            placement = frame.placement * pin.SE3(np.eye(3), offset)
            name = f"{end_effector}_tip"
            model.addFrame(pin.Frame(name, frame.parentJoint, parent, placement, pin.FrameType.OP_FRAME))
            end_effector = name
        robot._setup(model, text, end_effector=end_effector, support=support, passive=passive)
        robot.params = None
        robot.urdf_options = options
        robot.urdf_path = path
        if package_dirs is not None:
            robot.package_dirs = [os.fspath(d) for d in package_dirs]
        elif path is not None:
            robot.package_dirs = default_package_dirs(path)
        lower, upper = model.lowerPositionLimit.copy(), model.upperPositionLimit.copy()
        no_range = ~(upper > lower)
        lower[no_range], upper[no_range] = -np.inf, np.inf
        robot.q_lower, robot.q_upper = lower, upper
        v_max = model.velocityLimit.copy()
        v_max[~(v_max > 0)] = np.inf
        robot.v_max = v_max
        tau_max = model.effortLimit[robot.actuated].copy()
        tau_max[~(tau_max > 0)] = np.inf
        robot.tau_max = tau_max
        return robot

    def _setup(
        self,
        model: pin.Model,
        text: str,
        *,
        end_effector: str,
        support: str | None,
        passive: Sequence[int],
    ) -> None:
        """Check that the model is planar and revolute, and set the attributes."""
        if model.nq != model.nv:
            raise URDFError(
                f"nq = {model.nq} != nv = {model.nv}: every joint must be 'revolute' "
                "(a URDF 'continuous' joint has two coordinates in Pinocchio)"
            )
        if model.nv == 0:
            raise URDFError("the URDF has no movable joint")
        data = model.createData()
        pin.forwardKinematics(model, data, pin.neutral(model))
        axes = []
        for j in range(1, model.njoints):
            joint = model.joints[j]
            kind = joint.shortname()
            if kind not in _REVOLUTE:
                raise URDFError(
                    f"joint {model.names[j]!r} is a {kind}: brachio models revolute joints only"
                )
            local_axis = _revolute_axis(joint, kind)
            axes.append(data.oMi[j].rotation @ local_axis)
        normal = axes[0] / np.linalg.norm(axes[0])
        for j, axis in enumerate(axes, start=1):
            if not np.linalg.norm(np.cross(normal, axis)) <= 1e-9:  # NaN fails too
                raise URDFError(
                    f"joint {model.names[j]!r} turns about {np.round(axis, 6).tolist()}, not "
                    f"parallel to {np.round(normal, 6).tolist()}: the robot is not planar"
                )
        self.plane = _plane_basis(normal)
        self.model = model
        self.data = data
        self.urdf = text
        self.urdf_path = None
        self.package_dirs: list[str] = []
        self.nq, self.nv = model.nq, model.nv
        passive = [int(i) for i in passive]
        for i in passive:
            if not 0 <= i < self.nv:
                raise URDFError(f"passive joint index {i} is not in [0, {self.nv})")
        self.actuated = np.array([i for i in range(self.nv) if i not in passive], dtype=int)
        self.nu = len(self.actuated)
        self.B = np.zeros((self.nv, self.nu))
        self.B[self.actuated, np.arange(self.nu)] = 1.0
        self.damping = np.array(model.damping, dtype=float)
        # For kernels.euler_knot and euler_advance: the damping and the plane's basis, and placeholders
        # for the hand's inputs at knot 0.
        self._knot_consts = np.concatenate([self.damping, self.plane.reshape(-1)])
        self._no_hand = (np.zeros((4, 4)), np.zeros((6, self.nv)), np.zeros((6, self.nv)))
        self._euler_layouts: dict = {}
        self.end_effector_frame = end_effector
        self.support_frame = support
        self._ee_id = _frame_id(model, end_effector)
        self._support_id = None if support is None else _frame_id(model, support)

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
        Four ABA calls; the stages' arithmetic is compiled (:func:`brachio.kernels.rk4_stage`).
        """
        out = np.empty(self.nq + self.nv)
        self._rk4(np.asarray(x, dtype=float), self._joint_torque(u, tau_ext), dt, out)
        return out

    def _joint_torque(self, u: np.ndarray, tau_ext: np.ndarray | None = None) -> np.ndarray:
        """:math:`Bu` (+ ``tau_ext``) [N·m], shape (nv,)."""
        tau_u = self.B @ u
        return tau_u if tau_ext is None else tau_u + tau_ext

    def _rk4(self, x: np.ndarray, tau_u: np.ndarray, dt: float, out: np.ndarray, A=None, B=None) -> None:
        """An RK4 step from ``x`` under the joint torque ``tau_u`` into ``out``; with ``A``, ``B``, its Jacobians too."""
        model, data, nq = self.model, self.data, self.nq
        damping = self.damping
        y = x.copy()
        q, v = y[:nq], y[nq:]  # views: the kernels move the stage point in place
        tau = tau_u - damping * v
        k_sum = np.zeros(x.shape[0])
        if A is None:
            aba, stage = pin.aba, kernels.rk4_stage
            for s in range(4):
                stage(s, dt, aba(model, data, q, v, tau), damping, tau_u, x, y, k_sum, tau, out)
            return
        nx = x.shape[0]
        dy_dx, dy_du = np.eye(nx), np.zeros((nx, self.nu))
        A_sum, B_sum = np.zeros((nx, nx)), np.zeros((nx, self.nu))
        aba_derivatives, stage_derivatives = pin.computeABADerivatives, kernels.rk4_stage_derivatives
        ddq, actuated = data.ddq, self.actuated
        for s in range(4):
            ddq_dq, ddq_dv, minv = aba_derivatives(model, data, q, v, tau)
            stage_derivatives(
                s, dt, ddq, ddq_dq, ddq_dv, minv, damping, actuated, tau_u, x, y, dy_dx, dy_du, k_sum, A_sum,
                B_sum, tau, out, A, B,
            )  # fmt: skip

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

    # Hand kinematics, planar (x, y) -------------------------------------------------

    def center_of_mass(self, q: np.ndarray) -> np.ndarray:
        """Planar position (x, y) [m] of the whole robot's centre of mass."""
        return self.plane @ pin.centerOfMass(self.model, self.data, q)

    def _frame_position(self, q: np.ndarray, frame_id: int) -> np.ndarray:
        pin.forwardKinematics(self.model, self.data, q)
        placement = pin.updateFramePlacement(self.model, self.data, frame_id)
        return self.plane @ placement.translation

    def end_effector(self, q: np.ndarray) -> np.ndarray:
        """Planar position (x, y) [m] of the end effector (the swing hand)."""
        return self._frame_position(q, self._ee_id)

    def support_hand(self, q: np.ndarray) -> np.ndarray:
        """Planar position (x, y) [m] of the support hand (the grip)."""
        if self._support_id is None:
            raise FrameNotFound("<support hand>", [f.name for f in self.model.frames])
        return self._frame_position(q, self._support_id)

    def end_effector_velocity(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        r"""Planar velocity :math:`\dot X = J(\theta)\dot\theta` [m/s] of the end effector."""
        pin.forwardKinematics(self.model, self.data, q, v)
        velocity = pin.getFrameVelocity(self.model, self.data, self._ee_id, _LWA)
        return self.plane @ velocity.linear

    def end_effector_jacobian(self, q: np.ndarray) -> np.ndarray:
        r"""Planar Jacobian :math:`J = \partial X / \partial\theta` [m/rad], shape (2, nq)."""
        jacobian = pin.computeFrameJacobian(self.model, self.data, q, self._ee_id, _LWA)
        return self.plane @ jacobian[:3]

    def end_effector_derivatives(
        self, q: np.ndarray, v: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        r"""End effector position, velocity and their derivatives, in one pass.

        Returns:
            ``(X, Xdot, J, dXdot_dq)``: planar position [m], velocity [m/s], the
            Jacobian :math:`J = \partial X/\partial\theta = \partial\dot X/\partial\dot\theta`
            (2, nq), and :math:`\partial\dot X/\partial\theta` (2, nq) [m/(rad·s)].
        """
        model, data = self.model, self.data
        pin.computeForwardKinematicsDerivatives(model, data, q, v, np.zeros(self.nv))
        placement = pin.updateFramePlacement(model, data, self._ee_id)
        # In LOCAL_WORLD_ALIGNED, Pinocchio's velocity derivatives omit the turning of
        # the frame (checked against finite differences): take the LOCAL ones and
        # rotate them, d(R v)/dq = R dv/dq − [R v]× J_ω, with J_ω = R J_local,ω.
        dv_dq, dv_dv = pin.getFrameVelocityDerivatives(model, data, self._ee_id, pin.LOCAL)
        rotation = placement.rotation
        velocity = rotation @ pin.getFrameVelocity(model, data, self._ee_id, pin.LOCAL).linear
        angular_jacobian = rotation @ dv_dv[3:]
        dvel_dq = rotation @ dv_dq[:3] - np.cross(velocity, angular_jacobian, axisa=0, axisb=0, axisc=0)
        plane = self.plane
        return (
            plane @ placement.translation,
            plane @ velocity,
            plane @ (rotation @ dv_dv[:3]),
            plane @ dvel_dq,
        )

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
        r"""One Euler step of eq. (19) and its Jacobians, from one ABA-derivatives call.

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
        xdot, Fx, Fu = self.continuous_derivatives(x, u)
        Fx *= dt
        Fx[np.diag_indices_from(Fx)] += 1.0
        Fu *= dt
        return x + dt * xdot, Fx, Fu

    def rk4_step_derivatives(
        self, x: np.ndarray, u: np.ndarray, dt: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r"""One classical RK4 step (as :meth:`rk4_step`) and its Jacobians, by the chain rule.

        With :math:`k_1 = \dot x(x)`, :math:`k_2 = \dot x(x + \tfrac{T}{2}k_1)`,
        :math:`k_3 = \dot x(x + \tfrac{T}{2}k_2)`, :math:`k_4 = \dot x(x + Tk_3)`, each
        stage's Jacobians follow from the previous stage's:
        :math:`\partial k_2/\partial x = F_x^{(2)}(I + \tfrac{T}{2}\partial k_1/\partial x)`, ...
        (Pinocchio's ABA derivatives at each stage; the products compiled,
        :func:`brachio.kernels.rk4_stage_derivatives`).

        Returns:
            ``(x_next, A, B)`` of shapes (2nv,), (2nv, 2nv), (2nv, nu).
        """
        nx = self.nq + self.nv
        out, A, B = np.empty(nx), np.empty((nx, nx)), np.empty((nx, self.nu))
        self._rk4(np.asarray(x, dtype=float), self._joint_torque(u), dt, out, A, B)
        return out, A, B

    def _hand_at(self, j: int, q: np.ndarray, v: np.ndarray, X: np.ndarray, Xdot: np.ndarray) -> None:
        """The hand's planar position and velocity at the state (q, v) into row j − 1 (one FK pass)."""
        model, data, fid = self.model, self.data, self._ee_id
        pin.forwardKinematics(model, data, q, v)
        placement = pin.updateFramePlacement(model, data, fid).homogeneous
        velocity = pin.getFrameVelocity(model, data, fid, _LWA).linear
        kernels.hand_position_velocity(j, placement, velocity, self.plane, X, Xdot)

    def _hand_derivatives_at(self, j, q, v, X, Xdot, J, dXdot_dq, kinematics: bool = True) -> None:
        """The hand's position, velocity and their derivatives at (q, v) into row j − 1.

        With ``kinematics`` False, Pinocchio's data already holds the kinematics and
        their derivatives at (q, v) (as ``computeABADerivatives`` leaves them).
        """
        model, data, fid = self.model, self.data, self._ee_id
        if kinematics:
            pin.computeForwardKinematicsDerivatives(model, data, q, v, np.zeros(self.nv))
        dvel_dq, dvel_dv = pin.getFrameVelocityDerivatives(model, data, fid, pin.LOCAL)
        placement = pin.updateFramePlacement(model, data, fid).homogeneous
        kernels.hand_derivatives(j, placement, dvel_dq, dvel_dv, v, self.plane, X, Xdot, J, dXdot_dq)

    def rk4_rollout(self, x0: np.ndarray, us: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """RK4 rollout under ``us`` and the hand's path: ``(xs, X, Xdot)`` as :meth:`euler_rollout`."""
        nq = self.nq
        N = us.shape[0]
        views = self._rollout_buffers(x0, us)[1]
        xs, tau_u = views[0], views[7]
        X, Xdot = np.empty((N, 2)), np.empty((N, 2))
        for k in range(N):
            x = xs[k + 1]
            self._rk4(xs[k], tau_u[k], dt, x)
            self._hand_at(k + 1, x[:nq], x[nq:], X, Xdot)
        return xs, X, Xdot

    def rk4_rollout_derivatives(self, x0: np.ndarray, us: np.ndarray, dt: float):
        """RK4 rollout with its step and hand Jacobians.

        Returns:
            ``(xs, A, B, X, Xdot, J, dXdot_dq)``, as :meth:`euler_rollout_derivatives`.
        """
        nq, nu = self.nq, self.nu
        nx = nq + self.nv
        N = us.shape[0]
        views = self._rollout_buffers(x0, us)[1]
        xs, tau_u = views[0], views[7]
        A, B = np.empty((N, nx, nx)), np.empty((N, nx, nu))
        X, Xdot, J, dXdot_dq = np.empty((N, 2)), np.empty((N, 2)), np.empty((N, 2, nq)), np.empty((N, 2, nq))
        for k in range(N):
            x = xs[k + 1]
            self._rk4(xs[k], tau_u[k], dt, x, A[k], B[k])
            self._hand_derivatives_at(k + 1, x[:nq], x[nq:], X, Xdot, J, dXdot_dq)
        return xs, A, B, X, Xdot, J, dXdot_dq

    def end_effector_state(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Planar position (x, y) [m] and velocity [m/s] of the end effector, one FK pass."""
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, q, v)
        placement = pin.updateFramePlacement(model, data, self._ee_id)
        velocity = pin.getFrameVelocity(model, data, self._ee_id, _LWA)
        return self.plane @ placement.translation, self.plane @ velocity.linear

    def euler_rollout(
        self, x0: np.ndarray, us: np.ndarray, dt: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r"""Euler rollout of eq. (19) under ``us`` and the hand's path, with lean per-step work.

        Same numbers as repeated :meth:`euler_step` and :meth:`end_effector_state`, for
        the NMPC's line search, which runs it many times per control call: per step one
        ABA, one forward kinematics pass for the hand, and one compiled call
        (:mod:`brachio.kernels`) for the integration and the hand's planar coordinates.

        Args:
            x0: Initial state [rad, rad/s], shape (2nv,).
            us: Torques [N·m], shape (N, nu).
            dt: Step T [s].

        Returns:
            ``(xs, X, Xdot)``: states :math:`x_0..x_N` (N+1, 2nv), hand positions and
            velocities at knots 1..N [m], [m/s], (N, 2) each.
        """
        model, data = self.model, self.data
        N, nu = us.shape[0], self.nu
        work, views = self._rollout_buffers(x0, us)
        xs, (q, v, tau) = views[0], views[8:]
        X = np.empty((N, 2))
        Xdot = np.empty((N, 2))
        aba, advance, consts = pin.aba, kernels.euler_advance, self._knot_consts
        for k in range(N):
            advance(k, N, nu, dt, aba(model, data, q, v, tau), consts, work)
            # ABA's own kinematics are not all of the forward kinematics (its oMi, seen
            # wrong on the double pendulum): the hand gets a pass of its own.
            self._hand_at(k + 1, q, v, X, Xdot)
        return xs, X, Xdot

    def _rollout_buffers(self, x0: np.ndarray, us: np.ndarray) -> tuple[np.ndarray, tuple]:
        """One work buffer for a rollout under ``us`` (N, nu), started at ``x0``, and its views.

        The layout is :func:`brachio.kernels.euler_layout`'s; :func:`brachio.kernels.euler_start`
        writes :math:`x_0`, the work state (θ, θ̇), :math:`Bu` and the first joint torque.
        Returns ``(work, views)`` with the views in the order of
        :data:`brachio.kernels.EULER_FIELDS`: xs, A, B, X, Xdot, J, dXdot_dq, tau_u, q, v, tau.
        """
        nq, nu = self.nq, self.nu
        us = np.asarray(us, dtype=float)
        N = us.shape[0]
        key = (N, nu)
        layout = self._euler_layouts.get(key)
        if layout is None:
            offsets = kernels.euler_layout(N, nq, nu).tolist()
            nx = 2 * nq
            shapes = ((N + 1, nx), (N, nx, nx), (N, nx, nu), (N, 2), (N, 2), (N, 2, nq), (N, 2, nq), (N, nq), (nq,), (nq,), (nq,))
            layout = self._euler_layouts[key] = tuple(zip(offsets[:-1], offsets[1:], shapes)), offsets[-1]
        fields, size = layout
        work = np.empty(size)
        views = tuple(work[a:b].reshape(shape) for a, b, shape in fields)
        kernels.euler_start(np.asarray(x0, dtype=float).reshape(-1), us, self.actuated, self._knot_consts, work)
        return work, views

    def euler_rollout_derivatives(self, x0: np.ndarray, us: np.ndarray, dt: float):
        r"""Euler rollout of eq. (19) with every Jacobian the NMPC's QP needs.

        One ``computeABADerivatives`` per step, whose kinematics at :math:`x_k` also
        serve the hand's velocity derivatives at knot k (the same numbers as
        ``computeForwardKinematicsDerivatives``, which only the last knot needs). The
        rest of a knot's work, integrating and assembling :math:`A_k`, :math:`B_k` and
        the hand's Jacobians from Pinocchio's outputs, is compiled
        (:mod:`brachio.kernels`). The hand's velocity derivatives are taken in LOCAL
        and rotated, as in :meth:`end_effector_derivatives`.

        Returns:
            ``(xs, A, B, X, Xdot, J, dXdot_dq)``: states (N+1, 2nv); step Jacobians
            :math:`A_k = I + T F_x`, :math:`B_k = T F_u` at knots 0..N−1, (N, 2nv, 2nv)
            and (N, 2nv, nu); and at knots 1..N the hand's position, velocity, Jacobian
            and :math:`\partial\dot X/\partial\theta`, (N, 2), (N, 2), (N, 2, nq), (N, 2, nq).
        """
        model, data = self.model, self.data
        N = us.shape[0]
        # Everything the rollout writes lives in one buffer, so that each knot is one
        # compiled call with few arguments (kernels.euler_knot).
        work, (xs, A, B, X, Xdot, J, dXdot_dq, _, q, v, tau) = self._rollout_buffers(x0, us)
        consts, actuated = self._knot_consts, self.actuated
        aba_derivatives = pin.computeABADerivatives
        velocity_derivatives, frame_placement = pin.getFrameVelocityDerivatives, pin.updateFramePlacement
        knot, fid, local = kernels.euler_knot, self._ee_id, pin.LOCAL
        ddq = data.ddq  # views of Pinocchio's buffers, refreshed by every call
        placement, dvel_dq, dvel_dv = self._no_hand  # at knot 0, unused
        for k in range(N):
            ddq_dq, ddq_dv, minv = aba_derivatives(model, data, q, v, tau)
            if k:  # the kinematics at x_k are in the data already (as in _hand_derivatives_at)
                dvel_dq, dvel_dv = velocity_derivatives(model, data, fid, local)
                placement = frame_placement(model, data, fid).homogeneous
            knot(k, N, dt, ddq_dq, ddq_dv, minv, ddq, placement, dvel_dq, dvel_dv, consts, actuated, work)
        self._hand_derivatives_at(N, q, v, X, Xdot, J, dXdot_dq)
        return xs, A, B, X, Xdot, J, dXdot_dq

    # Geometry -----------------------------------------------------------------------

    def visual_model(self) -> pin.GeometryModel:
        """The URDF's visual geometry on this model (for viewers).

        Raises:
            URDFError: A mesh of the URDF cannot be found in :attr:`package_dirs`, or its
                path leaves the allowed folders (:mod:`brachio.mesh_paths`).
        """
        return self._geometry(pin.GeometryType.VISUAL)

    def collision_model(self) -> pin.GeometryModel:
        """The URDF's collision geometry on this model (the links' capsules, :mod:`brachio.collision`).

        Raises:
            URDFError: A mesh of the URDF cannot be found, or its path leaves the allowed folders.
        """
        return self._geometry(pin.GeometryType.COLLISION)

    def _geometry(self, kind: pin.GeometryType) -> pin.GeometryModel:
        check_mesh_paths(self.urdf, self.package_dirs, None if self.urdf_path is None else Path(self.urdf_path).parent)
        try:
            return pin.buildGeomFromUrdfString(self.model, self.urdf, kind, package_dirs=self.package_dirs)
        except ValueError as error:  # Pinocchio's word for a mesh it cannot find
            raise URDFError(
                f"{error} (looked in package_dirs = {self.package_dirs}; pass "
                "Robot.from_urdf(..., package_dirs=[...]))"
            ) from None

    # Convenience --------------------------------------------------------------------

    def neutral_state(self) -> np.ndarray:
        """The zero state ``x = (θ, θ̇) = 0``, shape (2nv,)."""
        return np.zeros(self.nq + self.nv)

    def copy(self) -> "Robot":
        """A robot on the same model with its own Pinocchio data (for another thread)."""
        other = object.__new__(Robot)
        other.__dict__.update(self.__dict__)
        other.model = self.model.copy()
        other.data = other.model.createData()
        return other

    def __repr__(self) -> str:
        name = self.model.name or "robot"
        return (
            f"Robot({name!r}, nq={self.nq}, nu={self.nu}, actuated={self.actuated.tolist()}, "
            f"end_effector={self.end_effector_frame!r})"
        )


def _read_urdf(source: str | PathLike) -> tuple[str, Path | None]:
    """Return the URDF text of a path or of a string, and the path if there is one."""
    if isinstance(source, PathLike) or (
        isinstance(source, str) and "<" not in source and len(source) < 4096
    ):
        path = Path(source)
        if not path.is_file():
            raise URDFError(f"URDF file not found: {os.fspath(path)!r}")
        return path.read_text(encoding="utf-8"), path
    if not isinstance(source, str):
        raise URDFError(f"expected a URDF path or string, got {type(source).__name__}")
    return source, None


def _frame_id(model: pin.Model, name: str) -> int:
    """Return the index of frame ``name`` or raise FrameNotFound listing the frames."""
    if not model.existFrame(name):
        raise FrameNotFound(name, [frame.name for frame in model.frames])
    return model.getFrameId(name)


def _revolute_axis(joint: pin.JointModel, kind: str) -> np.ndarray:
    """Unit axis of a revolute joint in its own frame."""
    if kind == "JointModelRevoluteUnaligned":
        return np.asarray(joint.extract().axis, dtype=float)
    return np.eye(3)["XYZ".index(kind[-1])]


def _plane_basis(normal: np.ndarray) -> np.ndarray:
    r"""Basis (e1, e2) of the plane of motion, so that :math:`e_1 \times e_2 = n`.

    e2 is "up": world z with its component along the axis removed, so that a hanging
    robot hangs along −e2 and the line is y = 0. For the brachiator's axis (0, −1, 0)
    this gives e1 = world x, e2 = world z.
    """
    up = np.array([0.0, 0.0, 1.0])
    e2 = up - normal * (normal @ up)
    if np.linalg.norm(e2) < 1e-9:  # the axis is vertical: the plane is horizontal
        e2 = np.array([0.0, 1.0, 0.0]) - normal * normal[1]
    e2 /= np.linalg.norm(e2)
    e1 = np.cross(e2, normal)
    return np.vstack([e1, e2])
