"""A controller around another one: the base of sensor, actuator and estimator wrappers.

A wrapper changes what the inner controller sees (the measured state) or what comes
out of it (the torque that reaches the plant), and forwards ``reset`` and
``step_info`` so that :func:`brachio.simulate` records the inner controller's stats,
and ``on_grip`` so that :func:`brachio.travel.travel` tells the inner controller of
each catch.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from .controller import Controller


class ControllerWrapper(Controller):
    """Calls ``inner``; subclasses override :meth:`__call__` and, if they keep state, :meth:`reset`.

    Args:
        inner: The wrapped controller, anything called as ``inner(t, x) -> u``.

    Attributes:
        inner: The wrapped controller.
    """

    def __init__(self, inner: Any) -> None:
        self.inner = inner

    def reset(self, x0: np.ndarray) -> None:
        """Reset the inner controller (when it has a ``reset``)."""
        reset = getattr(self.inner, "reset", None)
        if callable(reset):
            reset(x0)

    def on_grip(self, grip: Any) -> None:
        """Tell the inner controller of a new grip (when it has an ``on_grip``)."""
        on_grip = getattr(self.inner, "on_grip", None)
        if callable(on_grip):
            on_grip(grip)

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        return np.asarray(self.inner(t, x), dtype=float)

    def step_info(self) -> Mapping[str, Any]:
        """The inner controller's stats of its last call."""
        step_info = getattr(self.inner, "step_info", None)
        return dict(step_info()) if callable(step_info) else {}


__all__ = ["ControllerWrapper"]
