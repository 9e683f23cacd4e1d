"""Runs per second of a robustness sweep: a plain loop, then Dask with 1 and 2 workers.

The same short grid (nominal cases of a 1 s reach, distinct seeds; noisy cases would
time the NMPC's elastic QPs, 0.35-0.9 s each, rather than the engine) is run three ways: a plain loop
of ``run_case`` in this process (no run budget: a run forked from this plain process,
after the warm-up, ran for its whole 60 s budget, where the same run forked from a Dask
worker took 0.6 s; not understood, see docs/robustness.md), and
``run_sweep`` on a LocalCluster of 1 and of 2 workers (cluster start-up and kernel
warm-up timed apart). The overhead per task is the Dask wall time per run minus the
plain loop's, at one worker.

    python benchmarks/sweep_throughput.py [RUNS]
"""

import sys
import tempfile
import time

from brachio.robustness.cases import Case, run_case
from brachio.robustness.departures import Nominal
from brachio.robustness.engine import run_sweep, warm_up
from brachio.robustness.tasks import ReachTask


def main() -> None:
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 16
    task = ReachTask(duration=1.0, name="reach-1s")
    cases = [Case(task, ("paper-1", "paper-2")[i % 2], Nominal(), seed=i, axis="bench", level=i) for i in range(runs)]
    warm_up([task])
    start = time.perf_counter()
    for case in cases:
        run_case(case, budget=None)
    loop = (time.perf_counter() - start) / runs
    print(f"plain loop: {loop * 1e3:.0f} ms per run, {1 / loop:.2f} runs/s", flush=True)
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as out:
            report = run_sweep(cases, out, workers=workers, progress=False)
            rows = __import__("brachio.robustness.store", fromlist=["ResultStore"]).ResultStore(out).rows()
            first = min(r["finished_at"] - r["wall_time"] for r in rows)
            last = max(r["finished_at"] for r in rows)
            rate = runs / (last - first)
            print(f"dask, {workers} worker(s): {rate:.2f} runs/s between the first start and the last end; "
                  f"{report.seconds:.1f} s in all with start-up and warm-up", flush=True)
            if workers == 1:
                print(f"  overhead per task against the plain loop (Dask, the row's write and the run's fork): {((last - first) / runs - loop) * 1e3:.0f} ms", flush=True)


if __name__ == "__main__":  # the LocalCluster's workers are spawned: they import this file
    main()
