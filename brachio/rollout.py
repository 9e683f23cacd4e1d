r"""Batched rollouts of the prediction model (eq. 19), with the kinematics of any frames.

A rollout integrates :math:`x_{k+1} = \phi(x_k, u_k)` from :math:`x_0` under the N
controls ``us`` (explicit Euler, :math:`\phi = x + T\dot x`, or classical RK4), and
reports at knots 1..N the planar position :math:`X`, velocity :math:`\dot X` of each
asked-for frame (the hand by default); with derivatives, also the step Jacobians
:math:`A_k = \partial x_{k+1}/\partial x_k`, :math:`B_k = \partial x_{k+1}/\partial u_k`
(k = 0..N−1) and per frame :math:`J = \partial X/\partial\theta
= \partial\dot X/\partial\dot\theta` and :math:`\partial\dot X/\partial\theta`.

Everything a rollout writes lives in one work buffer (:data:`brachio.kernels.FIELDS`,
:func:`brachio.kernels.layout`), so that a knot is one Pinocchio call and one compiled
call (:mod:`brachio.kernels`). A single step and its derivatives are the N = 1 rollout
with no frame (:meth:`brachio.robot.Robot.euler_step_derivatives`).

The frames' velocity derivatives are taken in ``LOCAL`` and rotated
(``docs/design.md``, Pinocchio's pitfalls). ``computeABADerivatives`` at :math:`x_k`
leaves the kinematics and their derivatives in Pinocchio's data, which serve the frames
at knot k; the last knot gets a pass of its own. ABA's own kinematics are not all of
the forward kinematics (its ``oMi``, seen wrong on the double pendulum): the rollouts
without derivatives give the frames a forward-kinematics pass of their own.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING, Sequence

import numpy as np
import pinocchio as pin

from . import kernels
from .exceptions import ParamsError

if TYPE_CHECKING:  # pragma: no cover
    from .robot import Robot

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_INTEGRATORS = ("euler", "rk4")


@dataclass
class Rollout:
    """A rollout's states, step Jacobians and frame kinematics (the Jacobians None without derivatives).

    Attributes:
        xs: States :math:`x_0..x_N` [rad, rad/s], (N+1, 2nv).
        X, Xdot: Planar positions [m] and velocities [m/s] of the frames at knots 1..N, (N, F, 2).
        A, B: Step Jacobians at knots 0..N−1, (N, 2nv, 2nv) and (N, 2nv, nu).
        J, dXdot_dq: Per frame at knots 1..N, :math:`\\partial X/\\partial\\theta` [m/rad] and
            :math:`\\partial\\dot X/\\partial\\theta` [m/(rad·s)], (N, F, 2, nq).
        frames: The frames' ids in the Pinocchio model, in the order of the F axis.
    """

    xs: np.ndarray
    X: np.ndarray
    Xdot: np.ndarray
    frames: tuple[int, ...]
    A: np.ndarray | None = None
    B: np.ndarray | None = None
    J: np.ndarray | None = None
    dXdot_dq: np.ndarray | None = None


def rollout(
    robot: "Robot",
    x0: np.ndarray,
    us: np.ndarray,
    dt: float,
    *,
    integrator: str = "euler",
    derivatives: bool = False,
    frames: Sequence[str | int] | None = None,
) -> Rollout:
    """Integrate from ``x0`` (2nv,) under ``us`` (N, nu) with step ``dt`` [s]; ``frames`` (names or ids) default to the hand."""
    if integrator not in _INTEGRATORS:
        raise ParamsError("integrator", repr(integrator), f"must be one of {_INTEGRATORS}")
    ids = frame_ids(robot, frames)
    if derivatives:
        run = euler_derivatives if integrator == "euler" else rk4_derivatives
        xs, A, B, X, Xdot, J, D = run(robot, x0, us, dt, ids)
        return Rollout(xs=xs, X=X, Xdot=Xdot, frames=ids, A=A, B=B, J=J, dXdot_dq=D)
    run = euler if integrator == "euler" else rk4
    xs, X, Xdot = run(robot, x0, us, dt, ids)
    N, F = xs.shape[0] - 1, len(ids)
    return Rollout(xs=xs, X=X.reshape(N, F, 2), Xdot=Xdot.reshape(N, F, 2), frames=ids)


def frame_ids(robot: "Robot", frames: Sequence[str | int] | None) -> tuple[int, ...]:
    """The model's ids of ``frames`` (names or ids), the end effector's when None."""
    if frames is None:
        return (robot.frame_id(robot.end_effector_frame),)
    return tuple(robot.frame_id(frame) for frame in frames)


@lru_cache(maxsize=64)
def _fields(N: int, nq: int, nu: int, F: int, single: bool) -> tuple[np.dtype, int]:
    """The fields of :data:`brachio.kernels.FIELDS` as one structured dtype over the work buffer, and the buffer's size.

    Each field is a float sub-array at its offset of :func:`brachio.kernels.layout`, so
    that a view of the whole buffer as one record gives every field's array by name
    (0.1 µs each; an ``np.ndarray`` over the buffer at an offset costs 0.5 µs, and a
    rollout makes 4–11 of them). With ``single`` (one frame), the frames' fields have no
    frame axis.
    """
    offsets = kernels.layout(N, nq, nu, F)
    nx = 2 * nq
    frame = (N, 2) if single else (N, F, 2)
    shapes = ((N + 1, nx), (N, nx, nx), (N, nx, nu), (N, nq), (nq,), (nq,), (nq,),
              frame, frame, (*frame, nq), (*frame, nq))  # fmt: skip
    record = np.dtype(
        {"names": kernels.FIELDS, "formats": [(float, shape) for shape in shapes], "offsets": [8 * a for a in offsets[:-1]], "itemsize": 8 * offsets[-1]}
    )
    return record, offsets[-1]


def buffers(robot: "Robot", x0: np.ndarray, us: np.ndarray, F: int, single: bool = False, fields: int = 11) -> tuple[np.ndarray, tuple]:
    """A work buffer for a rollout under ``us`` (N, nu) with F frames, started at ``x0``, and its views.

    :func:`brachio.kernels.euler_start` writes :math:`x_0`, the work state (θ, θ̇),
    :math:`Bu` and the first joint torque. The views are in the order of
    :data:`brachio.kernels.FIELDS`, the first ``fields`` of them (a rollout without
    derivatives needs 7); with ``single`` (F = 1) the frames' views have no frame axis.
    """
    us = np.asarray(us, dtype=float)
    record, size = _fields(us.shape[0], robot.nq, robot.nu, F, single)
    work = np.empty(size)
    whole = np.ndarray((), record, work)
    views = tuple([whole[name] for name in _NAMES[fields]])
    kernels.euler_start(np.asarray(x0, dtype=float).reshape(-1), us, robot.actuated, robot._knot_consts, work)
    return work, views


_NAMES = [kernels.FIELDS[:count] for count in range(len(kernels.FIELDS) + 1)]


def euler(robot: "Robot", x0: np.ndarray, us: np.ndarray, dt: float, frames: tuple[int, ...]):
    """Euler rollout and the frames' paths: ``(xs, X, Xdot)``; per step one ABA and one FK pass.

    X and Xdot have a row per knot 1..N and frame, knot-major: (N·F, 2), (N, 2) for one frame.
    """
    model, data = robot.model, robot.data
    N, nu, F = us.shape[0], robot.nu, len(frames)
    work, views = buffers(robot, x0, us, 0, fields=7)
    xs, q, v, tau = views[0], views[4], views[5], views[6]
    X, Xdot = np.empty((N * F, 2)), np.empty((N * F, 2))
    aba, advance, consts, plane = pin.aba, kernels.euler_advance, robot._knot_consts, robot.plane
    kinematics, placement_of, velocity_of = pin.forwardKinematics, pin.updateFramePlacement, pin.getFrameVelocity
    write, numbered = kernels.frame_position_velocity, tuple(enumerate(frames))
    for k in range(N):  # the line search's rollout: _frames_at inlined, its lookups hoisted
        advance(k, N, nu, dt, aba(model, data, q, v, tau), consts, work)
        if F:
            kinematics(model, data, q, v)
            for f, fid in numbered:
                write(k * F + f, placement_of(model, data, fid).homogeneous, velocity_of(model, data, fid, _LWA).linear, plane, X, Xdot)
    return xs, X, Xdot


def rk4(robot: "Robot", x0: np.ndarray, us: np.ndarray, dt: float, frames: tuple[int, ...]):
    """RK4 rollout and the frames' paths: ``(xs, X, Xdot)`` as :func:`euler` (rows knot-major)."""
    nq, N, F = robot.nq, us.shape[0], len(frames)
    views = buffers(robot, x0, us, 0, fields=4)[1]
    xs, tau_u = views[0], views[3]
    X, Xdot = np.empty((N * F, 2)), np.empty((N * F, 2))
    for k in range(N):
        x = xs[k + 1]
        rk4_step_into(robot, xs[k], tau_u[k], dt, x)
        _frames_at(robot, k, x[:nq], x[nq:], frames, X, Xdot)
    return xs, X, Xdot


