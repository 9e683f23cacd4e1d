"""The linear-cost check of issue 14 in one run: closed loops of paper-1 (RTI, paper cost) at several horizons, their
control calls interleaved (one call of each horizon in turn, each on its own plant), timed in the thread's CPU time and
in wall time. Prints per horizon the medians and p90 [ms], the fallbacks, the QP methods, and the ratios of the medians
(N = 200 against N = 50, N = 400 against N = 200).

    python benchmarks/horizon_scaling.py [--horizons 50 200 400] [--calls 150] [--structure sparse] [--no-budget]
"""

import argparse
import collections
import time
from dataclasses import replace

import numpy as np

from brachio import Robot
from brachio.controllers import NMPC, NMPCSettings
from brachio.scenarios import SCENARIOS


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--horizons", type=int, nargs="+", default=[50, 200, 400])
    parser.add_argument("--calls", type=int, default=150, help="control calls of each loop (20 ms each)")
    parser.add_argument("--structure", default="sparse", choices=["condensed", "sparse", "auto"])
    parser.add_argument("--no-budget", action="store_true", help="time_budget = inf")
    args = parser.parse_args()
    robot = Robot()
    case = SCENARIOS["paper-1"]
    loops = []
    for N in args.horizons:
        settings = replace(NMPCSettings.paper(), horizon=N, mode="rti", qp_structure=args.structure)
        if args.no_budget:
            settings = replace(settings, time_budget=float("inf"))
        controller = NMPC(robot, settings)
        controller.warm_up()
        loops.append({"N": N, "nmpc": controller, "x": case.initial_state.copy(), "cpu": [], "wall": [], "fallbacks": 0, "qp": collections.Counter()})
    substeps, dt = case.substeps, case.control_interval
    for k in range(args.calls):
        for loop in loops:
            wall, cpu = time.perf_counter(), time.thread_time()
            u = loop["nmpc"](k * dt, loop["x"])
            loop["cpu"].append(time.thread_time() - cpu)
            loop["wall"].append(time.perf_counter() - wall)
            info = loop["nmpc"].step_info()
            loop["fallbacks"] += bool(info["fallback"])
            loop["qp"][str(info["qp_status"])] += 1
            for _ in range(substeps):  # the plant: RK4 in substeps over the control interval, zero-order hold
                loop["x"] = robot.rk4_step(loop["x"], u, dt / substeps)
    medians = {}
    for loop in loops:
        cpu, wall = np.asarray(loop["cpu"]) * 1e3, np.asarray(loop["wall"]) * 1e3
        medians[loop["N"]] = float(np.median(cpu))
        print(
            f"N = {loop['N']:4d}  CPU median {np.median(cpu):7.3f} ms  p90 {np.percentile(cpu, 90):7.3f}   "
            f"wall median {np.median(wall):7.3f} ms  p90 {np.percentile(wall, 90):7.3f}   "
            f"fallbacks {loop['fallbacks']}/{args.calls}  {dict(loop['qp'])}",
            flush=True,
        )
    for a, b in ((50, 200), (200, 400)):
        if a in medians and b in medians:
            print(f"CPU median N = {b} / N = {a}: {medians[b] / medians[a]:.2f}")


if __name__ == "__main__":
    main()
