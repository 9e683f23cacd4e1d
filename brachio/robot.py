r"""A planar robot of revolute joints on Pinocchio: dynamics, steps, and the kinematics of any frame.

:class:`Robot` is a Pinocchio ``Model`` and its ``Data`` with what the paper adds to a
rigid-body tree: the actuated joints, the joints' friction and limits, the hands' frames
(the equations of motion are :mod:`brachio.dynamics`').

Every public method speaks the paper's planar coordinates: a point's (x, y) are its
coordinates along the plane's basis (e1, e2), which for the brachiator of
``docs/design.md`` are the world x and z axes, so that y = 0 is the line.

A robot is built from a Pinocchio model (:class:`brachio.urdf_loading.RobotModel`),
whichever way it came: :meth:`Robot.from_params` (the brachiator) and
:meth:`Robot.from_urdf` (any planar revolute URDF) both load one and go through
``Robot.__init__``. A :class:`brachio.placement.Base` says where the root hangs, so that
every frame's position is in world coordinates. The batched rollouts are in
:mod:`brachio.rollout`, the geometry in :mod:`brachio.geometry`.

Pinocchio's pitfalls (``docs/design.md``) handled here: frame velocities are asked for in
``LOCAL_WORLD_ALIGNED``; ``getFrameVelocityDerivatives`` in ``LOCAL_WORLD_ALIGNED``
misses the frame's rotation, so the derivatives are taken in ``LOCAL`` and rotated.
"""

from __future__ import annotations

from dataclasses import replace
from os import PathLike
from typing import Any

import numpy as np
import pinocchio as pin

