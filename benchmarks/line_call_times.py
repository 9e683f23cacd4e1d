"""One process: the CPU time per control call [ms] of a line run's first seconds (median, p99, largest).

For old/new comparisons on a shared machine, alternate two checkouts in one shell loop
(each run is reproducible, so both make the same calls every time; CPU time is the
calling thread's, ``step_info()["cpu_time"]``):

    for i in 1 2 3; do for v in old new; do echo $v $(PYTHONPATH=... python benchmarks/line_call_times.py 8); done; done

Args: duration [s] (default 8), then the run (``line-regular``, ``S`` for line-irregular seed S,
``robot-R``). Every call but the run's first plan (made at rest) counts, recovery calls included.
"""

from __future__ import annotations

import sys
from dataclasses import replace

import numpy as np

from brachio.line_runs import line_run, run_line
from line_travel import random_robot_run  # benchmarks/ is on the path of a script run from it


def main() -> None:
    duration = float(sys.argv[1]) if len(sys.argv) > 1 else 8.0
    name = sys.argv[2] if len(sys.argv) > 2 else "line-regular"
    if name.startswith("robot-"):
        run = random_robot_run(int(name.split("-")[1]))
    elif name == "line-regular":
        run = line_run(name)
    else:
        run = line_run("line-irregular", seed=int(name))
    trajectory, _ = run_line(replace(run, duration=duration))
    cpu, phase = np.asarray(trajectory.stats["cpu_time"], float), np.asarray(trajectory.stats["phase"])
    calls = np.isin(phase, ("plan", "track", "extend", "open_loop", "recover"))
    calls[np.argmax(calls)] = False  # the run's first plan, at rest
    times = cpu[calls] * 1e3
    print(f"{np.median(times):.2f} {np.percentile(times, 99):.2f} {times.max():.1f} calls {times.size}")


if __name__ == "__main__":
    main()
