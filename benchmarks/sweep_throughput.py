"""Runs per second of a robustness sweep: a plain loop, then Dask with 1 and 2 workers.

The same short grid (torque-noise cases of a 1 s reach) is run three ways: a plain loop
of ``run_case`` in this process (with and without the forked run budget), and
``run_sweep`` on a LocalCluster of 1 and of 2 workers (cluster start-up and kernel
warm-up timed apart). The overhead per task is the Dask wall time per run minus the
plain loop's, at one worker.

    python benchmarks/sweep_throughput.py [RUNS]
"""

import sys
import tempfile
import time

from brachio.robustness.cases import Case, run_case
from brachio.robustness.departures import TorqueNoise
from brachio.robustness.engine import run_sweep, warm_up
from brachio.robustness.tasks import ReachTask

runs = int(sys.argv[1]) if len(sys.argv) > 1 else 16
task = ReachTask(duration=1.0, name="reach-1s")
cases = [Case(task, ("paper-1", "paper-2")[i % 2], TorqueNoise(1.0), seed=i, axis="bench", level=i) for i in range(runs)]
warm_up([task])
for budget in (None, 60.0):
    start = time.perf_counter()
    for case in cases:
        run_case(case, budget=budget)
    loop = (time.perf_counter() - start) / runs
    print(f"plain loop, budget {budget}: {loop * 1e3:.0f} ms per run, {1 / loop:.2f} runs/s")
for workers in (1, 2):
    with tempfile.TemporaryDirectory() as out:
        report = run_sweep(cases, out, workers=workers, progress=False)
        rows = __import__("brachio.robustness.store", fromlist=["ResultStore"]).ResultStore(out).rows()
        first = min(r["finished_at"] - r["wall_time"] for r in rows)
        last = max(r["finished_at"] for r in rows)
        rate = runs / (last - first)
        print(f"dask, {workers} worker(s): {rate:.2f} runs/s between the first start and the last end; "
              f"{report.seconds:.1f} s in all with start-up and warm-up")
        if workers == 1:
            print(f"  overhead per task against the plain loop (budgeted): {((last - first) / runs - loop) * 1e3:.0f} ms")
