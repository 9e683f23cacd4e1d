"""The ``brachio`` command: ``simulate``, ``reproduce``, ``bench`` and ``view``.

Each subcommand calls the public API exactly as a user would; the maths and the
defaults live in the library, not here.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Sequence

import numpy as np

from .params import RobotParams
from .robot import Robot
from .scenarios import SCENARIOS
from .simulate import simulate
from .trajectory import Trajectory


def _robot(args: argparse.Namespace) -> Robot:
    params = RobotParams.from_toml(args.robot) if args.robot else RobotParams.paper()
    return Robot(params)


def summarize(trajectory: Trajectory) -> dict:
    """Scalars that say how a run went (the ``summary.json`` of ``brachio simulate``)."""
    fallbacks = int(len(trajectory.failed_steps))
    solve_time = trajectory.stats.get("solve_time", np.zeros(0))
    return {
        "final_ee": trajectory.ee[-1].tolist(),
        "final_ee_speed": float(np.linalg.norm(trajectory.ee_vel[-1])),
        "max_abs_u": float(np.max(np.abs(trajectory.u))) if trajectory.u.size else 0.0,
        "max_abs_v": float(np.max(np.abs(trajectory.v))),
        "max_abs_q": float(np.max(np.abs(trajectory.q))),
        "fallbacks": fallbacks,
        "median_step_ms": float(np.median(solve_time) * 1e3) if len(solve_time) else 0.0,
        "success": trajectory.success,
        "status": trajectory.status,
    }


def cmd_simulate(args: argparse.Namespace) -> int:
    from brachio.controllers import ZeroTorque

    scenario = SCENARIOS[args.scenario]
    robot = _robot(args)
    trajectory = simulate(
        robot,
        scenario.initial_state,
        ZeroTorque(robot.nu),
        scenario.duration,
        dt=scenario.dt,
        control_interval=scenario.control_interval,
        substeps=scenario.substeps,
    )
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    trajectory.save(out / "trajectory.npz")
    summary = summarize(trajectory)
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    print(f"{scenario.name}: {scenario.description}")
    print("   t [s]    x [m]    y [m]")
    for k in range(0, len(trajectory.t), 50):
        print(f"{trajectory.t[k]:8.2f} {trajectory.ee[k, 0]:8.3f} {trajectory.ee[k, 1]:8.3f}")
    print(f"wrote {out / 'trajectory.npz'} and {out / 'summary.json'}")
    show(trajectory, args, robot, target=getattr(scenario, "target", None))
    return 0


# Watching runs (brachio.viz): --viz / --html options and the `view` command ----------


def add_viz_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--viz``, ``--html FILE`` and ``--speed`` to a subcommand that makes a run."""
    parser.add_argument(
        "--viz", action="store_true",
        help="play the run in a live Meshcat viewer (starts a server on 127.0.0.1)",
    )
    parser.add_argument(
        "--html", metavar="FILE", help="write the run as one standalone HTML animation"
    )
    parser.add_argument(
        "--speed", type=float, default=1.0, help="playback rate of --viz (default: 1, real time)"
    )


def show(
    trajectory: Trajectory,
    args: argparse.Namespace,
    robot: Robot | None = None,
    target: Sequence[float] | None = None,
) -> None:
    """Write ``--html`` and play ``--viz`` as asked; nothing starts a server without --viz.

    A viewer that cannot start is reported on stderr and the run goes on.
    """
    if getattr(args, "html", None):
        from brachio.viz.viewer import export_html

        print(f"wrote {export_html(trajectory, args.html, robot, target=target)}")
    if not getattr(args, "viz", False):
        return
    from brachio.viz.viewer import ViewerError, play

    interactive = sys.stdin.isatty()
    viewer = None
    try:
        viewer = play(trajectory, robot, args.speed, target=target, wait=interactive)
        if interactive:
            input("brachio: replay it from the viewer's Animations panel; Enter closes it ")
    except ViewerError as error:
        print(f"brachio: {error}\nbrachio: going on without the viewer", file=sys.stderr)
    except (KeyboardInterrupt, EOFError):
        print("\nbrachio: viewer closed", file=sys.stderr)
    finally:
        if viewer is not None:
            viewer.close()


def cmd_view(args: argparse.Namespace) -> int:
    """``brachio view FILE.npz [--html FILE]``: replay a saved trajectory."""
    trajectory = Trajectory.load(args.trajectory)
    robot = _robot(args)
    if not args.html:
        args.viz = True
    show(trajectory, args, robot)
    return 0


def add_view_command(sub: argparse._SubParsersAction) -> None:
    """Register ``brachio view``."""
    p = sub.add_parser(
        "view", help="replay a saved trajectory live in Meshcat, or --html to write it"
    )
    p.add_argument("trajectory", metavar="FILE.npz", help="a trajectory written by simulate")
    p.add_argument("--robot", metavar="FILE.toml", help="robot parameters (default: Table 1)")
    add_viz_options(p)
    p.set_defaults(func=cmd_view)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="brachio", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("simulate", help="run a scenario in closed loop")
    p.add_argument("scenario", choices=sorted(SCENARIOS))
    p.add_argument("--robot", metavar="FILE.toml", help="robot parameters (default: Table 1)")
    p.add_argument("--out", default="out", metavar="DIR", help="output folder (default: out)")
    add_viz_options(p)
    p.set_defaults(func=cmd_simulate)
    add_view_command(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except ValueError as error:  # bad input: one clear line, no traceback
        print(f"brachio: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
