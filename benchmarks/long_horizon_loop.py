"""Closed loops of paper-1 (RTI, paper cost) at long horizons on a QP structure.

By default, one loop after the other (``run_scenario``): call times (wall), fallbacks, soft QPs, QP statuses, and how
the run ends (the hand's final and least distance to the target, the largest excess over a limit). With
``--interleave``, the linear-cost check of issue 14 in one run: the loops' control calls interleaved (one call of each
horizon in turn, each on its own plant), timed in the thread's CPU time and in wall time, with the ratios of the CPU
medians (N = 200 against N = 50, N = 400 against N = 200).

    python benchmarks/long_horizon_loop.py [--horizons 50 200 400] [--samples 200] [--structure sparse] [--no-budget]
        [--interleave [--active-max K]]
"""

import argparse
import collections
import time
from dataclasses import replace

import numpy as np

from brachio import Robot
from brachio.controllers import NMPC, NMPCSettings
from brachio.experiments import run_scenario, summarize
from brachio.scenarios import SCENARIOS


def one_after_the_other(case, settings: list, robot: Robot) -> None:
    """Each horizon's whole run, then the next."""
    for s in settings:
        NMPC(robot, s).warm_up()
        trajectory = run_scenario(case, s, robot)
        stats, summary = trajectory.stats, summarize(trajectory, s.target)
        times = np.asarray(stats["solve_time"]) * 1e3
        statuses = dict(collections.Counter(str(q) for q in stats["qp_status"]))
        print(
            f"N = {s.horizon:4d} median {np.median(times):8.3f} ms  p90 {np.percentile(times, 90):8.2f} ms  "
            f"fallbacks {int(np.sum(stats['fallback']))}/{times.size}  soft QPs {int(np.sum(stats['soft_qps']))}  {statuses}  "
            f"hand to target: final {summary['final_ee_error']:.4f} m, least {summary['min_ee_error']:.4f} m, "
            f"largest excess over a limit {max(summary['limit_violation'].values(), default=0.0):.3g}",
            flush=True,
        )


def interleaved(case, settings: list, robot: Robot, active_max: int | None = None) -> None:
    """One call of each horizon in turn, each loop on its own plant (RK4 in the scenario's substeps, zero-order hold);
    ``active_max`` replaces the sparse active set's room (``SparseSolver(active_max=...)``)."""
    loops = []
    for s in settings:
        controller = NMPC(robot, s)
        if active_max is not None:
            controller.stage_solver.active_set.max_active = active_max
        controller.warm_up()
        loops.append({"nmpc": controller, "x": case.initial_state.copy(), "cpu": [], "wall": [], "fallbacks": 0, "qp": collections.Counter()})
    interval = settings[0].control_interval
    for k in range(int(round(case.duration / interval))):
        for loop in loops:
            wall, cpu = time.perf_counter(), time.thread_time()
            u = loop["nmpc"](k * interval, loop["x"])
            loop["cpu"].append(time.thread_time() - cpu)
            loop["wall"].append(time.perf_counter() - wall)
            info = loop["nmpc"].step_info()
            loop["fallbacks"] += bool(info["fallback"])
            loop["qp"][str(info["qp_status"])] += 1
            for _ in range(case.substeps * int(round(interval / case.dt))):
                loop["x"] = robot.rk4_step(loop["x"], u, case.dt / case.substeps)
    medians = {}
    for s, loop in zip(settings, loops):
        cpu, wall = np.asarray(loop["cpu"]) * 1e3, np.asarray(loop["wall"]) * 1e3
        medians[s.horizon] = float(np.median(cpu))
        print(
            f"N = {s.horizon:4d}  CPU median {np.median(cpu):7.3f} ms  p90 {np.percentile(cpu, 90):7.3f}   "
            f"wall median {np.median(wall):7.3f} ms  p90 {np.percentile(wall, 90):7.3f}   "
            f"fallbacks {loop['fallbacks']}/{cpu.size}  {dict(loop['qp'])}",
            flush=True,
        )
    for a, b in ((50, 200), (200, 400)):
        if a in medians and b in medians:
            print(f"CPU median N = {b} / N = {a}: {medians[b] / medians[a]:.2f}")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--horizons", type=int, nargs="+", default=[50, 200, 400])
    parser.add_argument("--samples", type=int, default=200, help="plant samples of the run (a call every two)")
    parser.add_argument("--structure", default="sparse", choices=["condensed", "sparse", "auto"])
    parser.add_argument("--no-budget", action="store_true", help="time_budget = inf: every QP is started")
    parser.add_argument("--interleave", action="store_true", help="the loops' calls in turn, CPU and wall times")
    parser.add_argument("--active-max", type=int, default=None, help="with --interleave: the sparse active set's room")
    args = parser.parse_args()
    robot = Robot()
    case = replace(SCENARIOS["paper-1"], iterations=args.samples)
    settings = []
    for N in args.horizons:
        s = replace(NMPCSettings.paper(), horizon=N, mode="rti", qp_structure=args.structure)
        settings.append(replace(s, time_budget=float("inf")) if args.no_budget else s)
    if args.interleave:
        interleaved(case, settings, robot, args.active_max)
    else:
        one_after_the_other(case, settings, robot)


if __name__ == "__main__":
    main()
