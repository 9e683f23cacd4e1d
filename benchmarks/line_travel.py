"""Travel benchmark: line-regular, line-irregular seeds 0-9, and random robots on their own lines.

Run: ``python benchmarks/line_travel.py [--seeds 10] [--robots 3] [--spheres 10] [--set FIELD=VALUE,...] [--json FILE]``
(or split it: ``--seeds 5`` and ``--no-regular --first-seed 5 --seeds 5``); ``--set`` changes
``BrachiateSettings`` fields from their defaults (``none``, ``true``, ``false``, numbers). Prints one
row per run (catches, misses, consecutive catches, distance, cot, fallbacks, the calls'
CPU median, p99 and largest, the largest angle and whether every limit was kept) and
writes the figures as JSON (with the calls by phase and the CPU spent on the next
swing's plan). The figures and the date are in docs/line.md.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import platform
import time
from dataclasses import replace
from datetime import datetime, timezone

import numpy as np

import brachio.line_runs as line_runs
from brachio import RobotParams
from brachio.controllers.brachiate import BrachiateSettings
from brachio.line import Gripper, Line
from brachio.line_runs import GRASPS, LineRun, line_run, run_line, travel_duration


def set_settings(text: str) -> dict:
    """Make ``FIELD=VALUE,...`` the defaults of the gait layer's settings in the line runs; the fields set."""

    def value(item: str):
        if item in ("true", "false"):
            return item == "true"
        if item == "none":
            return None
        try:
            return int(item)
        except ValueError:
            return float(item)

    changes = {key: value(item) for key, item in (pair.split("=") for pair in text.split(",") if pair)}
    if changes:
        line_runs.BrachiateSettings = functools.partial(BrachiateSettings, **changes)
    return changes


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


def _percentiles(times: np.ndarray) -> tuple[float | None, float | None, float | None]:
    """Median, 99th percentile and largest of ``times`` [s], in [ms] (None when empty)."""
    if times.size == 0:
        return None, None, None
    return tuple(float(v) * 1e3 for v in (np.median(times), np.percentile(times, 99), times.max()))


def measure(run: LineRun) -> dict:
    """One run's summary, with its control calls' wall and CPU times by phase.

    ``track`` is a call of the shrinking-horizon NMPC during a swing, ``plan`` the first
    call of a swing, ``call`` every call that solves (plan, track, extension and open-loop calls,
    which refine the next swing's plan) but the run's first plan, made at rest before
    the robot moves (``first_plan_cpu_ms``). CPU time is the calling thread's
    (``step_info()["cpu_time"]``): on this shared machine other jobs stretch wall time.
    """
    start = time.perf_counter()
    trajectory, summary = run_line(run)
    stats = trajectory.stats
    phase, wall = stats.get("phase"), stats.get("solve_time")
    cpu = np.asarray(stats["cpu_time"], dtype=float) if "cpu_time" in stats else np.full(wall.shape, np.nan)
    solving = np.isin(phase, ("plan", "track", "extend", "open_loop"))
    first = int(np.argmax(solving))  # the run's first plan, made at rest before the robot moves
    summary["first_plan_cpu_ms"] = float(cpu[first] * 1e3)
    solving[first] = False
    masks = {"track": phase == "track", "plan": (phase == "plan") & solving, "extend": phase == "extend",
             "open_loop": phase == "open_loop", "recover": phase == "recover", "call": solving | (phase == "recover")}  # fmt: skip
    summary.pop("swings")
    summary.update(name=run.name, wall_s=time.perf_counter() - start)
    for name, mask in masks.items():
        for clock, times in (("", wall), ("cpu_", cpu)):
            median, p99, largest = _percentiles(times[mask])
            summary.update({f"{name}_{clock}median_ms": median, f"{name}_{clock}p99_ms": p99, f"{name}_{clock}max_ms": largest})
    ahead = np.asarray(stats["ahead_cpu_time"], dtype=float) if "ahead_cpu_time" in stats else np.full(wall.shape, np.nan)
    ahead_median, ahead_p99, ahead_max = _percentiles(ahead[masks["call"] & np.isfinite(ahead)])
    summary.update(ahead_cpu_median_ms=ahead_median, ahead_cpu_p99_ms=ahead_p99, ahead_cpu_max_ms=ahead_max)
    summary["calls"] = {name: int(mask.sum()) for name, mask in masks.items()}
    summary.update(
        max_torque=float(np.abs(trajectory.u).max()),
        max_speed=float(np.abs(trajectory.v).max()),
        max_angle=float(np.abs(trajectory.q).max()),
    )
    limits = run.params.limits
    summary["limits_kept"] = bool(
        summary["max_torque"] <= limits.tau_max + 1e-9 and summary["max_speed"] <= limits.v_max and summary["max_angle"] <= limits.q_max
    )
    return summary


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10, help="line-irregular seeds from --first-seed")
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--no-regular", action="store_true", help="skip line-regular")
    parser.add_argument("--robots", type=int, default=3)
    parser.add_argument("--spheres", type=int, default=0, help="line-sphere and line-spheres seeds 0..N-1 (issue: 10)")
    parser.add_argument("--first-sphere", type=int, default=0, help="line-spheres seeds from this one (line-sphere only from 0)")
    parser.add_argument("--set", default="", help="BrachiateSettings fields, FIELD=VALUE,...")
    parser.add_argument("--json", default="line_travel.json")
    args = parser.parse_args()
    changes = set_settings(args.set)
    runs = [] if args.no_regular else [line_run("line-regular")]
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    runs += [replace(line_run("line-irregular", seed=s), name=f"line-irregular-{s}") for s in seeds]
    runs += [random_robot_run(s) for s in range(args.robots)]
    if args.spheres:
        runs += [line_run("line-sphere")] if args.first_sphere == 0 else []
        spheres = range(args.first_sphere, args.first_sphere + args.spheres)
        runs += [replace(line_run("line-spheres", seed=s), name=f"line-spheres-{s}") for s in spheres]
    rows = []
    print(f"{'run':24s} catches misses consec  dist[m]   cot  fallbacks  call CPU med/p99/max [ms]  wall med/p99 [ms]  max|θ| limits  clearance [m]")
    for run in runs:
        r = measure(run)
        rows.append(r)
        print(
            f"{r['name']:24s} {r['catches']:7d} {r['misses']:6d} {r['consecutive_catches']:6d} {r['distance']:8.2f} "
            f"{r['cot']:5.3f} {r['fallbacks']:9d} {r['call_cpu_median_ms'] or 0:9.1f}/{r['call_cpu_p99_ms'] or 0:5.1f}/{r['call_cpu_max_ms'] or 0:6.0f} "
            f"{r['call_median_ms'] or 0:9.1f}/{r['call_p99_ms'] or 0:6.1f}  {r['max_angle']:6.2f} {str(r['limits_kept']):6s} "
            f"{r.get('min_clearance', float('inf')):.4f}",
            flush=True,
        )
    meta = {"date": datetime.now(timezone.utc).isoformat(timespec="seconds"), "machine": platform.platform(),
            "load_average": os.getloadavg(), "settings": changes}  # fmt: skip
    with open(args.json, "w") as file:
        json.dump({"meta": meta, "runs": rows}, file, indent=2)
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
