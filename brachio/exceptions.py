"""Exceptions raised by brachio.

Every error raised on purpose by the library derives from :class:`BrachioError`.
Errors caused by bad input also derive from :class:`ValueError`, so that code
written against the standard library keeps working, and their message names the
field and the value that were refused.
"""

from __future__ import annotations

from typing import Any


class BrachioError(Exception):
    """Base class of every error raised by brachio."""


class ParamsError(BrachioError, ValueError):
    """A robot parameter, or a setting, was refused.

    Attributes:
        field: Dotted path of the offending field, e.g. ``links[1].mass``.
        value: The value that was refused.
        reason: Why it was refused, with the unit where there is one.
    """

    field: str
    value: Any
    reason: str

    def __init__(self, field: str, value: Any, reason: str) -> None:
        self.field = field
        self.value = value
        self.reason = reason
        super().__init__(f"{field} = {value!r}: {reason}")


class URDFError(BrachioError, ValueError):
    """A URDF could not be read, or describes a robot brachio cannot model."""


class FileFormatError(BrachioError, ValueError):
    """A file could not be read as what it should be (truncated, corrupted, foreign).

    Attributes:
        path: The file.
        reason: What is wrong with it.
    """

    def __init__(self, path: Any, reason: str) -> None:
        self.path = str(path)
        self.reason = reason
        super().__init__(f"{self.path}: {reason}")


class FrameNotFound(BrachioError, KeyError):
    """A frame name is not in the model.

    Attributes:
        frame: The name that was asked for.
        frames: The frame names the model does have.
    """

    def __init__(self, frame: str, frames: list[str]) -> None:
        self.frame = frame
        self.frames = list(frames)
        super().__init__(f"frame {frame!r} not found; the model has {self.frames}")

    def __str__(self) -> str:  # KeyError would quote the whole message
        return self.args[0]


class ViewerError(BrachioError):
    """A Meshcat server could not be started or reached.

    Attributes:
        reason: What went wrong, with the server's own error output when there is some.
    """

    def __init__(self, reason: str) -> None:
        self.reason = reason
        super().__init__(f"Meshcat viewer unavailable: {reason}")


class SolveFailed(BrachioError):
    """An optimal control solve did not produce a usable plan.

    Attributes:
        qp: The QP that was being solved, if any.
        result: The solver's result, if any.
    """

    def __init__(self, message: str, qp: Any = None, result: Any = None) -> None:
        self.qp = qp
        self.result = result
        super().__init__(message)
