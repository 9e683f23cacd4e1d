r"""Summary metrics of a travel run: catches, distance, energy, cost of transport, per swing.

All are computed from the :class:`~brachio.trajectory.Trajectory` that
:func:`brachio.travel.travel` returns (its ``events``, ``grip``, ``u``, ``v``), with the
robot's parameters for the masses and the joint friction:

- ``work`` [J]: :math:`\sum_j \int \max(\tau_j\dot\theta_j, 0)\,dt` over the two motors
  (positive mechanical work only: a motor that brakes gets nothing back);
- ``friction_loss`` [J]: :math:`\int \sum_i b_i\dot\theta_i^2\,dt` over the three joints;
- ``impact_loss`` [J]: the kinetic energy lost at the catches;
- ``catches``: the catches onto a grasp beyond every one reached before (``repeat_catches``
  the others: a free hand swinging back onto a grasp behind, as at the line's end, where
  the gait holds still, and a catch back onto one passed); ``consecutive_catches``: the
  longest run of such catches with no miss and no repeat catch between;
- ``distance`` [m]: the grip's x travelled from the start; ``cot``:
  ``work / (m g distance)``, the dimensionless cost of transport (inf for no distance).

Integrals are rectangle sums over the samples, the torque held over each.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .params import RobotParams
from .trajectory import Trajectory


def _power(trajectory: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """Per sample interval: motors' positive power [W] and friction power [W] (damping per joint index)."""
    v = trajectory.v[:-1]
    motor = np.maximum(trajectory.u * v[:, 1:], 0.0).sum(axis=1)
    return motor, v


def summarize_travel(trajectory: Trajectory, params: RobotParams) -> dict[str, Any]:
    """The line summary of a travel run (see the module docstring for each figure).

    Returns:
        A JSON-ready mapping: ``catches`` (onto new grasps), ``repeat_catches``, ``misses``,
        ``consecutive_catches`` (the longest run of catches onto new grasps with nothing else
        between), ``distance`` [m], ``duration``
        [s], ``mean_speed`` [m/s], ``work`` [J], ``friction_loss`` [J], ``impact_loss``
        [J], ``cot``, ``fallbacks`` and ``swings`` (per swing: ``start``, ``duration``
        [s], ``work`` [J], ``impact_loss`` [J], ``peak_torque`` [N·m], ``grasp``).
    """
    dt = float(np.diff(trajectory.t).mean()) if len(trajectory.t) > 1 else 0.0
    motor, v = _power(trajectory)
    damping = np.array([link.damping for link in params.links])
    friction = (damping * v**2).sum(axis=1)
    catches = [e for e in trajectory.events if e["kind"] == "catch"]
    longest = run = forward = 0
    farthest = int(trajectory.grasp[0]) if len(trajectory.grasp) else 0
    for event in trajectory.events:
        ahead = event["kind"] == "catch" and int(event["grasp"]) > farthest
        if ahead:
            farthest = int(event["grasp"])
        forward += ahead
        run = run + 1 if ahead else 0
        longest = max(longest, run)
    grip_x = trajectory.grip[:, 0] if trajectory.grip is not None else np.zeros(len(trajectory.t))
    distance = float(grip_x[-1] - grip_x[0])
    work = float(motor.sum() * dt)
    weight = params.total_mass * params.gravity
    swings = []
    bounds = [0.0] + [float(e["time"]) for e in catches]
    for i, (start, end) in enumerate(zip(bounds[:-1], bounds[1:])):
        inside = (trajectory.t[:-1] >= start) & (trajectory.t[:-1] < end)
        swings.append(
            {
                "start": start,
                "duration": end - start,
                "work": float(motor[inside].sum() * dt),
                "impact_loss": float(catches[i]["energy_lost"]),
                "peak_torque": float(np.abs(trajectory.u[inside]).max()) if inside.any() else 0.0,
                "grasp": int(catches[i]["grasp"]),
            }
        )
    fallback = trajectory.stats.get("fallback")
    return {
        "catches": forward,
        "repeat_catches": len(catches) - forward,
        "misses": len(trajectory.events) - len(catches),
        "consecutive_catches": longest,
        "distance": distance,
        "duration": trajectory.duration,
        "mean_speed": distance / trajectory.duration if trajectory.duration > 0 else 0.0,
        "work": work,
        "friction_loss": float(friction.sum() * dt),
        "impact_loss": float(sum(e["energy_lost"] for e in catches)),
        "cot": work / (weight * distance) if distance > 0 and weight > 0 else math.inf,
        "fallbacks": int(np.sum(fallback)) if fallback is not None else 0,
        "status": trajectory.status,
        "swings": swings,
    }


__all__ = ["summarize_travel"]