def _frames_at(robot: "Robot", i: int, q: np.ndarray, v: np.ndarray, frames: tuple[int, ...], X, Xdot) -> None:
    """The frames' planar positions and velocities at the state (q, v) into the rows of knot i (one FK pass)."""
    if not frames:
        return
    model, data = robot.model, robot.data
    pin.forwardKinematics(model, data, q, v)
    for f, fid in enumerate(frames):
        placement = pin.updateFramePlacement(model, data, fid).homogeneous
        velocity = pin.getFrameVelocity(model, data, fid, _LWA).linear
        kernels.frame_position_velocity(i * len(frames) + f, placement, velocity, robot.plane, X, Xdot)


def euler_derivatives(
    robot: "Robot", x0: np.ndarray, us: np.ndarray, dt: float, frames: tuple[int, ...], single: bool = False, nodes: np.ndarray | None = None
):
    r"""Euler rollout with every Jacobian: ``(xs, A, B, X, Xdot, J, dXdot_dq)``, one ABA-derivatives call a step.

    The kinematics at :math:`x_k` that ``computeABADerivatives`` leaves in the data
    serve the frames at knot k (the same numbers as ``computeForwardKinematicsDerivatives``,
    which only the last knot needs). The first frame is written by the knot's kernel
    (:func:`brachio.kernels.euler_knot`), any other by :func:`brachio.kernels.frame_knot`.
    With ``single`` (one frame) X, Xdot, J, dXdot_dq come without their frame axis.

    With ``nodes`` (N+1, 2nv), multiple shooting: step k starts from ``nodes[k]``
    (:func:`brachio.kernels.euler_restart`) instead of the state the last step reached,
    the frames and Jacobians are those at the nodes, and ``xs[k+1]`` is the step's end
    :math:`\phi(\bar x_k, u_k)` (``xs[0]`` is ``x0``, which should be ``nodes[0]``).
    """
    model, data = robot.model, robot.data
    N, F = us.shape[0], len(frames)
    work, (xs, A, B, _, q, v, tau, X, Xdot, J, D) = buffers(robot, x0, us, F, single)
    consts, actuated = robot._knot_consts, robot.actuated
    aba_derivatives = pin.computeABADerivatives
    velocity_derivatives, frame_placement = pin.getFrameVelocityDerivatives, pin.updateFramePlacement
    knot, local, restart = kernels.euler_knot, pin.LOCAL, kernels.euler_restart
    ddq = data.ddq  # a view of Pinocchio's buffer, refreshed by every call
    placement, dvel_dq, dvel_dv = robot._no_frame  # at knot 0, and without frames: unused
    first = frames[0] if F else 0
    nu = us.shape[1]
    for k in range(N):
        if nodes is not None and k:
            restart(k, N, nu, nodes[k], consts, work)
        ddq_dq, ddq_dv, minv = aba_derivatives(model, data, q, v, tau)
        if k and F:
            if F > 1:
                _frame_derivatives(robot, k - 1, N, frames, 1, v, work)
            dvel_dq, dvel_dv = velocity_derivatives(model, data, first, local)
            placement = frame_placement(model, data, first).homogeneous
        knot(k, N, F, dt, ddq_dq, ddq_dv, minv, ddq, placement, dvel_dq, dvel_dv, consts, actuated, work)
    if F:
        if nodes is not None:
            restart(N, N, nu, nodes[N], consts, work)
        pin.computeForwardKinematicsDerivatives(model, data, q, v, robot._zero_v)
        _frame_derivatives(robot, N - 1, N, frames, 1, v, work)
        dvel_dq, dvel_dv = velocity_derivatives(model, data, first, local)
        placement = frame_placement(model, data, first).homogeneous
        knot(N, N, F, dt, ddq_dq, ddq_dv, minv, ddq, placement, dvel_dq, dvel_dv, consts, actuated, work)
    return xs, A, B, X, Xdot, J, D


