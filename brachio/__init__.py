"""brachio: model, control and watch underactuated brachiation robots."""

from .exceptions import BrachioError, FrameNotFound, ParamsError, SolveFailed, URDFError
from .params import LinkParams, Limits, RobotParams

__all__ = [
    "BrachioError",
    "FrameNotFound",
    "LinkParams",
    "Limits",
    "ParamsError",
    "RobotParams",
    "SolveFailed",
    "URDFError",
]
