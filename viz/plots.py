r"""Matplotlib figures of closed-loop runs: the counterparts of the paper's figures 4–10.

Each ``plot_*`` function draws one figure's content into a given ``Axes`` (or a new
one) from :class:`~brachio.Trajectory` fields, with axis labels in units, a legend, and
the limits drawn where they matter; :func:`save_paper_figures` lays them out as the
paper does and writes PNG files.

=========  ==========================================  ==============================
paper      content                                      function
=========  ==========================================  ==============================
fig. 4, 5  joint angles θ1, θ2, θ3 of one run, ±q_max   :func:`plot_joint_angles`
fig. 6     torque τ2 on joint 2 of every run, ±τ_max    :func:`plot_torque` (joint 2)
fig. 7     torque τ3 on joint 3 of every run, ±τ_max    :func:`plot_torque` (joint 3)
fig. 8     objective Φ of eq. (20) of every run         :func:`plot_cost`
fig. 9, 10 end-effector path in the plane, line, target :func:`plot_end_effector_path`
=========  ==========================================  ==============================

Matplotlib is imported lazily and only through ``matplotlib.figure.Figure`` with the
Agg canvas, so that nothing here selects a global backend or opens a window.
"""

from __future__ import annotations

import math
from os import PathLike
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from brachio.trajectory import Trajectory

__all__ = [
    "new_axes",
    "plot_cost",
    "plot_end_effector_path",
    "plot_joint_angles",
    "plot_torque",
    "save_paper_figures",
]

LIMIT_STYLE = {"color": "0.35", "linestyle": "--", "linewidth": 1.0}
"""Line style of the limits (±q_max, ±τ_max)."""

LINE_STYLE = {"color": "0.25", "linewidth": 2.0}
"""Line style of the support line y = 0."""

FIGSIZE = (6.4, 4.0)
"""Size of each figure [in]."""

DPI = 120
"""Resolution of the PNG files [dot/in]."""

_ACTUATED_JOINTS = (2, 3)
"""The paper's joint numbers of the columns of ``u``: u[:, 0] = τ2, u[:, 1] = τ3."""


def _figure_class() -> Any:
    try:
        from matplotlib.figure import Figure
    except ImportError as error:  # pragma: no cover - matplotlib is a dependency
        raise ImportError("brachio.viz.plots needs matplotlib: pip install matplotlib") from error
    return Figure


def new_axes(figsize: tuple[float, float] = FIGSIZE) -> Any:
    """A fresh ``Axes`` on its own Agg-backed ``Figure`` (no pyplot, no window)."""
    figure = _figure_class()(figsize=figsize, layout="constrained")
    return figure.add_subplot()


def _limit_lines(ax: Any, bound: float | None, label: str) -> None:
    """Draw ±bound as dashed horizontal lines, one legend entry."""
    if bound is None or not math.isfinite(bound):
        return
    ax.axhline(bound, label=label, **LIMIT_STYLE)
    ax.axhline(-bound, **LIMIT_STYLE)


