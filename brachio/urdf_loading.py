r"""Loading a planar revolute robot into Pinocchio, and the checks that it is one.

Both ways of making a :class:`brachio.robot.Robot` end here, in a :class:`RobotModel`:
the brachiator of the paper from its :class:`~brachio.params.RobotParams` (through the
URDF of :func:`brachio.urdf.build`, so that what Pinocchio simulates is exactly what the
URDF file says, :func:`load_params`), and any URDF file or string (:func:`load_urdf`).
The robot is then built from the model alone, whichever way it came.

The checks (:func:`plane_of_motion`): every joint is revolute (one coordinate, nq = nv),
and every joint axis is parallel to the first, the normal n of the plane of motion; the
plane's basis (e1, e2) has e2 "up" (``docs/design.md``, geometry).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import pinocchio as pin

from . import urdf as urdf_module
from .exceptions import FrameNotFound, URDFError
from .mesh_paths import default_package_dirs
from .params import RobotParams
from .urdf_physics import check_urdf_physics

_REVOLUTE = {
    "JointModelRX",
    "JointModelRY",
    "JointModelRZ",
    "JointModelRevoluteUnaligned",
}


@dataclass
class RobotModel:
    """A Pinocchio model of a planar revolute robot and what a :class:`Robot` needs beside it.

    Attributes:
        model: The Pinocchio model, rooted at the world origin; ``damping`` holds the
            joints' viscous friction [N·m·s/rad].
        urdf: The URDF text it was built from.
        end_effector: Name of the end effector's frame (the swing hand).
        support: Name of the support hand's frame, or None.
        passive: Indices in ``v`` of the unactuated joints.
        q_lower, q_upper: Joint angle bounds [rad], (nq,); ±inf where none.
        v_max: Joint speed bounds [rad/s], (nv,); inf where none.
        tau_max: Torque bounds of the actuated joints [N·m], (nu,); inf where none.
        params: The brachiator's parameters, or None for a loaded URDF.
        urdf_path: The URDF file, or None for a string.
        urdf_options: How to load the URDF again (``brachio.robot_record``); empty for a brachiator.
        package_dirs: Folders searched for ``package://`` meshes.
    """

    model: pin.Model
    urdf: str
    end_effector: str
    support: str | None
    passive: tuple[int, ...]
    q_lower: np.ndarray
    q_upper: np.ndarray
    v_max: np.ndarray
    tau_max: np.ndarray
    params: RobotParams | None = None
    urdf_path: Path | None = None
    urdf_options: dict[str, Any] = field(default_factory=dict)
    package_dirs: list[str] = field(default_factory=list)


def load_params(params: RobotParams) -> RobotModel:
    """The brachiator of ``params``: its URDF (:func:`brachio.urdf.build`) in Pinocchio, with Table 1's limits."""
    text = urdf_module.build(params)
    model = pin.buildModelFromXML(text)
    model.gravity.linear = np.array([0.0, 0.0, -params.gravity])
    names = [model.names[i] for i in range(1, model.njoints)]
    if names != list(urdf_module.JOINT_NAMES):  # pragma: no cover - a URDF bug
        raise URDFError(f"joint order {names} is not {list(urdf_module.JOINT_NAMES)}")
    nq, limits = model.nq, params.limits
    return RobotModel(
        model=model,
        urdf=text,
        end_effector=urdf_module.SWING_HAND,
        support=urdf_module.SUPPORT_HAND,
        passive=(0,),
        q_lower=np.full(nq, -limits.q_max),
        q_upper=np.full(nq, limits.q_max),
        v_max=np.full(nq, limits.v_max),
        tau_max=np.full(nq - 1, limits.tau_max),
        params=params,
    )


