"""The ``brachio`` command: ``simulate``, ``reproduce``, ``bench`` and ``view``.

Each subcommand calls the public API exactly as a user would; the maths and the
defaults live in the library, not here.

Exit status: 0 when the command did what it was asked and every run succeeded
(:attr:`brachio.Trajectory.success`), :data:`EXIT_RUN_FAILED` (1) when it ran but a
run failed (diverged, fell back too often, or broke a limit; the reasons are
printed), :data:`EXIT_BAD_INPUT` (2) when an input was refused (one line on stderr
naming the file, the field and the value), 130 on Ctrl-C.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any, Sequence


from . import compile_ahead
from .compile_notice import compile_notice
from .params import RobotParams
from .robot import Robot
from .line_runs import LINE_SCENARIOS
from .scenarios import SCENARIOS
from .controllers.nmpc import PRESETS, NMPCSettings
from .controllers.condensing import linearization
from .trajectory import Trajectory
from .exceptions import BrachioError, ParamsError
from .io import check_output_dir, check_output_file, write_text
from .robot_record import robot_from_record
from .experiments import path_table, reproduce, run_scenario, summarize, summary_markdown

EXIT_OK = 0
EXIT_RUN_FAILED = 1
"""Exit status of a command whose run (or one of whose runs) failed."""
EXIT_BAD_INPUT = 2
"""Exit status of a command whose input was refused (argparse's own usage errors too)."""


def _robot(args: argparse.Namespace) -> Robot:
    params = RobotParams.from_toml(args.robot) if args.robot else RobotParams.paper()
    return Robot(params)


def cmd_simulate(args: argparse.Namespace) -> int:
    """``brachio simulate SCENARIO``: the NMPC in closed loop; trajectory.npz, summary.json."""
    if args.scenario in LINE_SCENARIOS:
        from .line_cli import simulate_line

        return EXIT_OK if simulate_line(args, show, check_viz_options) else EXIT_RUN_FAILED
    scenario = SCENARIOS[args.scenario]
    settings = NMPCSettings.preset(args.preset)
    robot = _robot(args)
    out = check_output_dir(args.out or _default_out(args), "--out")  # before the run, not after
    check_viz_options(args)
    trajectory = run_scenario(scenario, settings, robot)
    trajectory.save(out / "trajectory.npz")
    summary = summarize(trajectory, settings.target)
    write_text(out / "summary.json", json.dumps(summary, indent=2) + "\n")
    print(f"{scenario.name}: {scenario.description}; preset {args.preset!r}, target {settings.target}")
    print(path_table(trajectory))
    print(summary_markdown({scenario.name: summary}), end="")
    print(f"wrote {out / 'trajectory.npz'} and {out / 'summary.json'}")
    print(_status_line(scenario.name, summary))
    show(trajectory, args, robot, target=settings.target)
    return EXIT_OK if summary["success"] else EXIT_RUN_FAILED


def _default_out(args: argparse.Namespace) -> str:
    """``out/SCENARIO[-PRESET][-ROBOT]``: a folder of its own for each kind of run, so none overwrites another."""
    name = args.scenario
    if args.preset != "paper":
        name += f"-{args.preset}"
    if args.robot:
        name += f"-{Path(args.robot).stem}"
    return str(Path("out") / name)


def _status_line(name: str, summary: dict) -> str:
    """``NAME: success``, or ``NAME: FAILED: reason; reason``."""
    if summary["success"]:
        return f"{name}: success"
    return f"{name}: FAILED: " + "; ".join(summary["failures"])


def cmd_reproduce(args: argparse.Namespace) -> int:
    """``brachio reproduce --out DIR``: both paper runs, figures 4–10 and a summary table."""
    check_output_dir(args.out, "--out")
    result = reproduce(args.out, progress=not args.quiet)
    print(result["table"], end="")
    for path in result["figures"]:
        print(f"wrote {path}")
    print(f"wrote {Path(args.out) / 'summary.md'} and {Path(args.out) / 'summary.json'}")
    for name, summary in result["summaries"].items():
        print(_status_line(name, summary))
    ok = all(summary["success"] for summary in result["summaries"].values())
    return EXIT_OK if ok else EXIT_RUN_FAILED


def cmd_bench(args: argparse.Namespace) -> int:
    """``brachio bench [--json FILE]``: controller step times and a whole paper run's wall time."""
    from .bench import HORIZONS, bench

    if args.json:
        check_output_file(args.json, "--json")  # before the bench, not after
    result = bench(repeats=args.repeats, paper_rti=True, proxsuite_only=True)
    print(f"machine: {result['machine']}")
    cases = (
        ("paper", "paper settings (N = 5, SQP)"),
        ("paper_proxsuite_only", "  same, every QP by ProxSuite"),
        ("paper_rti", "paper settings, RTI"),
        ("n50", "N = 50, RTI"),
        ("n50_proxsuite_only", "  same, every QP by ProxSuite"),
        ("n50_condensed", "  same, condensed QPs"),
        ("n50_sparse", "  same, sparse QPs (alternated)"),
        *((f"n{N}", f"N = {N}, RTI") for N in HORIZONS),
    )
    for name, label in cases:
        r = result[name]
        print(f"{label:30s} median {r['median_ms']:7.3f} ms   p99 {r['p99_ms']:7.3f} ms")
    print(f"{'whole paper run (500 steps)':30s} {result['paper_run_s']:7.3f} s")
    if args.json:
        write_text(args.json, json.dumps(result, indent=2) + "\n")
        print(f"wrote {args.json}")
    return 0


# Watching runs (brachio.viz): --viz / --html options and the `view` command ----------


def add_viz_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--viz``, ``--html FILE``, ``--speed`` and ``--collisions`` to a subcommand that makes a run."""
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
    parser.add_argument(
        "--collisions", action="store_true", help="with --viz or --html, also draw the links' collision capsules"
    )


def check_viz_options(args: argparse.Namespace) -> None:
    """Refuse a bad ``--speed`` or an ``--html`` path that cannot be written, before any run.

    Raises:
        ParamsError: Naming the option and its value.
    """
    speed = getattr(args, "speed", 1.0)
    if not (math.isfinite(speed) and speed > 0):
        raise ParamsError("--speed", speed, "must be a positive, finite playback rate")
    if getattr(args, "html", None):
        check_output_file(args.html, "--html")


def show(
    trajectory: Trajectory,
    args: argparse.Namespace,
    robot: Robot | None = None,
    target: Sequence[float] | None = None,
    line: Any = None,
) -> None:
    """Write ``--html`` and play ``--viz`` as asked; nothing starts a server without --viz.

    ``line``: the :class:`brachio.Line` of a travel run, drawn with its grasps and spheres.

    A viewer that cannot start is reported on stderr and the run goes on.
    """
    if getattr(args, "html", None):
        from brachio.viz.playback import export_html

        collisions = getattr(args, "collisions", False)
        print(f"wrote {export_html(trajectory, args.html, robot, target=target, line=line, collisions=collisions)}")
    if not getattr(args, "viz", False):
        return
    from brachio.viz.shutdown import closing_on_signals
    from brachio.viz.playback import play
    from brachio.viz.viewer import ViewerError

    interactive = sys.stdin.isatty()
    viewer = None
    try:
        with closing_on_signals():  # SIGTERM, SIGHUP close the server as Ctrl-C does
            viewer = play(trajectory, robot, args.speed, target=target, wait=interactive, line=line,
                          collisions=getattr(args, "collisions", False))  # fmt: skip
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
    """``brachio view FILE.npz [--html FILE]``: replay a saved trajectory, on the robot that ran."""
    check_viz_options(args)
    trajectory = Trajectory.load(args.trajectory)
    if args.robot:
        robot = _robot(args)
    elif "robot" in trajectory.meta:
        robot = robot_from_record(trajectory.meta["robot"], f"{args.trajectory}: meta.robot")
    else:
        print(
            f"brachio: {args.trajectory} does not record its robot (an older file): drawing the "
            "Table 1 robot; pass --robot FILE.toml if another one ran",
            file=sys.stderr,
        )
        robot = Robot()
    if not args.html:
        args.viz = True
    show(trajectory, args, robot)
    return EXIT_OK


def add_view_command(sub: argparse._SubParsersAction) -> None:
    """Register ``brachio view``."""
    p = sub.add_parser(
        "view", help="replay a saved trajectory live in Meshcat, or --html to write it"
    )
    p.add_argument("trajectory", metavar="FILE.npz", help="a trajectory written by simulate")
    p.add_argument("--robot", metavar="FILE.toml", help="robot parameters (default: the one the file records)")
    add_viz_options(p)
    p.set_defaults(func=cmd_view)


def cmd_sweep(args: argparse.Namespace) -> int:
    """``brachio sweep robustness --task reach --out DIR``: the six robustness scores, on Dask."""
    from .robustness import sweep_robustness

    robot = RobotParams.from_toml(args.robot) if args.robot else None
    result = sweep_robustness(
        args.out, task=args.task, preset=args.preset or "", axes=args.axes, scheduler=args.scheduler,
        workers=args.workers, progress=not args.quiet, robot=robot, levels=args.levels,
        noise_seeds=args.seeds, push_runs=args.pushes, budget=args.budget,
    )  # fmt: skip
    report = result["report"]
    print(result["table"], end="")
    state = "interrupted: rerun the same command to resume" if report.interrupted else "done"
    print(f"{report.ran} runs in {report.seconds:.1f} s ({report.skipped} already there, {report.failed} failed); {state}")
    for name in ("results.parquet", "scores.json", "summary.json", "scores.md"):
        print(f"wrote {Path(args.out) / name}")
    for path in result["figures"]:
        print(f"wrote {path}")
    return 130 if report.interrupted else 0


def add_sweep_command(sub: argparse._SubParsersAction) -> None:
    """Register ``brachio sweep robustness``."""
    p = sub.add_parser("sweep", help="campaigns of many runs on Dask")
    kinds = p.add_subparsers(dest="kind", required=True)
    p = kinds.add_parser("robustness", help="the six robustness scores of a task's controller")
    p.add_argument("--task", default="reach", help="task to score (default: reach)")
    p.add_argument("--preset", help="controller preset (default: the task's)")
    p.add_argument("--axes", help="comma-separated axes (default: all six)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="tcp://HOST:PORT of a Dask scheduler (default: a LocalCluster)")
    p.add_argument("--workers", type=int, help="LocalCluster worker processes (default: one per core)")
    p.add_argument("--robot", metavar="FILE.toml", help="nominal robot (default: Table 1)")
    p.add_argument("--levels", type=int, default=21, help="levels per axis (default: 21)")
    p.add_argument("--seeds", type=int, default=10, help="seeds per noise level (default: 10)")
    p.add_argument("--pushes", type=int, default=50, help="runs of the push axis (default: 50)")
    p.add_argument("--budget", type=float, default=60.0, help="wall-time budget of a run [s], over it a failure (default: 60)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (resumed if it holds results)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_sweep)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="brachio", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("simulate", help="run a scenario in closed loop")
    p.add_argument("scenario", choices=sorted(SCENARIOS) + list(LINE_SCENARIOS))
    p.add_argument("--preset", default="paper", choices=PRESETS, help="NMPC settings (default: paper)")
    p.add_argument("--robot", metavar="FILE.toml", help="robot parameters (default: Table 1)")
    p.add_argument(
        "--out", metavar="DIR", help="output folder (default: out/SCENARIO[-PRESET][-ROBOT], one per kind of run)"
    )
    p.add_argument("--line", metavar="FILE.toml", help="line and gripper of the 'line' scenario")
    p.add_argument("--seed", type=int, default=0, help="seed of line-irregular's spacings (default: 0)")
    p.add_argument("--duration", type=float, help="simulated time of a line scenario [s]")
    add_viz_options(p)
    p.set_defaults(func=cmd_simulate)
    p = sub.add_parser("reproduce", help="the paper's two runs, its figures 4-10 and a summary")
    p.add_argument("--out", default="out/reproduce", metavar="DIR", help="output folder (default: out/reproduce)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_reproduce)
    p = sub.add_parser("bench", help="time the controller")
    p.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    p.add_argument("--repeats", type=int, default=3, help="runs per case, step times pooled (default: 3)")
    p.set_defaults(func=cmd_bench)
    add_view_command(sub)
    add_sweep_command(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        compile_ahead.start(linearization)  # a first run only: the condensing compiled beside the rest
        with compile_notice():
            return args.func(args)
    except (BrachioError, ValueError, OSError) as error:  # bad input or a file: one clear line
        print(f"brachio: error: {_one_line(error)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("\nbrachio: interrupted", file=sys.stderr)
        return 130


def _one_line(error: BaseException) -> str:
    """The error's message on one line (a file's own errors can span several)."""
    text = " ".join(str(error).split())
    return text or type(error).__name__


if __name__ == "__main__":
    sys.exit(main())
