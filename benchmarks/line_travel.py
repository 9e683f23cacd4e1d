"""Travel benchmark: line-regular, line-irregular seeds 0-9, and random robots on their own lines.

Run: ``python benchmarks/line_travel.py [--seeds 10] [--robots 3] [--spheres 10] [--json FILE]`` (or split
it: ``--seeds 5`` and ``--no-regular --first-seed 5 --seeds 5``). Prints one
row per run (catches, misses, consecutive catches, distance, cot, fallbacks, the tracking
calls' median and p99 times) and writes the figures as JSON. The figures and the date are
in docs/line.md.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from dataclasses import replace
from datetime import datetime, timezone

import numpy as np

from brachio import RobotParams
from brachio.line import Gripper, Line
from brachio.line_runs import GRASPS, LineRun, line_run, run_line, travel_duration


def random_robot(seed: int) -> RobotParams:
    """Table 1 with masses ×U(0.7, 1.3) and lengths ×U(0.8, 1.2), link by link (so unequal arms)."""
    rng = np.random.default_rng(1000 + seed)
    params = RobotParams.paper()
    for i, link in enumerate(params.links):
        params = params.replace_link(i, mass=link.mass * rng.uniform(0.7, 1.3), length=link.length * rng.uniform(0.8, 1.2))
    return params


def random_robot_run(seed: int) -> LineRun:
    """A random robot on an irregular line of spacings in [0.5, 1.7] × its shorter arm."""
    params = random_robot(seed)
    arm = min(params.links[0].length, params.links[1].length)
    line = Line.irregular(seed, GRASPS, low=0.5 * arm, high=1.7 * arm)
    return LineRun(f"robot-{seed}", params, line, Gripper(), travel_duration(line))


def measure(run: LineRun) -> dict:
    start = time.perf_counter()
    trajectory, summary = run_line(run)
    phase, solve = trajectory.stats.get("phase"), trajectory.stats.get("solve_time")
    track = solve[phase == "track"] if phase is not None else np.zeros(0)
    plan = solve[phase == "plan"] if phase is not None else np.zeros(0)
    summary.pop("swings")
    summary.update(
        name=run.name,
        wall_s=time.perf_counter() - start,
        track_median_ms=float(np.median(track) * 1e3) if track.size else None,
        track_p99_ms=float(np.percentile(track, 99) * 1e3) if track.size else None,
        plan_median_ms=float(np.median(plan) * 1e3) if plan.size else None,
        max_torque=float(np.abs(trajectory.u).max()),
        max_speed=float(np.abs(trajectory.v).max()),
        max_angle=float(np.abs(trajectory.q).max()),
    )
    return summary


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10, help="line-irregular seeds from --first-seed")
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--no-regular", action="store_true", help="skip line-regular")
    parser.add_argument("--robots", type=int, default=3)
    parser.add_argument("--spheres", type=int, default=0, help="line-sphere and line-spheres seeds 0..N-1 (issue: 10)")
    parser.add_argument("--json", default="line_travel.json")
    args = parser.parse_args()
    runs = [] if args.no_regular else [line_run("line-regular")]
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    runs += [replace(line_run("line-irregular", seed=s), name=f"line-irregular-{s}") for s in seeds]
    runs += [random_robot_run(s) for s in range(args.robots)]
    if args.spheres:
        runs += [line_run("line-sphere")]
        runs += [replace(line_run("line-spheres", seed=s), name=f"line-spheres-{s}") for s in range(args.spheres)]
    rows = []
    print(f"{'run':24s} catches misses consec  dist[m]   cot  fallbacks track med/p99 [ms]  plan med [ms]  clearance [m]")
    for run in runs:
        r = measure(run)
        rows.append(r)
        print(
            f"{r['name']:24s} {r['catches']:7d} {r['misses']:6d} {r['consecutive_catches']:6d} {r['distance']:8.2f} "
            f"{r['cot']:5.3f} {r['fallbacks']:9d} {r['track_median_ms'] or 0:8.1f}/{r['track_p99_ms'] or 0:6.1f} "
            f"{r['plan_median_ms'] or 0:10.0f}  {r.get('min_clearance', float('inf')):.4f}",
            flush=True,
        )
    meta = {"date": datetime.now(timezone.utc).isoformat(timespec="seconds"), "machine": platform.platform()}
    with open(args.json, "w") as file:
        json.dump({"meta": meta, "runs": rows}, file, indent=2)
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
