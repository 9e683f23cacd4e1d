"""Time the sparse path's pieces on the first QP of paper-1 (zero torques, RTI, paper cost) at each horizon.

Rollout with derivatives, StageQP build, Riccati active-set solve: CPU time of the
process, median of 6 repeats, and the active constraints found.

    python benchmarks/first_qp.py [--horizons 25 50 100 200 400]
"""

import argparse
import time
from dataclasses import replace

import numpy as np

from brachio import Robot
from brachio.controllers import NMPC, NMPCSettings
from brachio.scenarios import SCENARIOS


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--horizons", type=int, nargs="+", default=[25, 50, 100, 200, 400])
    args = parser.parse_args()
    robot, x = Robot(), SCENARIOS["paper-1"].initial_state
    for N in args.horizons:
        controller = NMPC(robot, replace(NMPCSettings.paper(), horizon=N, mode="rti", qp_structure="sparse"))
        problem, times = controller.problem, {"rollout": [], "stages": [], "solve": []}
        for repeat in range(7):  # the first loads the compiled kernels
            t0 = time.process_time()
            data = problem.rollout(x, np.zeros((N, 2)), derivatives=True)
            t1 = time.process_time()
            qp = problem.linearize_stages(data)
            t2 = time.process_time()
            result = controller.stage_solver.solve(qp)
            t3 = time.process_time()
            if repeat:
                for key, dt in zip(times, (t1 - t0, t2 - t1, t3 - t2)):
                    times[key].append(dt)
        cells = "  ".join(f"{key} {1e3 * np.median(v):7.3f} ms" for key, v in times.items())
        print(f"N = {N:4d}: {cells}  active {result.extras.get('active')}  ({result.extras.get('method')})", flush=True)


if __name__ == "__main__":
    main()
