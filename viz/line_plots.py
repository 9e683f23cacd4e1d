"""Matplotlib figures of a travel along a line: distance against time, energy per swing, hand paths.

Drawn from :class:`~brachio.Trajectory` fields of :func:`brachio.travel.travel` (``grip``,
``ee`` in the world, ``events``) and the per-swing summary of
:func:`brachio.line_metrics.summarize_travel`, with the helpers of :mod:`brachio.viz.plots`.
"""

from __future__ import annotations

from os import PathLike
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from brachio.trajectory import Trajectory

from .plots import _finish, _save, new_axes


def plot_distance(trajectory: Trajectory, ax: Any = None, label: str | None = None) -> Any:
    """The grip's x [m] against time [s], each catch marked (and each miss, crossed)."""
    ax = new_axes() if ax is None else ax
    x = trajectory.grip[:, 0] - trajectory.grip[0, 0]
    (line,) = ax.plot(trajectory.t, x, label=label or "grip x")
    for kind, marker in (("catch", "o"), ("miss", "x")):
        times = [e["time"] for e in trajectory.events if e["kind"] == kind]
        if times:
            at = np.interp(times, trajectory.t, x)
            ax.plot(times, at, marker, color=line.get_color(), ms=4, label=f"{kind}es" if kind == "catch" else "misses")
    _finish(ax, "t [s]", "distance [m]", "distance along the line")
    return ax


def plot_swing_energy(swings: Sequence[Mapping[str, float]], ax: Any = None) -> Any:
    """Motor work and impact loss [J] of each swing, as bars."""
    ax = new_axes() if ax is None else ax
    index = np.arange(1, len(swings) + 1)
    ax.bar(index - 0.2, [s["work"] for s in swings], 0.4, label="motor work")
    ax.bar(index + 0.2, [s["impact_loss"] for s in swings], 0.4, label="impact loss")
    _finish(ax, "swing", "energy [J]", "energy per swing")
    return ax


def plot_hand_paths(trajectory: Trajectory, ax: Any = None) -> Any:
    """The free hand's world path, the line and its grasp points."""
    ax = new_axes(figsize=(9.0, 3.0)) if ax is None else ax
    grasps = trajectory.meta["line"]["grasps"]
    y = trajectory.meta["line"]["y"]
    ax.plot([grasps[0], grasps[-1]], [y, y], color="0.3", lw=1, label="line")
    ax.plot(grasps, [y] * len(grasps), "|", color="0.3", ms=10, label="grasp points")
    ax.plot(trajectory.ee[:, 0], trajectory.ee[:, 1], lw=0.8, label="free hand")
    ax.set_aspect("equal")
    _finish(ax, "x [m]", "y [m]", "hand paths")
    return ax


def plot_clearance(t: np.ndarray, clearance: np.ndarray, margin: float | None = None, ax: Any = None) -> Any:
    """The smallest clearance [m] of any link to any sphere against time [s], with the margin asked for."""
    ax = new_axes() if ax is None else ax
    shown = np.where(np.isfinite(clearance), clearance, np.nan)
    ax.plot(t, shown, lw=0.8, label="smallest clearance")
    if margin is not None:
        ax.axhline(margin, color="0.4", ls="--", lw=0.8, label=f"margin {margin * 100:.3g} cm")
    ax.set_yscale("log")
    _finish(ax, "t [s]", "clearance [m]", "links to the spheres")
    return ax


def save_line_figures(trajectory: Trajectory, swings: Sequence[Mapping[str, float]], folder: str | PathLike, name: str) -> list[Path]:
    """Write ``{name}_distance.png``, ``{name}_energy.png`` and ``{name}_hands.png`` into ``folder``."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    return [
        _save(plot_distance(trajectory), folder / f"{name}_distance.png"),
        _save(plot_swing_energy(swings), folder / f"{name}_energy.png"),
        _save(plot_hand_paths(trajectory), folder / f"{name}_hands.png"),
    ]


__all__ = ["plot_clearance", "plot_distance", "plot_hand_paths", "plot_swing_energy", "save_line_figures"]
