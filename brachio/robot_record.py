"""The robot that ran, as plain data in a trajectory file, and the robot built back from it.

:func:`brachio.simulate` stores :func:`robot_record` in ``Trajectory.meta["robot"]``, so
that ``brachio view`` (or any reader) draws the robot that ran, not the Table 1 robot:

- a brachiator built from :class:`~brachio.params.RobotParams` is recorded as its
  parameters (``{"params": RobotParams.to_dict()}``), read back exactly;
- a robot loaded with :meth:`Robot.from_urdf` as its URDF text and the arguments it
  was loaded with (``{"urdf": ..., "options": {...}, "package_dirs": [...]}``);
- either one, on a base away from the origin, with ``"base": {"x": ..., "y": ...}`` (a
  brachiator's holding hand is in its parameters, those of the robot that ran).
"""

from __future__ import annotations

from typing import Any, Mapping

from .exceptions import FileFormatError, ParamsError, URDFError
from .params import RobotParams
from .placement import Base
from .robot import Robot


def robot_record(robot: Robot) -> dict[str, Any]:
    """The plain JSON data from which :func:`robot_from_record` rebuilds ``robot``."""
    if getattr(robot, "params", None) is not None:
        record: dict[str, Any] = {"params": robot.params.to_dict()}  # the holding hand's: the base's hand is in them
    else:
        record = {
            "urdf": robot.urdf,
            "options": dict(getattr(robot, "urdf_options", {"end_effector": robot.end_effector_frame})),
            "package_dirs": list(robot.package_dirs),
        }
    base = getattr(robot, "base", Base())
    if not base.at_origin:
        record["base"] = {"x": float(base.x), "y": float(base.y)}
    return record


def robot_from_record(record: Mapping[str, Any], where: str = "meta.robot") -> Robot:
    """The robot of a :func:`robot_record`.

    Raises:
        FileFormatError: The record is not one (``where`` names it).
    """
    try:
        base = Base(**record["base"]) if "base" in record else None
        if "params" in record:
            return Robot(RobotParams.from_dict(record["params"]), base=base)
        options = dict(record["options"])
        return Robot.from_urdf(str(record["urdf"]), package_dirs=record.get("package_dirs") or None, base=base, **options)
    except (KeyError, TypeError, ParamsError, URDFError) as error:
        raise FileFormatError(where, f"is not a robot record ({type(error).__name__}: {error})") from None


__all__ = ["robot_from_record", "robot_record"]
