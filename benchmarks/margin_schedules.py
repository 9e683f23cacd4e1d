"""Pushes on `reach` under joint angle margins that change with time: which schedule keeps the limits.

Runs the push axis' runs RUNS (the sweep's own draws: same axis, level and seed) from both
starts of `reach`, with the observer and the joint angle bounds tightened by HOLD [rad]
until RELEASE [s], narrowing to the preset's 2 mrad at FOLD [s] (HOLD = 0: the preset's
constant margin, the old `reach`). Prints, per start, the outcome, the hand's final error
and speed, and how close θ2 came to its limit −π.

    python benchmarks/margin_schedules.py HOLD RELEASE FOLD RUNS      # e.g. 0.2 3.6 3.8 0,1,2,3
"""

import json
import sys

from brachio import Robot
from brachio.robustness import Case, ReachTask, robustness_axes, run_case
from brachio.robustness.margin_schedule import MarginSchedule
from brachio.robustness.robust import RobustSettings

hold, release, fold = (float(v) for v in sys.argv[1:4])
runs = [int(v) for v in sys.argv[4].split(",")]
schedule = MarginSchedule(hold, 0.0, release, fold) if hold > 0 else None
task = ReachTask(name=f"reach-hold-{hold}-{release}-{fold}", robust=RobustSettings(schedule=schedule))
pushes = robustness_axes(Robot(), task.duration)["pushes"]
passed = 0
for run in runs:
    for start in task.starts():
        case = Case(task, start, pushes.make("", float(run)), axis="pushes", level=run, value=float(run))
        row = run_case(case, budget=None)
        figures = json.loads(row["figures"])
        passed += row["success"]
        print(f"run {run:2d} {start}: {'pass' if row['success'] else 'FAIL'}  hand {1000 * row['final_error']:5.1f} mm "
              f"{row['final_speed']:.3f} m/s  max|θ| {figures['max_abs_q']:.4f} rad  {row['wall_time']:5.1f} s  {row['reason']}",
              flush=True)  # fmt: skip
print(f"{passed} of {2 * len(runs)} starts pass (hold {hold} rad, release {release} s, fold {fold} s)")
