"""Condensed against sparse (multiple-shooting) QPs in one closed loop: per-call times and plan agreement.

Both controllers are called at every control step on the same measured state, in
alternating order (so that the two share the machine's load alike; ``--cpu`` times them by
the process's CPU time, which other processes disturb less); the loop applies
the condensed controller's torques. Prints, per horizon, the median call time of each
and the largest difference of their plans' torques over the run [N·m].

    python benchmarks/sparse_vs_condensed.py [--horizons 5 25 50 100] [--mode rti] [--steps 100]
"""

import argparse
import time
from dataclasses import replace

import numpy as np

from brachio import Robot
from brachio.controllers import NMPC, NMPCSettings
from brachio.scenarios import SCENARIOS
from brachio.simulate import simulate


class Twin:
    """Calls two controllers on every state, alternately first, and applies the first one's torques."""

    def __init__(self, first: NMPC, second: NMPC, clock=time.perf_counter) -> None:
        self.pair, self.times, self.gap, self.calls, self.clock = (first, second), ([], []), 0.0, 0, clock

    def reset(self, x0=None) -> None:
        for c in self.pair:
            c.reset(x0)

    def __call__(self, t, x):
        order = (0, 1) if self.calls % 2 == 0 else (1, 0)
        self.calls += 1
        for i in order:
            start = self.clock()
            self.pair[i](t, x)
            self.times[i].append(self.clock() - start)
        a, b = (c.plan for c in self.pair)
        self.gap = max(self.gap, float(np.max(np.abs(a.us - b.us))))
        return a.us[0]


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--horizons", type=int, nargs="+", default=[5, 25, 50, 100])
    parser.add_argument("--mode", default="rti")
    parser.add_argument("--steps", type=int, default=100, help="sampling intervals simulated (10 ms each)")
    parser.add_argument("--scenario", default="paper-1")
    parser.add_argument("--cpu", action="store_true", help="time by the process's CPU time (steadier on a shared machine)")
    args = parser.parse_args()
    robot = Robot()
    case = SCENARIOS[args.scenario]
    for N in args.horizons:
        base = replace(NMPCSettings.paper(), horizon=N, mode=args.mode)
        pair = [NMPC(robot, replace(base, qp_structure=s)) for s in ("condensed", "sparse")]
        for c in pair:
            c.warm_up()
        twin = Twin(*pair, clock=time.process_time if args.cpu else time.perf_counter)
        simulate(robot, case.initial_state, twin, args.steps * case.dt, dt=case.dt, control_interval=case.control_interval)
        med = [1e3 * float(np.median(t)) for t in twin.times]
        print(f"N = {N:4d} {args.mode}: condensed {med[0]:8.3f} ms  sparse {med[1]:8.3f} ms  "
              f"ratio {med[1] / med[0]:5.2f}  max |Δu| {twin.gap:.1e} N·m  ({twin.calls} calls)", flush=True)


if __name__ == "__main__":
    main()
