"""Run a sphere scenario to its end and write its figures and summary into docs/line/.

Run from the repository: ``python benchmarks/sphere_figures.py line-sphere`` or
``python benchmarks/sphere_figures.py line-spheres --seed 0`` (``--trajectory FILE.npz`` draws a saved
run of it instead). Writes
``docs/line/NAME_{distance,energy,hands,clearance}.png`` and ``docs/line/NAME.json``
(the summary, the date and the machine); the clearance is measured at every plant step
(RK4 substep), replayed by ``brachio.plant_steps``.
"""

import argparse
import json
import platform
import time
from datetime import datetime, timezone

from brachio.collision import plant_clearance
from brachio.line_runs import line_run, run_line, summarize_run
from brachio.trajectory import Trajectory
from brachio.viz.line_plots import plot_clearance, save_line_figures
from brachio.viz.plots import _save


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", choices=["line-sphere", "line-spheres"])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="docs/line")
    parser.add_argument("--trajectory", metavar="FILE.npz", help="draw a saved run of the scenario instead of running it")
    args = parser.parse_args()
    name = args.scenario + (f"-{args.seed}" if args.scenario == "line-spheres" else "")
    run = line_run(args.scenario, seed=args.seed)
    start = time.perf_counter()
    if args.trajectory:
        trajectory = Trajectory.load(args.trajectory)
        summary, wall = summarize_run(run, trajectory), None
    else:
        trajectory, summary = run_line(run)
        wall = time.perf_counter() - start
    for path in save_line_figures(trajectory, summary["swings"], args.out, name):
        print(f"wrote {path}")
    times, clearance = plant_clearance(trajectory, run.params, run.line)  # every RK4 substep
    print(f"wrote {_save(plot_clearance(times, clearance, run.margin), f'{args.out}/{name}_clearance.png')}")
    summary.pop("swings")
    summary.update(success=trajectory.success, failures=trajectory.failures, wall_s=wall)
    meta = {"date": datetime.now(timezone.utc).isoformat(timespec="seconds"), "machine": platform.platform()}
    with open(f"{args.out}/{name}.json", "w") as file:
        json.dump({"meta": meta, "summary": summary}, file, indent=2)
    print(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()
