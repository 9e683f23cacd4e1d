"""Hostile inputs of issue 16: how long each control call takes, and what the run reports.

Usage: ``python benchmarks/hostile_inputs.py [SECONDS] [--hard] [--only=TEXT]``

Each case is a closed loop of the paper's NMPC (``NMPCSettings.paper()`` changed as the
case says) on the Table 1 robot from the paper-1 state (changed as the case says),
SECONDS simulated (default 1) after ``NMPC.warm_up()``. Per case: the call budget, the
median and largest call in wall time and in the thread's CPU time, how many calls
took more than twice the budget (wall and CPU), fallbacks, calls with an elastic QP,
the run's success and the first reason it failed. ``--hard`` runs the same cases
with ``soft_limits=False``, as the code before issue 16 did (with hard limits the
infeasible cases then take minutes a call: not advised); ``--only=TEXT`` runs the
cases whose name contains TEXT.

The table goes to ``docs/hostile-inputs.md`` by hand, with the date and the machine.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import replace

import numpy as np

from brachio import BrachioError, Robot, RobotParams, simulate
from brachio.controllers import NMPC, NMPCSettings
from brachio.params import Limits
from brachio.scenarios import SCENARIOS

X1 = SCENARIOS["paper-1"].initial_state


def _with(x, **entries):
    x = x.copy()
    for index, value in entries.items():
        x[int(index[1:])] = value
    return x


def _damped(b):
    params = RobotParams.paper()
    for i in range(3):
        params = params.replace_link(i, damping=b)
    return Robot(params)


CASES = [
    ("paper-1 as it is", {}, None, X1),
    ("θ1 = 4 rad at the start", {}, None, _with(X1, i0=4.0)),
    ("θ2 = 4 rad at the start", {}, None, _with(X1, i1=4.0)),
    ("θ̇2 = 25 rad/s at the start (v_max 20)", {}, None, _with(X1, i4=25.0)),
    ("damping 1e3 N·m·s/rad on every joint", {}, "damped", X1),
    ("v_max = 0.01 rad/s", {}, "slow", X1),
    ("N = 200", {"horizon": 200}, None, X1),
    ("prediction step 1 s (control every 1 s)", {"dt": 1.0, "control_interval": 1.0}, None, X1),
    ("θ2 = 100 rad at the start", {}, None, _with(X1, i1=100.0)),
]


class Timed:
    """An NMPC whose calls are timed in the thread's CPU time too."""

    def __init__(self, nmpc: NMPC) -> None:
        self.nmpc = nmpc
        self.cpu: list[float] = []

    def reset(self, x0):
        self.nmpc.reset(x0)

    def __call__(self, t, x):
        start = time.thread_time()
        try:
            return self.nmpc(t, x)
        finally:
            self.cpu.append(time.thread_time() - start)

    def step_info(self):
        return self.nmpc.step_info()


def run_case(name, changes, robot_kind, x0, seconds, soft=True):
    robot = {"damped": _damped(1e3), "slow": Robot(RobotParams(limits=Limits(v_max=0.01)))}.get(robot_kind, Robot())
    settings = replace(NMPCSettings.paper(), soft_limits=soft, **changes)
    nmpc = NMPC(robot, settings)
    nmpc.warm_up()
    timed = Timed(nmpc)
    duration = max(seconds, 3 * settings.control_interval)
    start = time.perf_counter()
    try:
        trajectory = simulate(robot, x0, timed, duration, dt=min(0.01, settings.dt), control_interval=settings.control_interval)
    except BrachioError as error:
        return {"case": name, "refused": f"{error}"[:90], "run_s": time.perf_counter() - start}
    wall = np.asarray(trajectory.stats["solve_time"], dtype=float)
    cpu = np.asarray(timed.cpu)
    budget = settings.budget
    return {
        "case": name,
        "budget_ms": budget * 1e3,
        "calls": len(wall),
        "wall_median_ms": float(np.median(wall) * 1e3),
        "wall_max_ms": float(np.max(wall) * 1e3),
        "cpu_max_ms": float(np.max(cpu) * 1e3),
        "over_2x_wall": int(np.sum(wall > 2 * budget)),
        "over_2x_cpu": int(np.sum(cpu > 2 * budget)),
        "fallbacks": int(np.sum(trajectory.stats["fallback"])),
        "soft_calls": int(np.sum(np.asarray(trajectory.stats.get("soft_qps", 0)) > 0)),
        "success": trajectory.success,
        "why": (trajectory.failures or [""])[0][:60],
        "run_s": time.perf_counter() - start,
    }


def main(argv):
    seconds = float(argv[1]) if len(argv) > 1 and not argv[1].startswith("-") else 1.0
    soft = "--hard" not in argv
    print(f"soft_limits={soft}, {seconds} s simulated per case, after NMPC.warm_up()")
    print(
        "| case | budget [ms] | calls | median / max call, wall [ms] | max call, CPU [ms] "
        "| calls > 2× budget (wall, CPU) | fallbacks | calls with elastic QPs | success | first reason |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    only = [a for a in argv[1:] if a.startswith("--only=")]
    for name, changes, robot_kind, x0 in CASES:
        if only and only[0][7:] not in name:
            continue
        r = run_case(name, changes, robot_kind, x0, seconds, soft)
        if "refused" in r:
            print(f"| {name} | | | | | | | | refused at the start | {r['refused']} |", flush=True)
            continue
        print(
            f"| {name} | {r['budget_ms']:.0f} | {r['calls']} | {r['wall_median_ms']:.2f} / {r['wall_max_ms']:.1f} "
            f"| {r['cpu_max_ms']:.1f} | {r['over_2x_wall']}, {r['over_2x_cpu']} | {r['fallbacks']} | {r['soft_calls']} "
            f"| {r['success']} | {r['why']} |",
            flush=True,
        )


if __name__ == "__main__":
    main(sys.argv)