def _finish(ax: Any, xlabel: str, ylabel: str, title: str, legend: bool = True) -> None:
    """Label the axes with their units, title the figure, add a grid and the legend."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    if legend:
        ax.legend(loc="best")


def plot_joint_angles(
    trajectory: Trajectory,
    ax: Any = None,
    q_max: float | None = math.pi,
    title: str | None = None,
) -> Any:
    r"""Joint angles θ1, θ2, θ3 [rad] against time [s] (paper, figures 4 and 5).

    Args:
        trajectory: The run.
        ax: Axes to draw into; a new figure when omitted.
        q_max: Joint angle bound [rad] drawn as ±q_max; none when None.
        title: Axes title.

    Returns:
        The axes.
    """
    ax = new_axes() if ax is None else ax
    q = np.asarray(trajectory.q)
    for j in range(q.shape[1]):
        ax.plot(trajectory.t, q[:, j], label=rf"$\theta_{j + 1}$")
    _limit_lines(ax, q_max, r"$\pm q_{max}$")
    _finish(ax, "time t [s]", "joint angle θ [rad]", title or "Joint angles")
    return ax


def plot_torque(
    trajectories: Mapping[str, Trajectory],
    joint: int,
    ax: Any = None,
    tau_max: float | None = None,
    title: str | None = None,
) -> Any:
    r"""Torque on an actuated joint [N·m] against time [s], one step line per run.

    ``u[k]`` is held over ``[t[k], t[k+1])`` (zero-order hold), so it is drawn as
    steps starting at ``t[:-1]`` (paper, figures 6 and 7).

    Args:
        trajectories: Runs by name (the legend's labels).
        joint: The paper's joint number, 2 (``u[:, 0]``) or 3 (``u[:, 1]``).
        ax: Axes to draw into; a new figure when omitted.
        tau_max: Torque bound [N·m] drawn as ±τ_max; none when None.
        title: Axes title.

    Returns:
        The axes.

    Raises:
        ValueError: ``joint`` is not 2 or 3.
    """
    if joint not in _ACTUATED_JOINTS:
        raise ValueError(f"joint = {joint!r}: must be one of the actuated joints {_ACTUATED_JOINTS}")
    column = _ACTUATED_JOINTS.index(joint)
    ax = new_axes() if ax is None else ax
    for name, trajectory in trajectories.items():
        u = np.asarray(trajectory.u)
        if len(u) == 0:
            continue
        ax.step(trajectory.t[:-1], u[:, column], where="post", label=name)
    _limit_lines(ax, tau_max, r"$\pm\tau_{max}$")
    _finish(ax, "time t [s]", rf"torque $\tau_{joint}$ [N·m]", title or f"Torque on joint {joint}")
    return ax


def _cost(trajectory: Trajectory) -> np.ndarray | None:
    """The per-call objective values, or None when the run recorded none."""
    cost = trajectory.stats.get("cost") if trajectory.stats else None
    if cost is None:
        return None
    cost = np.asarray(cost, dtype=float)
    if len(cost) != len(trajectory.control_t) or not np.any(np.isfinite(cost)):
        return None
    return cost


def plot_cost(
    trajectories: Mapping[str, Trajectory], ax: Any = None, title: str | None = None
) -> Any:
    r"""Objective :math:`\Phi^*` of eq. (20) at each control call (paper, figure 8).

    Runs whose ``stats`` have no ``cost`` (a controller that reports none) are left
    out; with none at all, the axes say so.

    Args:
        trajectories: Runs by name (the legend's labels).
        ax: Axes to draw into; a new figure when omitted.
        title: Axes title.

    Returns:
        The axes.
    """
    ax = new_axes() if ax is None else ax
    drawn = 0
    for name, trajectory in trajectories.items():
        cost = _cost(trajectory)
        if cost is None:
            continue
        ax.plot(trajectory.control_t, cost, label=name)
        drawn += 1
    _finish(ax, "time t [s]", "objective Φ [-]", title or "Objective function", legend=bool(drawn))
    if not drawn:
        ax.text(0.5, 0.5, "no cost recorded", transform=ax.transAxes, ha="center")
    return ax


def plot_end_effector_path(
    trajectory: Trajectory,
    ax: Any = None,
    target: Sequence[float] | None = None,
    title: str | None = None,
) -> Any:
    r"""The swing hand's path (x, y) [m] in the plane, with the line y = 0 and the target
    (paper, figures 9 and 10); equal aspect, so the path keeps its shape.

    Args:
        trajectory: The run; ``ee`` is read.
        ax: Axes to draw into; a new figure when omitted.
        target: Target grasp point (x, y) [m], marked when given.
        title: Axes title.

    Returns:
        The axes.
    """
    ax = new_axes() if ax is None else ax
    ee = np.asarray(trajectory.ee)
    ax.axhline(0.0, label="line y = 0", **LINE_STYLE)
    ax.plot(ee[:, 0], ee[:, 1], color="C0", label="end effector")
    ax.plot(*ee[0], marker="o", color="C2", linestyle="none", label="start")
    ax.plot(*ee[-1], marker="s", color="C3", linestyle="none", label="end")
    if target is not None:
        ax.plot(
            target[0], target[1], marker="x", color="C4", markersize=10,
            markeredgewidth=2, linestyle="none", label="target",
        )
    ax.set_aspect("equal", adjustable="datalim")
    _finish(ax, "x [m]", "y [m]", title or "End-effector path")
    return ax


def _save(ax: Any, path: Path) -> Path:
    ax.figure.savefig(path, dpi=DPI)
    return path


def _numbered(first: int, index: int, stem: str, name: str) -> str:
    """File name of a per-run figure: the paper's number for the first two runs."""
    prefix = f"fig{first + index}_" if index < 2 else ""
    return f"{prefix}{stem}_{name}.png"


def save_paper_figures(
    trajectories: dict[str, Trajectory],
    out_dir: str | PathLike,
    tau_max: float,
    target: tuple[float, float],
) -> list[Path]:
    """Write the counterparts of the paper's figures 4–10 as PNG files.

    Args:
        trajectories: Closed-loop runs by scenario name, in the paper's order
            (``"paper-1"``, ``"paper-2"``): the first two get figures 4/5 and 9/10.
        out_dir: Folder to write into; created if missing.
        tau_max: Torque bound [N·m] drawn on figures 6 and 7.
        target: Target grasp point (x, y) [m] marked on figures 9 and 10.

    Returns:
        The files written, in figure order: ``fig4_joint_angles_<name>.png``,
        ``fig5_...``, ``fig6_torque_joint2.png``, ``fig7_torque_joint3.png``,
        ``fig8_objective.png`` (left out when no run recorded a ``cost``),
        ``fig9_end_effector_<name>.png``, ``fig10_...``.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for i, (name, trajectory) in enumerate(trajectories.items()):
        ax = plot_joint_angles(trajectory, title=f"Joint angles, {name}")
        written.append(_save(ax, out / _numbered(4, i, "joint_angles", name)))
    for number, joint in ((6, 2), (7, 3)):
        ax = plot_torque(trajectories, joint, tau_max=tau_max)
        written.append(_save(ax, out / f"fig{number}_torque_joint{joint}.png"))
    if any(_cost(trajectory) is not None for trajectory in trajectories.values()):
        written.append(_save(plot_cost(trajectories), out / "fig8_objective.png"))
    for i, (name, trajectory) in enumerate(trajectories.items()):
        ax = plot_end_effector_path(trajectory, target=target, title=f"End-effector path, {name}")
        written.append(_save(ax, out / _numbered(9, i, "end_effector", name)))
    return written
