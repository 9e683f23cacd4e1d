r"""Whether a closed-loop run succeeded: the checks behind ``Trajectory.success``.

A run that reaches its end is not yet a success. It fails when

- the plant **diverged** (``Trajectory.status`` is not ``"ok"``);
- more than :data:`MAX_FALLBACK_FRACTION` of the control calls **fell back** (the
  controller raised, returned a non-finite torque, or its solve failed and it applied
  its fallback plan): a controller that falls back that often is not controlling;
- a **limit was broken**: at some sample a joint angle left
  :math:`[\theta_{lower}, \theta_{upper}]`, a speed exceeded :math:`\dot\theta_{max}`
  or a torque :math:`\tau_{max}`, by more than :data:`LIMIT_TOLERANCE`. The limits
  are those of the plant, recorded by :func:`brachio.simulate` in
  ``meta["limits"]``; a trajectory without them (an old file) is not checked for
  limits.

:func:`failures` lists the reasons, one readable line each; no reason means success.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from .robot import Robot
    from .trajectory import Trajectory

MAX_FALLBACK_FRACTION = 0.1
"""A run with more than this fraction of its control calls fallen back has failed."""

LIMIT_TOLERANCE = 1e-6
"""A sample outside a limit by more than this ([rad], [rad/s], [N·m]) breaks it."""

_NAMES = {"q": "θ", "v": "θ̇", "u": "τ"}


def limits_record(robot: "Robot") -> dict[str, list[float | None]]:
    """The plant's limits as plain JSON data (None where there is no bound).

    Keys ``q_lower``, ``q_upper`` [rad], ``v_max`` [rad/s], ``tau_max`` [N·m].
    """

    def plain(values: np.ndarray) -> list[float | None]:
        return [float(v) if math.isfinite(v) else None for v in np.asarray(values, dtype=float)]

    return {
        "q_lower": plain(robot.q_lower),
        "q_upper": plain(robot.q_upper),
        "v_max": plain(robot.v_max),
        "tau_max": plain(robot.tau_max),
    }


def _bound(values: list[float | None] | None, sign: float, size: int) -> np.ndarray:
    """A recorded bound as an array, ±inf where None (or absent)."""
    if values is None:
        return np.full(size, sign * np.inf)
    return np.array([sign * np.inf if v is None else float(v) for v in values])


def limit_violations(trajectory: "Trajectory") -> dict[str, float]:
    """The largest excess of each signal over its recorded limits, ≥ 0.

    Returns:
        ``{"q": ..., "v": ..., "u": ...}`` in [rad], [rad/s], [N·m]; empty when the
        trajectory records no limits.
    """
    limits: Mapping[str, Any] | None = trajectory.meta.get("limits")
    if not limits:
        return {}
    nq, nv = trajectory.q.shape[1], trajectory.v.shape[1]
    nu = trajectory.u.shape[1] if trajectory.u.ndim == 2 else 0
    q_lower = _bound(limits.get("q_lower"), -1.0, nq)
    q_upper = _bound(limits.get("q_upper"), 1.0, nq)
    v_max = _bound(limits.get("v_max"), 1.0, nv)
    tau_max = _bound(limits.get("tau_max"), 1.0, nu)
    with np.errstate(invalid="ignore"):
        excess = {
            "q": np.maximum(trajectory.q - q_upper, q_lower - trajectory.q),
            "v": np.abs(trajectory.v) - v_max,
            "u": np.abs(trajectory.u) - tau_max if nu else np.zeros(0),
        }
    return {name: float(max(0.0, np.max(e))) if e.size else 0.0 for name, e in excess.items()}


def failures(trajectory: "Trajectory") -> list[str]:
    """Why the run failed, one line per reason; an empty list for a successful run."""
    reasons: list[str] = []
    if trajectory.status != "ok":
        reasons.append(trajectory.status)
    calls = len(trajectory.control_t)
    fallbacks = len(trajectory.failed_steps)
    if calls and fallbacks > MAX_FALLBACK_FRACTION * calls:
        reasons.append(
            f"{fallbacks} of {calls} control calls fell back "
            f"(more than {MAX_FALLBACK_FRACTION:.0%})"
        )
    for name, excess in limit_violations(trajectory).items():
        if excess > LIMIT_TOLERANCE:
            reasons.append(f"limit broken: {_NAMES[name]} outside its bounds by {excess:.3g}")
    return reasons


__all__ = ["LIMIT_TOLERANCE", "MAX_FALLBACK_FRACTION", "failures", "limit_violations", "limits_record"]