def load_urdf(
    source: str | PathLike,
    *,
    end_effector: str,
    end_effector_offset: Sequence[float] | None = None,
    support: str | None = None,
    passive: Sequence[int] = (0,),
    gravity: float | None = None,
    package_dirs: Sequence[str | PathLike] | None = None,
) -> RobotModel:
    """A URDF file or string in Pinocchio, checked: the model of :meth:`brachio.robot.Robot.from_urdf`.

    Args:
        source: Path to a URDF file, or the URDF text itself.
        end_effector: Name of the frame (link or joint) of the end effector.
        end_effector_offset: Position [m] of the end effector point in that frame; when
            given, a frame ``f"{end_effector}_tip"`` is added there.
        support: Name of the support hand's frame, if the URDF has one.
        passive: Indices in ``v`` of the unactuated joints (default: the first).
        gravity: Gravitational acceleration in [m/s²] along world −z; Pinocchio's
            default (9.81) when omitted.
        package_dirs: Folders in which ``package://NAME/...`` mesh paths are looked up
            (as ``NAME/...``); by default, the URDF file's own folder and the installed
            robot data's share folder (:func:`brachio.mesh_paths.default_package_dirs`).
            No mesh path may leave these folders.

    Limits come from the URDF; a zero range or zero effort means "no limit" and becomes ±inf.

    Raises:
        URDFError: The URDF cannot be parsed, its physics is invalid (a mass ≤ 0, an
            inertia not positive semidefinite, a zero axis, reversed limits:
            :mod:`brachio.urdf_physics`), or ``passive`` names a joint that does not exist.
        FrameNotFound: ``end_effector`` is not a frame of the model.
    """
    text, path = read_urdf(source)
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
    if end_effector_offset is not None:
        parent = frame_id(model, end_effector)
        frame = model.frames[parent]
        offset = np.asarray(end_effector_offset, dtype=float).reshape(3)
        placement = frame.placement * pin.SE3(np.eye(3), offset)
        name = f"{end_effector}_tip"
        model.addFrame(pin.Frame(name, frame.parentJoint, parent, placement, pin.FrameType.OP_FRAME))
        end_effector = name
    passive = tuple(int(i) for i in passive)
    for i in passive:
        if not 0 <= i < model.nv:
            raise URDFError(f"passive joint index {i} is not in [0, {model.nv})")
    actuated = [i for i in range(model.nv) if i not in passive]
    lower, upper = model.lowerPositionLimit.copy(), model.upperPositionLimit.copy()
    no_range = ~(upper > lower)
    lower[no_range], upper[no_range] = -np.inf, np.inf
    v_max = model.velocityLimit.copy()
    v_max[~(v_max > 0)] = np.inf
    tau_max = model.effortLimit[actuated].copy()
    tau_max[~(tau_max > 0)] = np.inf
    if package_dirs is not None:
        dirs = [os.fspath(d) for d in package_dirs]
    else:
        dirs = default_package_dirs(path) if path is not None else []
    return RobotModel(  # the fields in their order
        model, text, end_effector, support, passive, lower, upper, v_max, tau_max,
        urdf_path=path, urdf_options=options, package_dirs=dirs,
    )  # fmt: skip


def plane_of_motion(model: pin.Model) -> np.ndarray:
    """The basis (e1, e2) of the plane of motion, shape (2, 3), after checking that the robot is planar and revolute.

    Raises:
        URDFError: nq ≠ nv, no movable joint, a joint that is not revolute, or joint
            axes that are not parallel.
    """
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
            raise URDFError(f"joint {model.names[j]!r} is a {kind}: brachio models revolute joints only")
        axes.append(data.oMi[j].rotation @ revolute_axis(joint, kind))
    normal = axes[0] / np.linalg.norm(axes[0])
    for j, axis in enumerate(axes, start=1):
        if not np.linalg.norm(np.cross(normal, axis)) <= 1e-9:  # NaN fails too
            raise URDFError(
                f"joint {model.names[j]!r} turns about {np.round(axis, 6).tolist()}, not "
                f"parallel to {np.round(normal, 6).tolist()}: the robot is not planar"
            )
    return plane_basis(normal)


def read_urdf(source: str | PathLike) -> tuple[str, Path | None]:
    """Return the URDF text of a path or of a string, and the path if there is one."""
    if isinstance(source, PathLike) or (isinstance(source, str) and "<" not in source and len(source) < 4096):
        path = Path(source)
        if not path.is_file():
            raise URDFError(f"URDF file not found: {os.fspath(path)!r}")
        return path.read_text(encoding="utf-8"), path
    if not isinstance(source, str):
        raise URDFError(f"expected a URDF path or string, got {type(source).__name__}")
    return source, None


def frame_id(model: pin.Model, name: str) -> int:
    """Return the index of frame ``name`` or raise FrameNotFound listing the frames."""
    if not model.existFrame(name):
        raise FrameNotFound(name, [frame.name for frame in model.frames])
    return model.getFrameId(name)


def revolute_axis(joint: pin.JointModel, kind: str) -> np.ndarray:
    """Unit axis of a revolute joint in its own frame."""
    if kind == "JointModelRevoluteUnaligned":
        return np.asarray(joint.extract().axis, dtype=float)
    return np.eye(3)["XYZ".index(kind[-1])]


def plane_basis(normal: np.ndarray) -> np.ndarray:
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


__all__ = ["RobotModel", "frame_id", "load_params", "load_urdf", "plane_basis", "plane_of_motion", "read_urdf", "revolute_axis"]