def _frame_derivatives(robot: "Robot", i: int, N: int, frames: tuple[int, ...], start: int, v, work) -> None:
    """Frames ``start``..F−1 at knot row i of an N-knot work buffer, from the kinematics derivatives in Pinocchio's data."""
    model, data, F = robot.model, robot.data, len(frames)
    for f in range(start, F):
        dvel_dq, dvel_dv = pin.getFrameVelocityDerivatives(model, data, frames[f], pin.LOCAL)
        placement = pin.updateFramePlacement(model, data, frames[f]).homogeneous
        kernels.frame_knot(i, f, N, F, robot.nu, placement, dvel_dq, dvel_dv, v, robot._knot_consts, work)


def rk4_derivatives(
    robot: "Robot", x0: np.ndarray, us: np.ndarray, dt: float, frames: tuple[int, ...], single: bool = False, nodes: np.ndarray | None = None
):
    """RK4 rollout with its step and frame Jacobians: ``(xs, A, B, X, Xdot, J, dXdot_dq)`` as :func:`euler_derivatives`
    (``nodes`` as there)."""
    model, data, nq = robot.model, robot.data, robot.nq
    N, F = us.shape[0], len(frames)
    work, (xs, A, B, tau_u, _, _, _, X, Xdot, J, D) = buffers(robot, x0, us, F, single)
    for k in range(N):
        x = xs[k + 1]
        rk4_step_into(robot, xs[k] if nodes is None else nodes[k], tau_u[k], dt, x, A[k], B[k])
        if F:
            q, v = (x[:nq], x[nq:]) if nodes is None else (nodes[k + 1, :nq], nodes[k + 1, nq:])
            pin.computeForwardKinematicsDerivatives(model, data, q, v, robot._zero_v)
            _frame_derivatives(robot, k, N, frames, 0, v, work)
    return xs, A, B, X, Xdot, J, D


