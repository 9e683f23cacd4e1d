"""Closed loops of paper-1 (RTI, paper cost) at long horizons on a QP structure: call times, fallbacks, soft QPs, QP statuses,
and how the run ends (the hand's final and least distance to the target, the largest excess over a limit).

    python benchmarks/long_horizon_loop.py [--horizons 50 200 400] [--samples 200] [--structure sparse] [--no-budget]
"""

import argparse
import collections
from dataclasses import replace

import numpy as np

from brachio import Robot
from brachio.controllers import NMPC, NMPCSettings
from brachio.experiments import run_scenario, summarize
from brachio.scenarios import SCENARIOS


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--horizons", type=int, nargs="+", default=[50, 200, 400])
    parser.add_argument("--samples", type=int, default=200, help="plant samples of the run (a call every two)")
    parser.add_argument("--structure", default="sparse", choices=["condensed", "sparse", "auto"])
    parser.add_argument("--no-budget", action="store_true", help="time_budget = inf: every QP is started")
    args = parser.parse_args()
    robot = Robot()
    case = replace(SCENARIOS["paper-1"], iterations=args.samples)
    for N in args.horizons:
        settings = replace(NMPCSettings.paper(), horizon=N, mode="rti", qp_structure=args.structure)
        if args.no_budget:
            settings = replace(settings, time_budget=float("inf"))
        NMPC(robot, settings).warm_up()
        trajectory = run_scenario(case, settings, robot)
        stats, summary = trajectory.stats, summarize(trajectory, settings.target)
        times = np.asarray(stats["solve_time"]) * 1e3
        statuses = dict(collections.Counter(str(s) for s in stats["qp_status"]))
        print(
            f"N = {N:4d} median {np.median(times):8.3f} ms  p90 {np.percentile(times, 90):8.2f} ms  "
            f"fallbacks {int(np.sum(stats['fallback']))}/{times.size}  soft QPs {int(np.sum(stats['soft_qps']))}  {statuses}  "
            f"hand to target: final {summary['final_ee_error']:.4f} m, least {summary['min_ee_error']:.4f} m, "
            f"largest excess over a limit {max(summary['limit_violation'].values(), default=0.0):.3g}",
            flush=True,
        )


if __name__ == "__main__":
    main()
