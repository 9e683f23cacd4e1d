"""``brachio simulate line-regular | line-irregular --seed S | line-sphere | line-spheres --seed S | line --line FILE.toml``."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Callable

from .io import check_output_dir, write_text
from .line import load_toml
from .line_runs import line_run, run_line
from .params import RobotParams
from .robot import Robot


def simulate_line(args: argparse.Namespace, show: Callable, check_viz_options: Callable) -> bool:
    """Travel a line scenario; write trajectory.npz and summary.json, print the summary.

    The output folder and the viewer's options are checked before the run.

    Returns:
        Whether the run succeeded (``summary.json``'s ``success``).
    """
    params = RobotParams.from_toml(args.robot) if args.robot else RobotParams.paper()
    line = gripper = None
    if args.line:
        line, gripper = load_toml(args.line)
    run = line_run(args.scenario, seed=args.seed, params=params, line=line, gripper=gripper, duration=args.duration)
    name = args.scenario + (f"-{args.seed}" if args.scenario in ("line-irregular", "line-spheres") else "")
    out = check_output_dir(args.out or str(Path("out") / name), "--out")
    check_viz_options(args)
    trajectory, summary = run_line(run)
    summary["success"], summary["failures"] = trajectory.success, trajectory.failures
    trajectory.save(out / "trajectory.npz")
    brief = {key: value for key, value in summary.items() if key != "swings"}
    write_text(out / "summary.json", json.dumps(brief, indent=2) + "\n")
    print(f"{run.name}: {run.line.count} grasps over {run.line.length:.2f} m")
    for key, value in brief.items():
        print(f"  {key:20s} {value:.4g}" if isinstance(value, float) else f"  {key:20s} {value}")
    print(f"wrote {out / 'trajectory.npz'} and {out / 'summary.json'}")
    show(trajectory, args, Robot(params), line=run.line)
    return bool(summary["success"])