def rk4_step_into(robot: "Robot", x: np.ndarray, tau_u: np.ndarray, dt: float, out: np.ndarray, A=None, B=None) -> None:
    r"""An RK4 step from ``x`` under the joint torque ``tau_u`` (Bu plus any external torque) into ``out``; with ``A``, ``B``, its Jacobians too.

    Four ABA calls (or ABA-derivatives calls); the stages' arithmetic is compiled
    (:func:`brachio.kernels.rk4_stage`, :func:`brachio.kernels.rk4_stage_derivatives`).
    """
    model, data, nq = robot.model, robot.data, robot.nq
    damping = robot.damping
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
    dy_dx, dy_du = np.eye(nx), np.zeros((nx, robot.nu))
    A_sum, B_sum = np.zeros((nx, nx)), np.zeros((nx, robot.nu))
    aba_derivatives, stage_derivatives = pin.computeABADerivatives, kernels.rk4_stage_derivatives
    ddq, actuated = data.ddq, robot.actuated
    for s in range(4):
        ddq_dq, ddq_dv, minv = aba_derivatives(model, data, q, v, tau)
        stage_derivatives(
            s, dt, ddq, ddq_dq, ddq_dv, minv, damping, actuated, tau_u, x, y, dy_dx, dy_du, k_sum, A_sum,
            B_sum, tau, out, A, B,
        )  # fmt: skip


__all__ = [
    "Rollout", "buffers", "euler", "euler_derivatives", "frame_ids", "rk4", "rk4_derivatives", "rk4_step_into", "rollout",
]  # fmt: skip
