"""Speed of the NMPC: per-call step times in closed loop, and the wall time of a paper run.

Measured, never asserted (tests do not time anything). ``brachio bench`` prints and
optionally writes the JSON ``{"paper": {"median_ms", "p99_ms"}, "n50": {"median_ms",
"p99_ms"}, "paper_run_s"}``. Step times are the controller's own ``solve_time``: the
whole control call (guess shift, SQP iterations, QPs), as ``simulate`` records it.
"""

from __future__ import annotations

import os
import platform
import time
from dataclasses import replace

import numpy as np

from .experiments import run_scenario
from .robot import Robot
from .scenarios import SCENARIOS


def _step_stats(solve_time: np.ndarray) -> dict:
    solve_time = np.asarray(solve_time, dtype=float) * 1e3
    return {"median_ms": float(np.median(solve_time)), "p99_ms": float(np.percentile(solve_time, 99))}


def bench(scenario: str = "paper-1", repeats: int = 3, paper_rti: bool = False) -> dict:
    """Measure the paper's settings, N = 50 RTI, and a whole 500-iteration paper run.

    Args:
        scenario: The scenario run in closed loop.
        repeats: Runs of each case; the fastest run's figures are kept (the others
            absorb start-up and a busy machine's noise).
        paper_rti: Also time the paper's settings in real-time iteration mode (one QP
            per call), under the extra key ``"paper_rti"``.

    Returns:
        The bench dictionary of the module docstring, plus ``"machine"``, the mean
        QPs per call of the paper's settings (``"paper_sqp_iterations_mean"``) and,
        when asked, ``"paper_rti"``.
    """
    from brachio.controllers import NMPCSettings

    robot = Robot()
    case = SCENARIOS[scenario]
    paper = NMPCSettings.paper()
    n50 = replace(paper, horizon=50, mode="rti")
    best_run = np.inf
    best_paper: dict | None = None
    iterations = 0.0
    for _ in range(repeats):
        start = time.perf_counter()
        trajectory = run_scenario(case, paper, robot)
        wall = time.perf_counter() - start
        stats = _step_stats(trajectory.stats["solve_time"])
        if best_paper is None or stats["median_ms"] < best_paper["median_ms"]:
            best_paper = stats
            iterations = float(np.mean(trajectory.stats["sqp_iterations"]))
        best_run = min(best_run, wall)
    best_n50: dict | None = None
    short = replace(case, iterations=200)
    for _ in range(repeats):
        trajectory = run_scenario(short, n50, robot)
        stats = _step_stats(trajectory.stats["solve_time"])
        if best_n50 is None or stats["median_ms"] < best_n50["median_ms"]:
            best_n50 = stats
    result = {
        "paper": best_paper,
        "n50": best_n50,
        "paper_run_s": float(best_run),
        "paper_sqp_iterations_mean": iterations,
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}",
    }
    if paper_rti:
        rti = replace(paper, mode="rti")
        best_rti: dict | None = None
        for _ in range(repeats):
            stats = _step_stats(run_scenario(case, rti, robot).stats["solve_time"])
            if best_rti is None or stats["median_ms"] < best_rti["median_ms"]:
                best_rti = stats
        result["paper_rti"] = best_rti
    return result


__all__ = ["bench"]