from . import rollout
from .dynamics import Dynamics
from .exceptions import FrameNotFound, ParamsError
from .geometry import geometry_model
from .params import RobotParams
from .placement import Base, place_base
from .reroot import swapped_params
from .urdf_loading import RobotModel, frame_id, load_params, load_urdf, plane_of_motion

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class Robot(Dynamics):
    r"""A planar robot of revolute joints, some of them passive, on Pinocchio, hanging from a base.

    Build the brachiator of the paper with :meth:`from_params` (``Robot(params)`` and
    ``Robot()`` for Table 1 are the same), or any planar revolute robot with
    :meth:`from_urdf`; both go through ``__init__`` with a loaded
    :class:`~brachio.urdf_loading.RobotModel`. :meth:`with_base` moves it on the line.

    Attributes:
        model: Pinocchio model, its root joint at the base; ``damping`` holds :math:`b` in [N·m·s/rad].
        data: Pinocchio data, scratch space for every call.
        base: Where the root hangs (:class:`~brachio.placement.Base`), the origin by default.
        urdf: URDF text the model was built from.
        package_dirs: Folders searched for the URDF's ``package://`` meshes.
        params: The :class:`RobotParams` of a brachiator (those of the holding hand's
            model), or None for a loaded URDF.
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

    def __init__(self, source: RobotParams | RobotModel | None = None, *, base: Base | None = None) -> None:
        """Build the robot of ``source`` (the brachiator of Table 1 when omitted), hanging from ``base``.

        Args:
            source: The brachiator's parameters (the model goes through the URDF of
                :func:`brachio.urdf.build`), or a loaded model (:func:`brachio.urdf_loading.load_urdf`).
            base: Where the root hangs; the origin when omitted. ``base.hand`` = 1 roots
                the brachiator at its other hand (:func:`brachio.reroot.swapped_params`).

        Raises:
            ParamsError: ``source`` is neither, or ``base.hand`` = 1 for a loaded URDF.
            URDFError: The model is not planar and revolute (:func:`brachio.urdf_loading.plane_of_motion`).
        """
        base = Base() if base is None else base
        source = RobotParams.paper() if source is None else source
        if isinstance(source, RobotParams):
            loaded = load_params(swapped_params(source) if base.hand else source)
        elif isinstance(source, RobotModel):
            if base.hand:
                raise ParamsError("base.hand", repr(base.hand), "must be 0 for a robot loaded from a URDF (one root)")
            loaded = source
        else:
            raise ParamsError("source", type(source).__name__, "must be RobotParams or a loaded RobotModel")
        self._source, self.base = source, base
        self.plane = plane_of_motion(loaded.model)
        self.model = model = place_base(loaded.model, self.plane, base)
        self.data = model.createData()
        self.urdf, self.urdf_path, self.package_dirs = loaded.urdf, loaded.urdf_path, list(loaded.package_dirs)
        self.urdf_options, self.params = dict(loaded.urdf_options), loaded.params
        self.nq, self.nv = model.nq, model.nv
        self.actuated = np.array([i for i in range(self.nv) if i not in loaded.passive], dtype=int)
        self.nu = len(self.actuated)
        self.B = np.zeros((self.nv, self.nu))
        self.B[self.actuated, np.arange(self.nu)] = 1.0
        self.damping = np.array(model.damping, dtype=float)
        self.q_lower, self.q_upper = loaded.q_lower.copy(), loaded.q_upper.copy()
        self.v_max, self.tau_max = loaded.v_max.copy(), loaded.tau_max.copy()
        self.end_effector_frame, self.support_frame = loaded.end_effector, loaded.support
        self._ee_id = frame_id(model, loaded.end_effector)
        self._hand = (self._ee_id,)  # the frames of the hand's rollouts
        self._support_id = None if loaded.support is None else frame_id(model, loaded.support)
        # For brachio.rollout's kernels: the damping and the plane's basis, placeholders for
        # a frame's inputs at knot 0, and a zero acceleration.
        self._knot_consts = np.concatenate([self.damping, self.plane.reshape(-1)])
        self._no_frame = (np.zeros((4, 4)), np.zeros((6, self.nv)), np.zeros((6, self.nv)))
        self._zero_v = np.zeros(self.nv)

    @classmethod
    def from_params(cls, params: RobotParams | None = None, *, base: Base | None = None) -> "Robot":
        """The brachiator with ``params`` (Table 1 when omitted), hanging from ``base``."""
        return cls(RobotParams.paper() if params is None else params, base=base)

    @classmethod
    def from_toml(cls, path: str | PathLike, *, base: Base | None = None) -> "Robot":
        """The brachiator with the parameters of a TOML file (``RobotParams.from_toml``)."""
        return cls(RobotParams.from_toml(path), base=base)

    @classmethod
    def from_urdf(cls, source: str | PathLike, *, base: Base | None = None, **options: Any) -> "Robot":
        r"""Load a planar robot of revolute joints from a URDF file or string, hanging from ``base``.

        ``options`` are those of :func:`brachio.urdf_loading.load_urdf`: ``end_effector``
        (required: the frame of the end effector), ``end_effector_offset``, ``support``,
        ``passive`` (default: the first joint), ``gravity`` and ``package_dirs``. Limits
        are read from the URDF (a zero range or zero effort means "no limit", ±inf).

        Raises:
            URDFError: The URDF cannot be parsed, its physics is invalid, a joint is not
                revolute, the joint axes are not parallel, or ``passive`` names a joint
                that does not exist.
            FrameNotFound: ``end_effector`` or ``support`` is not a frame of the model.
        """
        return cls(load_urdf(source, **options), base=base)

    def with_base(self, base: Base) -> "Robot":
        """The same robot hanging from ``base`` (its own model and data; the dynamics are unchanged)."""
        source = self._source
        if isinstance(source, RobotModel):
            source = replace(source, model=source.model.copy())
        return type(self)(source, base=base)

    # Kinematics of any frame, planar (x, y) ------------------------------------------

    def frame_id(self, frame: str | int) -> int:
        """The model's id of ``frame``, a name or an id (FrameNotFound lists the frames)."""
        if isinstance(frame, (int, np.integer)) and not isinstance(frame, bool):
            if not 0 <= frame < self.model.nframes:
                raise FrameNotFound(str(frame), [f.name for f in self.model.frames])
            return int(frame)
        return frame_id(self.model, frame)

    def center_of_mass(self, q: np.ndarray) -> np.ndarray:
        """Planar position (x, y) [m] of the whole robot's centre of mass."""
        return self.plane @ pin.centerOfMass(self.model, self.data, q)

    def frame_position(self, q: np.ndarray, frame: str | int) -> np.ndarray:
        """Planar position (x, y) [m] of ``frame`` (a name or an id), in world coordinates."""
        fid = self.frame_id(frame)
        pin.forwardKinematics(self.model, self.data, q)
        placement = pin.updateFramePlacement(self.model, self.data, fid)
        return self.plane @ placement.translation

    def frame_velocity(self, q: np.ndarray, v: np.ndarray, frame: str | int) -> np.ndarray:
        r"""Planar velocity :math:`\dot X = J(\theta)\dot\theta` [m/s] of ``frame``."""
        fid = self.frame_id(frame)
        pin.forwardKinematics(self.model, self.data, q, v)
        velocity = pin.getFrameVelocity(self.model, self.data, fid, _LWA)
        return self.plane @ velocity.linear

    def frame_jacobian(self, q: np.ndarray, frame: str | int) -> np.ndarray:
        r"""Planar Jacobian :math:`J = \partial X / \partial\theta` [m/rad] of ``frame``, shape (2, nq)."""
        jacobian = pin.computeFrameJacobian(self.model, self.data, q, self.frame_id(frame), _LWA)
        return self.plane @ jacobian[:3]

    def frame_derivatives(
        self, q: np.ndarray, v: np.ndarray, frame: str | int
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        r"""A frame's position, velocity and their derivatives, in one pass.

        Returns:
            ``(X, Xdot, J, dXdot_dq)``: planar position [m], velocity [m/s], the
            Jacobian :math:`J = \partial X/\partial\theta = \partial\dot X/\partial\dot\theta`
            (2, nq), and :math:`\partial\dot X/\partial\theta` (2, nq) [m/(rad·s)].
        """
        model, data, fid = self.model, self.data, self.frame_id(frame)
        pin.computeForwardKinematicsDerivatives(model, data, q, v, np.zeros(self.nv))
        placement = pin.updateFramePlacement(model, data, fid)
        # In LOCAL_WORLD_ALIGNED, Pinocchio's velocity derivatives omit the turning of
        # the frame (checked against finite differences): take the LOCAL ones and
        # rotate them, d(R v)/dq = R dv/dq − [R v]× J_ω, with J_ω = R J_local,ω.
        dv_dq, dv_dv = pin.getFrameVelocityDerivatives(model, data, fid, pin.LOCAL)
        rotation = placement.rotation
        velocity = rotation @ pin.getFrameVelocity(model, data, fid, pin.LOCAL).linear
        angular_jacobian = rotation @ dv_dv[3:]
        dvel_dq = rotation @ dv_dq[:3] - np.cross(velocity, angular_jacobian, axisa=0, axisb=0, axisc=0)
        plane = self.plane
        return plane @ placement.translation, plane @ velocity, plane @ (rotation @ dv_dv[:3]), plane @ dvel_dq

    def end_effector(self, q: np.ndarray) -> np.ndarray:
        """Planar position (x, y) [m] of the end effector (the swing hand)."""
        return self.frame_position(q, self._ee_id)

    def support_hand(self, q: np.ndarray) -> np.ndarray:
        """Planar position (x, y) [m] of the support hand (the grip)."""
        if self._support_id is None:
            raise FrameNotFound("<support hand>", [f.name for f in self.model.frames])
        return self.frame_position(q, self._support_id)

    def end_effector_velocity(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        r"""Planar velocity :math:`\dot X = J(\theta)\dot\theta` [m/s] of the end effector."""
        return self.frame_velocity(q, v, self._ee_id)

    def end_effector_jacobian(self, q: np.ndarray) -> np.ndarray:
        r"""Planar Jacobian :math:`J = \partial X / \partial\theta` [m/rad], shape (2, nq)."""
        return self.frame_jacobian(q, self._ee_id)

    def end_effector_derivatives(
        self, q: np.ndarray, v: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """End effector position, velocity and their derivatives, in one pass (:meth:`frame_derivatives`)."""
        return self.frame_derivatives(q, v, self._ee_id)

    def end_effector_state(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Planar position (x, y) [m] and velocity [m/s] of the end effector, one FK pass."""
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, q, v)
        placement = pin.updateFramePlacement(model, data, self._ee_id)
        velocity = pin.getFrameVelocity(model, data, self._ee_id, _LWA)
        return self.plane @ placement.translation, self.plane @ velocity.linear

    # Rollouts of the hand (brachio.rollout for any frames) -------------------------

    def euler_rollout(self, x0: np.ndarray, us: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r"""Euler rollout of eq. (19) under ``us`` (N, nu) and the hand's path (:func:`brachio.rollout.euler`).

        Same numbers as repeated :meth:`euler_step` and :meth:`end_effector_state`.

        Returns:
            ``(xs, X, Xdot)``: states :math:`x_0..x_N` (N+1, 2nv), hand positions and
            velocities at knots 1..N [m], [m/s], (N, 2) each.
        """
        return rollout.euler(self, x0, us, dt, self._hand)

    def rk4_rollout(self, x0: np.ndarray, us: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """RK4 rollout under ``us`` and the hand's path: ``(xs, X, Xdot)`` as :meth:`euler_rollout`."""
        return rollout.rk4(self, x0, us, dt, self._hand)

    def euler_rollout_derivatives(self, x0: np.ndarray, us: np.ndarray, dt: float, nodes: np.ndarray | None = None) -> tuple[np.ndarray, ...]:
        r"""Euler rollout of eq. (19) with every Jacobian the NMPC's QP needs (:func:`brachio.rollout.euler_derivatives`).

        Returns:
            ``(xs, A, B, X, Xdot, J, dXdot_dq)``: states (N+1, 2nv); step Jacobians
            :math:`A_k = I + T F_x`, :math:`B_k = T F_u` at knots 0..N−1, (N, 2nv, 2nv)
            and (N, 2nv, nu); and at knots 1..N the hand's position, velocity, Jacobian
            and :math:`\partial\dot X/\partial\theta`, (N, 2), (N, 2), (N, 2, nq), (N, 2, nq).
            With ``nodes`` (N+1, 2nv), each step starts from its node (multiple
            shooting): everything is at the nodes, and ``xs[k+1]`` is step k's end.
        """
        return rollout.euler_derivatives(self, x0, us, dt, self._hand, True, nodes)

    def rk4_rollout_derivatives(self, x0: np.ndarray, us: np.ndarray, dt: float, nodes: np.ndarray | None = None) -> tuple[np.ndarray, ...]:
        """RK4 rollout with its step and hand Jacobians: ``(xs, A, B, X, Xdot, J, dXdot_dq)`` as :meth:`euler_rollout_derivatives` (``nodes`` too)."""
        return rollout.rk4_derivatives(self, x0, us, dt, self._hand, True, nodes)

    # Geometry (brachio.geometry) -----------------------------------------------------

    def visual_model(self) -> pin.GeometryModel:
        """The URDF's visual geometry on this model (for viewers); URDFError for a mesh not found or outside the allowed folders."""
        return geometry_model(self, pin.GeometryType.VISUAL)

    def collision_model(self) -> pin.GeometryModel:
        """The URDF's collision geometry on this model (the links' capsules, :mod:`brachio.collision`)."""
        return geometry_model(self, pin.GeometryType.COLLISION)

    # Convenience --------------------------------------------------------------------

    def neutral_state(self) -> np.ndarray:
        """The zero state ``x = (θ, θ̇) = 0``, shape (2nv,)."""
        return np.zeros(self.nq + self.nv)

    def copy(self) -> "Robot":
        """A robot on the same model with its own Pinocchio data (for another thread)."""
        other = object.__new__(type(self))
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
