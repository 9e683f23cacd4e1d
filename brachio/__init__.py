"""brachio: model, control and watch underactuated brachiation robots."""

from .exceptions import (
    BrachioError,
    FrameNotFound,
    ParamsError,
    SolveFailed,
    URDFError,
    ViewerError,
)
from .line import Gripper, Line
from .params import LinkParams, Limits, RobotParams
from .robot import Robot
from .simulate import simulate
from .trajectory import Trajectory

__all__ = [
    "BrachioError",
    "FrameNotFound",
    "Gripper",
    "Line",
    "LinkParams",
    "Limits",
    "ParamsError",
    "Robot",
    "RobotParams",
    "SolveFailed",
    "Trajectory",
    "URDFError",
    "ViewerError",
    "simulate",
]
