"""Run a grid of cases on Dask distributed, writing each finished run as it arrives.

By default :func:`run_sweep` starts a ``LocalCluster`` on this machine, one worker
process per core, each with one thread and bound to 127.0.0.1; with ``scheduler``
(``tcp://HOST:PORT``) it joins an existing cluster instead. Before the first task a
worker plugin (:class:`WarmKernels`) loads the compiled kernels by running one short
closed loop, so no task pays the numba start-up.

Nothing is lost: each finished run is written to the :class:`ResultStore` as it
arrives, and cases already there are skipped, so rerunning the same sweep resumes it.
A worker that dies mid-task has its tasks rerun elsewhere by the scheduler. Ctrl-C
cancels what is left and leaves the store readable (and compacted).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from os import PathLike
from typing import Any, Callable, Sequence

import numpy as np
from distributed import WorkerPlugin

from .cases import RUN_BUDGET, Case, run_case
from .store import ResultStore


class WarmKernels(WorkerPlugin):
    """Worker plugin: one short closed loop of each task's default preset, at the worker's start."""

    name = "brachio-warm-kernels"

    def __init__(self, tasks: Sequence[Any] = ("reach",)) -> None:
        self.tasks = tuple(tasks)

    def setup(self, worker: Any) -> None:
        warm_up(self.tasks)


def warm_up(tasks: Sequence[Any] = ("reach",)) -> float:
    """Warm each task (names or tasks) up on the nominal robot (:meth:`Task.warm_up`); the time [s]."""
    from .cases import _nominal
    from .tasks import get_task

    start = time.perf_counter()
    robot = _nominal(None)
    for name in tasks:
        get_task(name).warm_up(robot)
    return time.perf_counter() - start


@dataclass
class SweepReport:
    """What a call of :func:`run_sweep` did.

    Attributes:
        total: Cases in the grid.
        skipped: Cases already in the store (resumed).
        ran: Cases run by this call.
        failed: Of those, runs whose task test failed.
        lost: Cases whose task Dask gave up on (its workers kept dying); a rerun
            resumes them.
        interrupted: The call was stopped (Ctrl-C) before the end.
        seconds: Wall time of the call [s].
        workers: Number of workers the scheduler had at the start.
    """

    total: int
    skipped: int
    ran: int = 0
    failed: int = 0
    lost: int = 0
    interrupted: bool = False
    seconds: float = math.nan
    workers: int = 0

    @property
    def complete(self) -> bool:
        """Every case of the grid is in the store."""
        return self.skipped + self.ran == self.total


def _cluster(scheduler: str | None, workers: int | None):
    """A Dask client: on ``scheduler``, or on a new LocalCluster of ``workers`` processes."""
    import os

    from distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler), None
    n = workers or os.cpu_count() or 1
    cluster = LocalCluster(
        n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
        dashboard_address=None, silence_logs=40,
    )  # fmt: skip
    return Client(cluster), cluster


def run_sweep(
    cases: Sequence[Case],
    out_dir: str | PathLike,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool | Callable[[int, int, int], None] = True,
    warm_tasks: Sequence[Any] | None = None,
    budget: float | None = RUN_BUDGET,
) -> SweepReport:
    """Run every case not yet in ``out_dir``'s store on Dask, writing each row as it finishes.

    Args:
        cases: The grid (duplicates, by ``case_id``, run once).
        out_dir: Output folder; its ``results.parquet`` is read first and resumed.
        scheduler: Address of an existing scheduler; None starts a LocalCluster.
        workers: Worker processes of the LocalCluster (default: one per core).
        progress: True for a tqdm bar (runs done, failures, time left), False for
            none, or ``progress(done, total, failed)`` called after each run.
        warm_tasks: Tasks whose kernels the workers warm up (default: those of the grid).
        budget: Wall-time budget of a run [s] (:func:`~brachio.robustness.cases.run_case`).

    Returns:
        The :class:`SweepReport`; the rows are in ``ResultStore(out_dir)``.
    """
    from distributed import as_completed

    start = time.perf_counter()
    store = ResultStore(out_dir)
    done = store.done()
    unique = {case.case_id: case for case in cases}
    todo = [case for key, case in unique.items() if key not in done]
    report = SweepReport(total=len(unique), skipped=len(unique) - len(todo))
    bar = _Progress(progress, report)
    if not todo:
        bar.close()
        report.seconds = time.perf_counter() - start
        return report
    client, cluster = _cluster(scheduler, workers)
    futures = []
    try:
        tasks = {repr(case.task): case.task for case in todo}
        client.register_plugin(WarmKernels(warm_tasks or list(tasks.values())))
        report.workers = len(client.scheduler_info()["workers"])
        futures = client.map(run_case, todo, budget=budget, key=[f"brachio-run-{case.case_id}" for case in todo], pure=False)
        for future in as_completed(futures):
            try:
                row = future.result()
            except Exception:  # not the run's failure (run_case never raises): a worker died too often
                report.lost += 1
                continue
            store.write(row)
            future.release()
            report.ran += 1
            report.failed += not row["success"]
            bar.update()
    except KeyboardInterrupt:
        report.interrupted = True
        client.cancel(futures)
    finally:
        bar.close()
        store.compact()
        client.close()
        if cluster is not None:
            cluster.close()
        report.seconds = time.perf_counter() - start
    return report


class _Progress:
    """A tqdm bar of runs done (with failures and the time left), or the caller's callback."""

    def __init__(self, progress: bool | Callable[[int, int, int], None], report: SweepReport) -> None:
        self.report = report
        self.callback = progress if callable(progress) else None
        self.bar = None
        if progress is True:
            from tqdm import tqdm

            self.bar = tqdm(total=report.total, initial=report.skipped, unit="run", desc="sweep")

    def update(self) -> None:
        report = self.report
        if self.bar is not None:
            self.bar.update(1)
            self.bar.set_postfix(failed=report.failed, refresh=False)
        if self.callback is not None:
            self.callback(report.skipped + report.ran, report.total, report.failed)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


__all__ = ["SweepReport", "WarmKernels", "run_sweep", "warm_up"]
