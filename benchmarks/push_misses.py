"""Where the line's push runs miss: each run's pulses and misses, for ``line``, ``line-gait`` or a variant.

Rebuilds the push axis' own cases (``brachio sweep robustness --task TASK --axes pushes
--pushes N`` makes the same ones) and runs the chosen runs in this process. Per run and
task it prints the catches in a row, the first time over the speed limit, and each miss
(time [s], time since the last catch [s], grasp, hand speed [m/s]) with the pulses
within 2σ of the second before it (centre t0 [s], width σ [s], amplitude [N·m, or N for
the body's push], the joint or ``body``). ``--gains NAME:FIELD=VALUE,...`` registers a
line task NAME behind ``LINE_GAINS`` with those fields replaced (``docs/robustness.md``).

    python benchmarks/push_misses.py --runs 2,4,7,16,18,19 --pushes 20
    python benchmarks/push_misses.py --runs $(seq -s, 0 19) --tasks no-act --gains no-act:actuator=False
    python benchmarks/push_misses.py --runs 2,4,7,16,18,19 --tasks cancel --gains cancel:offset=0.5,cancel=True
"""

import argparse
import ast
import dataclasses

import numpy as np

from brachio.line_metrics import summarize_travel
from brachio.robustness.axes import robustness_axes
from brachio.robustness.campaign import robustness_cases
from brachio.robustness.cases import _nominal
from brachio.robustness.line_task import LINE_GAINS, LineTask
from brachio.robustness.tasks import get_task, register_task


def pulses_of(disturbance) -> list[tuple[float, float, float, str]]:
    """(t0, σ, amplitude, where) of every pulse of a PulseTrain, by time."""
    rows = [(p.time, p.width, p.amplitude, f"joint {j + 1}") for j, ps in enumerate(disturbance.joint_pulses) for p in ps]
    rows += [(p.time, p.width, p.amplitude, "body") for p in disturbance.body_pulses]
    return sorted(rows)


def _near(pulses: list, time: float, before: float) -> str:
    """The pulses within 2σ of [time - before, time], as text."""
    near = [p for p in pulses if time - before <= p[0] + 2 * p[1] and p[0] - 2 * p[1] <= time]
    return "; ".join(f"{t0:.2f}s σ{w:.3f} {a:+.1f} {where}" for t0, w, a, where in near) or "none"


def run(task_name: str, case) -> tuple[dict, list, list, float | None]:
    task = get_task(task_name)
    robot = _nominal(case.robot)
    controller = task.controller(robot, case.preset or task.preset)
    world = case.departure.apply(robot, controller, case.rng(), task.dt)
    trajectory = task.run(world.plant.copy() if world.plant is robot else world.plant, world.controller,
                          task.starts()[case.start], world.disturbance)  # fmt: skip
    over = np.flatnonzero(np.any(np.abs(trajectory.v) > robot.v_max, axis=1))
    first_over = float(trajectory.t[over[0]]) if over.size else None
    return summarize_travel(trajectory, robot.params), trajectory.events, pulses_of(world.disturbance), first_over


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", default="2,16,18,19", help="comma-separated run indices")
    parser.add_argument("--pushes", type=int, default=20, help="runs of the axis (the cases do not depend on it)")
    parser.add_argument("--tasks", default="line,line-gait")
    parser.add_argument("--gains", action="append", default=[],
                        help="NAME:FIELD=VALUE,... a line task behind LINE_GAINS with those fields replaced, e.g. no-act:actuator=False")
    parser.add_argument("--before", type=float, default=1.0, help="pulses ending this long before a miss [s]")
    args = parser.parse_args()
    for text in args.gains:
        name, fields = text.split(":", 1)
        changes = {k: ast.literal_eval(v) for k, v in (f.split("=") for f in fields.split(","))}  # numbers, booleans
        register_task(LineTask(name=name, observer=dataclasses.replace(LINE_GAINS, **changes)))
    for name in args.tasks.split(","):
        task = get_task(name)
        axes = robustness_axes(_nominal(None), task.duration, push_runs=args.pushes)
        cases = robustness_cases(name, {"pushes": axes["pushes"]})
        for index in (int(i) for i in args.runs.split(",")):
            summary, events, pulses, first_over = run(name, cases[index])
            misses = [e for e in events if e["kind"] == "miss"]
            over = "" if first_over is None else f", over the speed limit from t={first_over:.2f}s"
            print(f"{name} run {index}: {summary['consecutive_catches']} in a row, "
                  f"{summary['catches']} caught / {summary['misses']} missed, {summary['fallbacks']} fallbacks{over}")  # fmt: skip
            if misses or first_over is not None:
                print("   pulses:", _near(pulses, 1e9, 2e9))
            if first_over is not None:
                print("   over the speed limit; pulses near: " + _near(pulses, first_over, args.before))
            last_catch = 0.0
            for e in events:
                if e["kind"] == "catch":
                    last_catch = e["time"]
                    continue
                e = dict(e, since=e["time"] - last_catch)
                print(f"   miss t={e['time']:.2f}s ({e['since']:.2f}s after the last catch) grasp {e['grasp']} "
                      f"speed {e['hand_speed']:.3f} m/s; pulses near: " + _near(pulses, e["time"], args.before))


if __name__ == "__main__":
    main()
