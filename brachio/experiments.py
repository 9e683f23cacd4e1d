"""Closed-loop runs of the NMPC on named scenarios, their summaries, and the paper's reproduction.

The functions here only assemble the public API (``Robot``, ``NMPC``, ``simulate``,
``brachio.viz.plots``); ``brachio.cli`` calls them as a user would.
"""

from __future__ import annotations

import json
from os import PathLike
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from .controllers import NMPC, NMPCSettings
from .io import write_text
from .robot import Robot
from .scenarios import SCENARIOS, Scenario
from .simulate import simulate
from .trajectory import Trajectory
from .verdict import limit_violations

REACH_DISTANCE = 0.01
"""A hand within this distance of the target [m] ..."""
REACH_SPEED = 0.05
"""... and slower than this [m/s] has reached it."""


def run_scenario(
    scenario: Scenario | str,
    settings=None,
    robot: Robot | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Trajectory:
    """Simulate the NMPC with ``settings`` (the paper's when None) on ``scenario``.

    The scenario's sampling time, control interval and RK4 substeps drive the plant;
    the settings' prediction step and horizon drive the controller. The trajectory's
    ``meta`` records the scenario, the target and the preset's horizon.
    """
    scenario = SCENARIOS[scenario] if isinstance(scenario, str) else scenario
    robot = Robot() if robot is None else robot
    settings = NMPCSettings.paper() if settings is None else settings
    controller = NMPC(robot, settings)
    trajectory = simulate(
        robot,
        scenario.initial_state,
        controller,
        scenario.duration,
        dt=scenario.dt,
        control_interval=settings.control_interval,
        substeps=scenario.substeps,
        progress=progress,
    )
    trajectory.meta.update(
        scenario=scenario.name,
        target=list(settings.target),
        horizon=settings.horizon,
        prediction_dt=settings.dt,
        mode=settings.mode,
        tau_max=float(np.max(robot.tau_max)),
    )
    return trajectory


def summarize(trajectory: Trajectory, target: Sequence[float] = (0.0, 0.0)) -> dict:
    """Scalars that say how a run went (the ``summary.json`` of ``brachio simulate``).

    Keys: ``final_ee_error`` [m] (distance of the hand to ``target`` at the end),
    ``final_ee_speed`` [m/s], ``max_abs_u`` [N·m], ``max_abs_v`` [rad/s],
    ``max_abs_q`` [rad], ``fallbacks``, ``median_step_ms`` / ``p99_step_ms`` [ms],
    ``success`` (:attr:`Trajectory.success`), ``status``, ``failures`` (why it
    failed, :func:`brachio.verdict.failures`), ``fallback_fraction``,
    ``limit_violation`` (largest excess over each limit), ``min_ee_error`` [m], ``reached`` (within 1 cm and below
    0.05 m/s at the end), ``reach_time`` [s] (first time the hand is within 1 cm and
    below 0.05 m/s and stays so; None if never), ``x_travel`` [m] (horizontal extent
    of the hand's path), ``final_ee``, ``final_cost``.
    """
    target = np.asarray(target, dtype=float)
    failures = trajectory.failures
    error = np.linalg.norm(trajectory.ee - target, axis=1)
    speed = np.linalg.norm(trajectory.ee_vel, axis=1)
    solve_time = np.asarray(trajectory.stats.get("solve_time", np.zeros(0)), dtype=float)
    cost = np.asarray(trajectory.stats.get("cost", np.zeros(0)), dtype=float)
    inside = (error <= REACH_DISTANCE) & (speed <= REACH_SPEED)
    reach_time = None
    if inside[-1]:
        outside = np.flatnonzero(~inside)
        first = 0 if outside.size == 0 else int(outside[-1]) + 1
        reach_time = float(trajectory.t[first])
    return {
        "final_ee_error": float(error[-1]),
        "final_ee_speed": float(speed[-1]),
        "max_abs_u": float(np.max(np.abs(trajectory.u))) if trajectory.u.size else 0.0,
        "max_abs_v": float(np.max(np.abs(trajectory.v))),
        "max_abs_q": float(np.max(np.abs(trajectory.q))),
        "fallbacks": int(len(trajectory.failed_steps)),
        "median_step_ms": float(np.median(solve_time) * 1e3) if solve_time.size else 0.0,
        "p99_step_ms": float(np.percentile(solve_time, 99) * 1e3) if solve_time.size else 0.0,
        "success": not failures,
        "status": trajectory.status,
        "failures": failures,
        "fallback_fraction": len(trajectory.failed_steps) / max(1, len(trajectory.control_t)),
        "limit_violation": limit_violations(trajectory),
        "min_ee_error": float(np.min(error)),
        "reached": bool(inside[-1]),
        "reach_time": reach_time,
        "x_travel": float(np.ptp(trajectory.ee[:, 0])),
        "final_ee": trajectory.ee[-1].tolist(),
        "final_cost": float(cost[np.isfinite(cost)][-1]) if np.any(np.isfinite(cost)) else None,
    }


def path_table(trajectory: Trajectory, every: float = 0.5) -> str:
    """The hand's path as a text table, one row every ``every`` seconds."""
    dt = trajectory.t[1] - trajectory.t[0] if len(trajectory.t) > 1 else every
    stride = max(1, int(round(every / dt)))
    lines = ["   t [s]    x [m]    y [m]  |v| [m/s]"]
    for k in range(0, len(trajectory.t), stride):
        v = np.linalg.norm(trajectory.ee_vel[k])
        lines.append(f"{trajectory.t[k]:8.2f} {trajectory.ee[k, 0]:8.3f} {trajectory.ee[k, 1]:8.3f} {v:10.3f}")
    return "\n".join(lines)


SUMMARY_COLUMNS = (
    ("final_ee_error", "final hand error [m]", "{:.4f}"),
    ("final_ee_speed", "final hand speed [m/s]", "{:.4f}"),
    ("min_ee_error", "closest approach [m]", "{:.4f}"),
    ("reached", "reached (1 cm, 0.05 m/s)", "{}"),
    ("x_travel", "horizontal travel [m]", "{:.3f}"),
    ("max_abs_u", "max abs τ [N·m]", "{:.2f}"),
    ("max_abs_q", "max abs θ [rad]", "{:.4f}"),
    ("max_abs_v", "max abs θ̇ [rad/s]", "{:.2f}"),
    ("fallbacks", "fallbacks", "{}"),
    ("success", "success", "{}"),
    ("median_step_ms", "median step [ms]", "{:.3f}"),
)


def summary_markdown(summaries: dict[str, dict]) -> str:
    """A markdown table with one column per run."""
    names = list(summaries)
    lines = ["| | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    for key, label, fmt in SUMMARY_COLUMNS:
        cells = [fmt.format(summaries[n][key]) for n in names]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def reproduce(
    out_dir: str | PathLike,
    scenarios: Sequence[str] = ("paper-1", "paper-2"),
    progress: bool = True,
) -> dict:
    """Run the paper's two simulations with its settings; write trajectories, figures 4–10
    (through ``brachio.viz.plots.save_paper_figures``) and a summary table.

    Writes ``DIR/<scenario>/trajectory.npz``, ``DIR/summary.json``, ``DIR/summary.md``
    and the figures' PNGs.

    Returns:
        ``{"summaries": {scenario: summary}, "figures": [paths], "table": markdown}``.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    settings = NMPCSettings.paper()
    robot = Robot()
    trajectories: dict[str, Trajectory] = {}
    summaries: dict[str, dict] = {}
    for name in scenarios:
        scenario = SCENARIOS[name]
        bar = _progress_bar(f"{name}", scenario.iterations) if progress else None
        trajectory = run_scenario(scenario, settings, robot, progress=bar.update_to if bar else None)
        if bar is not None:
            bar.close()
        trajectories[name] = trajectory
        summaries[name] = summarize(trajectory, settings.target)
        (out / name).mkdir(exist_ok=True)
        trajectory.save(out / name / "trajectory.npz")
    figures: list[Path] = []
    try:
        from brachio.viz.plots import save_paper_figures
    except ImportError as error:  # pragma: no cover - the plots module is another's
        print(f"brachio: no figures: {error}")
    else:
        figures = list(
            save_paper_figures(trajectories, out, tau_max=float(np.max(robot.tau_max)), target=tuple(settings.target))
        )
    table = summary_markdown(summaries)
    write_text(out / "summary.md", table)
    write_text(out / "summary.json", json.dumps(summaries, indent=2) + "\n")
    return {"summaries": summaries, "figures": figures, "table": table}


class _Bar:
    """A tqdm bar fed by ``simulate``'s ``progress(done, total)`` callback."""

    def __init__(self, description: str, total: int) -> None:
        from tqdm import tqdm

        self._bar = tqdm(total=total, desc=description, unit="step", leave=False)

    def update_to(self, done: int, total: int) -> None:
        self._bar.update(done - self._bar.n)

    def close(self) -> None:
        self._bar.close()


def _progress_bar(description: str, total: int) -> _Bar:
    return _Bar(description, total)


__all__ = ["REACH_DISTANCE", "REACH_SPEED", "path_table", "reproduce", "run_scenario", "summarize", "summary_markdown"]
