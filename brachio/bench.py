"""Speed of the NMPC: per-call step times in closed loop, and the wall time of a paper run.

Measured, never asserted (tests do not time anything). ``brachio bench`` prints and
optionally writes the JSON ``{"paper": {"median_ms", "p99_ms", "fallbacks"}, "n50": {...},
"paper_run_s"}`` (``fallbacks``: the calls of the timed runs that fell back), and the same RTI figures at the horizons of ``HORIZONS``
(``"n25"``, ``"n100"``, ``"n200"``, ``"n400"``, each QP posed as ``qp_structure="auto"``
chooses), plus ``"n50_condensed"`` and ``"n50_sparse"``: N = 50 on each QP structure,
their runs alternated so that they share the machine's load alike. Step times are the controller's own ``solve_time``: the
whole control call (guess shift, SQP iterations, QPs), as ``simulate`` records it.
"""

from __future__ import annotations

import os
import platform
import time
from dataclasses import replace

import numpy as np

from .controllers import NMPC, NMPCSettings
from .experiments import run_scenario
from .exceptions import ParamsError
from .robot import Robot
from .scenarios import SCENARIOS

HORIZONS = (25, 100, 200, 400)  # RTI horizons timed beside N = 50 (the linear-cost check of docs/sparse.md)


def _step_stats(trajectories: list) -> dict:
    """Median and 99th percentile [ms] of the runs' pooled step times, and how many of those calls were fallbacks
    (a median of fallback calls times no plan, ``docs/sparse.md``)."""
    solve_time = np.concatenate([t.stats["solve_time"] for t in trajectories]) * 1e3
    fallbacks = sum(int(np.sum(t.stats.get("fallback", np.zeros(0)))) for t in trajectories)
    return {"median_ms": float(np.median(solve_time)), "p99_ms": float(np.percentile(solve_time, 99)), "fallbacks": fallbacks}


def _time_case(case, settings, robot: Robot, repeats: int) -> tuple[dict, list[float], list]:
    """Run ``case`` ``repeats`` times: pooled step statistics, wall times [s], trajectories."""
    walls, trajectories = [], []
    for _ in range(repeats):
        start = time.perf_counter()
        trajectories.append(run_scenario(case, settings, robot))
        walls.append(time.perf_counter() - start)
    return _step_stats(trajectories), walls, trajectories


def _time_alternately(case, settings: list, robot: Robot, repeats: int) -> list[dict]:
    """Run each of ``settings`` in turn, ``repeats`` rounds: each one's pooled step statistics."""
    runs = [[] for _ in settings]
    for _ in range(repeats):
        for i, s in enumerate(settings):
            runs[i].append(run_scenario(case, s, robot))
    return [_step_stats(t) for t in runs]


def bench(scenario: str = "paper-1", repeats: int = 3, paper_rti: bool = False, proxsuite_only: bool = False) -> dict:
    """Measure the paper's settings, N = 50 RTI, and a whole 500-iteration paper run.

    Step times are pooled over the ``repeats`` runs of a case before the median and the
    99th percentile are taken; the paper run's wall time is the median of its runs. The
    compiled kernels are loaded before any timing (:meth:`NMPC.warm_up`).

    Args:
        scenario: The scenario run in closed loop.
        repeats: Runs of each case.
        paper_rti: Also time the paper's settings in real-time iteration mode (one QP
            per call), under the extra key ``"paper_rti"``.
        proxsuite_only: Also time the paper's settings and N = 50 with every QP sent
            to ProxSuite (``qp_solver="proxsuite"``), under ``"paper_proxsuite_only"``
            and ``"n50_proxsuite_only"``.

    Returns:
        The bench dictionary of the module docstring, plus ``"machine"``, the mean
        QPs per call of the paper's settings (``"paper_sqp_iterations_mean"``) and,
        when asked, ``"paper_rti"``, ``"paper_proxsuite_only"`` and ``"n50_proxsuite_only"``.

    Raises:
        ParamsError: ``repeats`` is not an integer >= 1, or ``scenario`` is unknown.
    """
    if isinstance(repeats, bool) or not isinstance(repeats, int) or repeats < 1:
        raise ParamsError("repeats", repeats, "must be an integer >= 1")
    if scenario not in SCENARIOS:
        raise ParamsError("scenario", scenario, f"must be one of {sorted(SCENARIOS)}")
    robot = Robot()
    case = SCENARIOS[scenario]
    paper = NMPCSettings.paper()
    # Load the compiled kernels first (numba's disk cache, about 0.5 s once per
    # process), so that the first timed run, the only one with --repeats 1, is like the others.
    for settings in (paper, replace(paper, horizon=50, mode="rti"), replace(paper, horizon=50, mode="rti", qp_structure="sparse")):
        NMPC(robot, settings).warm_up()
    paper_stats, walls, runs = _time_case(case, paper, robot, repeats)
    n50_case, n50 = replace(case, iterations=200), replace(paper, horizon=50, mode="rti")
    n50_stats, _, _ = _time_case(n50_case, n50, robot, repeats)
    result = {
        "paper": paper_stats,
        "n50": n50_stats,
        "paper_run_s": float(np.median(walls)),
        "paper_sqp_iterations_mean": float(np.mean([np.mean(t.stats["sqp_iterations"]) for t in runs])),
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}",
    }
    for N in HORIZONS:
        result[f"n{N}"], _, _ = _time_case(n50_case, replace(n50, horizon=N, qp_structure="auto"), robot, repeats)
    structures = [replace(n50, qp_structure=s) for s in ("condensed", "sparse")]
    result["n50_condensed"], result["n50_sparse"] = _time_alternately(n50_case, structures, robot, repeats)
    if paper_rti:
        result["paper_rti"], _, _ = _time_case(case, replace(paper, mode="rti"), robot, repeats)
    if proxsuite_only:
        only = replace(paper, qp_solver="proxsuite")
        result["paper_proxsuite_only"], _, _ = _time_case(case, only, robot, repeats)
        only = replace(n50, qp_solver="proxsuite")
        result["n50_proxsuite_only"], _, _ = _time_case(n50_case, only, robot, repeats)
    return result


__all__ = ["bench"]
