"""Replay one line run and read its control calls: where a swing failed, and why.

    python benchmarks/line_replay.py RUN OUT.npz            # run it, save the trajectory, print the summary and events
    python benchmarks/line_replay.py RUN OUT.npz T0 T1      # ... and every call between T0 and T1 [s]
    python benchmarks/line_replay.py --load OUT.npz T0 T1   # read a saved run only

RUN is ``line-regular``, ``S`` (line-irregular seed S), ``robot-R`` (benchmarks/line_travel.py's
random robots), ``line-sphere`` or ``spheres-S`` (line-spheres seed S). ``OVR="field=value,..."`` sets BrachiateSettings fields (``none``, ``true``,
``false``, numbers). Each call's line: time, the grasp held, phase, status, the state
(θ [rad], θ̇ [rad/s]), its QPs, its CPU time and the part spent on the next swing's plan [ms].
Runs are reproducible (``real_time=False``), so a replay is the benchmark's run.
"""

from __future__ import annotations

import os
import sys
from dataclasses import replace

import numpy as np

import brachio.line_runs as line_runs
from brachio.trajectory import Trajectory
from line_travel import random_robot_run, set_settings  # benchmarks/ is on the path of a script run from it


def run(name: str, out: str) -> Trajectory:
    """Run ``name`` with the OVR settings, save it to ``out`` and print its summary and events."""
    set_settings(os.environ.get("OVR", ""))
    if name.startswith("robot-"):
        line_run = random_robot_run(int(name.split("-")[1]))
    elif name in ("line-regular", "line-sphere"):
        line_run = line_runs.line_run(name)
    elif name.startswith("spheres-"):
        seed = int(name.split("-")[1])
        line_run = replace(line_runs.line_run("line-spheres", seed=seed), name=f"line-spheres-{seed}")
    else:
        line_run = replace(line_runs.line_run("line-irregular", seed=int(name)), name=f"line-irregular-{name}")
    trajectory, summary = line_runs.run_line(line_run)
    trajectory.save(out)
    print({key: summary[key] for key in ("catches", "misses", "consecutive_catches", "cot", "fallbacks", "min_clearance") if key in summary})
    for event in trajectory.events:
        print({k: round(float(v), 3) if k in ("time", "hand_speed", "energy_lost") else v for k, v in event.items()})
    return trajectory


def calls(trajectory: Trajectory, t0: float, t1: float) -> None:
    """Print each control call between ``t0`` and ``t1`` [s] (module docstring)."""
    stats = trajectory.stats
    phase, status = np.asarray(stats["phase"]).astype(str), np.asarray(stats["status"]).astype(str)
    cpu = np.asarray(stats["cpu_time"], dtype=float) * 1e3
    ahead = np.asarray(stats.get("ahead_cpu_time", np.full(cpu.shape, np.nan)), dtype=float) * 1e3
    qps = np.asarray(stats.get("qps", np.full(cpu.shape, np.nan)), dtype=float)
    samples = np.round(trajectory.control_t / trajectory.meta["dt"]).astype(int)
    print(f"call CPU median / p99 [ms]: {np.median(cpu[1:]):.1f} / {np.percentile(cpu[1:], 99):.1f}")
    for i in np.flatnonzero((trajectory.control_t >= t0) & (trajectory.control_t <= t1)):
        k = samples[i]
        print(f"{trajectory.control_t[i]:6.2f} g{trajectory.grasp[k]:2d} {phase[i]:9s} {status[i][:60]:60s} "
              f"q={np.round(trajectory.q[k], 2)} v={np.round(trajectory.v[k], 1)} qps={qps[i]:.0f} cpu={cpu[i]:.0f} ahead={ahead[i]:.0f}")  # fmt: skip


def main() -> None:
    args = sys.argv[1:]
    if args[0] == "--load":
        trajectory = Trajectory.load(args[1])
    else:
        trajectory = run(args[0], args[1])
    if len(args) >= 4:
        calls(trajectory, float(args[2]), float(args[3]))


if __name__ == "__main__":
    main()
