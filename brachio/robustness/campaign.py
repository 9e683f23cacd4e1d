"""The robustness campaign of a task: its grid of cases, the sweep, the scores and figures.

:func:`robustness_cases` lays the six axes (:func:`~brachio.robustness.axes.robustness_axes`)
out as cases, one per (trial, seed, start); :func:`sweep_robustness` runs them with
:func:`~brachio.robustness.engine.run_sweep` and writes ``scores.json`` (the seven
fractions), ``summary.json`` (trials, counts, timing), ``scores.md`` and a figure per axis.
"""

from __future__ import annotations

import json
from os import PathLike
from pathlib import Path
from typing import Any, Callable, Sequence

from brachio.exceptions import ParamsError
from brachio.params import RobotParams
from brachio.robot import Robot

from .axes import AXIS_NAMES, Axis, robustness_axes
from .cases import RUN_BUDGET, Case
from .engine import run_sweep
from .figures import axis_figures
from .scores import axis_scores, scores_table, trial_results
from .store import ResultStore
from .tasks import get_task


def parse_axes(text: str | Sequence[str] | None) -> tuple[str, ...]:
    """``"delay,pushes"`` (or a list) as axis names; None or ``"all"`` is all six.

    Raises:
        ParamsError: A name is not an axis.
    """
    if text is None or text == "all":
        return AXIS_NAMES
    names = [n.strip() for n in (text.split(",") if isinstance(text, str) else text) if n.strip()]
    for name in names:
        if name not in AXIS_NAMES:
            raise ParamsError("axes", name, f"must be among {AXIS_NAMES}")
    return tuple(n for n in AXIS_NAMES if n in names)


def robustness_cases(
    task: str, axes: dict[str, Axis], preset: str = "", robot: RobotParams | None = None
) -> list[Case]:
    """Every run of ``axes`` on ``task``: one case per parameter, level, seed and start."""
    starts = list(get_task(task).starts())
    return [
        Case(task, start, axis.make(parameter, value), seed, preset, robot, axis.name, parameter, level, value)
        for axis in axes.values()
        for parameter, levels in axis.grids
        for level, value in enumerate(levels)
        for seed in range(axis.seeds)
        for start in starts
    ]


def sweep_robustness(
    out_dir: str | PathLike,
    task: str = "reach",
    preset: str = "",
    axes: str | Sequence[str] | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool | Callable[[int, int, int], None] = True,
    robot: RobotParams | None = None,
    levels: int = 21,
    noise_seeds: int = 10,
    push_runs: int = 50,
    budget: float | None = RUN_BUDGET,
) -> dict[str, Any]:
    """Run (or resume) the robustness campaign of ``task`` and write its scores and figures.

    Args:
        out_dir: Output folder: ``results.parquet``, ``scores.json``, ``summary.json``,
            ``scores.md``, ``<axis>.png``.
        task: A registered task.
        preset: Controller preset (default: the task's).
        axes: Axes to run (names or ``"a,b"``; default all six).
        scheduler: ``tcp://HOST:PORT`` of a Dask scheduler; None starts a LocalCluster.
        workers: Worker processes of the LocalCluster (default one per core).
        progress: As :func:`~brachio.robustness.engine.run_sweep`'s.
        robot: Nominal robot (Table 1 when None).
        levels, noise_seeds, push_runs: Size of the grid (the benchmarks': 21, 10, 50).
        budget: Wall-time budget of a run [s]; a run over it fails (``"timeout"``).

    Returns:
        ``{"scores", "trials", "report", "figures", "table"}``.
    """
    the_task = get_task(task)
    names = parse_axes(axes)
    grid = robustness_axes(Robot(robot), the_task.duration, levels, noise_seeds, push_runs)
    chosen = {name: grid[name] for name in names}
    cases = robustness_cases(task, chosen, preset, robot)
    out = Path(out_dir)
    report = run_sweep(cases, out, scheduler=scheduler, workers=workers, progress=progress, budget=budget)
    wanted = {case.case_id for case in cases}
    rows = [row for row in ResultStore(out).rows() if row["case_id"] in wanted]
    starts = len(the_task.starts())
    result = axis_scores(rows, starts, {n: a.seeds for n, a in chosen.items()}, names)
    scores, counts = result["scores"], result["trials"]
    (out / "scores.json").write_text(json.dumps(scores, indent=2) + "\n")
    table = scores_table(scores, counts)
    (out / "scores.md").write_text(table)
    summary = {
        "task": task,
        "preset": preset or the_task.preset,
        "axes": list(names),
        "runs": len(cases),
        "rows": len(rows),
        "complete": report.complete and len(rows) == len(cases),
        "trials": counts,
        "sweep": {k: getattr(report, k) for k in ("total", "skipped", "ran", "failed", "lost", "interrupted", "seconds", "workers")},
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    figures = axis_figures(trial_results(rows, starts), out, {n: a.unit for n, a in grid.items()})
    return {"scores": scores, "trials": counts, "report": report, "figures": figures, "table": table}


__all__ = ["parse_axes", "robustness_cases", "sweep_robustness"]
