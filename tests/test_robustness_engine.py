"""Sweeps on Dask distributed (brachio.robustness.engine): a real scheduler and two workers.

The cluster is started as a user would, with the ``dask scheduler`` and ``dask worker``
commands, bound to 127.0.0.1; one worker is killed in the middle of a sweep.
"""

import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from brachio.robustness.cases import Case
from brachio.robustness.departures import Delay, TorqueNoise
from brachio.robustness.engine import run_sweep
from brachio.robustness.store import ResultStore
from brachio.robustness.tasks import ReachTask

DASK = str(Path(sys.executable).with_name("dask"))
TASK = ReachTask(duration=0.6, name="reach-engine-test")  # a short reach: the test is about the engine


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _start(*args):
    return subprocess.Popen([DASK, *args], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)


@pytest.fixture(scope="module")
def cluster():
    """A scheduler and two single-threaded workers without nannies (a killed worker stays dead)."""
    from distributed import Client

    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    processes = [_start("scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard")]
    try:
        workers = [
            _start("worker", address, "--host", "127.0.0.1", "--nthreads", "1", "--no-nanny", "--no-dashboard")
            for _ in range(2)
        ]
        processes += workers
        deadline = time.monotonic() + 120
        while True:
            try:
                with Client(address, timeout=5) as client:
                    client.wait_for_workers(2, timeout=60)
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(1)
        yield address, workers
    finally:
        for process in reversed(processes):
            if process.poll() is None:
                os.killpg(process.pid, signal.SIGTERM)
        for process in processes:
            try:
                process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(process.pid, signal.SIGKILL)
                process.wait()


def _cases(n):
    return [
        Case(TASK, start, TorqueNoise(0.5) if level % 2 else Delay(0.01 * level), seed=0, axis="t",
             level=level, value=float(level))
        for level in range(n)
        for start in ("paper-1", "paper-2")
    ]  # fmt: skip


def test_a_sweep_survives_a_killed_worker_and_resumes(cluster, tmp_path):
    """Kill a worker mid-sweep: its runs are rerun elsewhere, every case ends in the results
    once, and running the same sweep again finds nothing left to do."""
    address, workers = cluster
    cases = _cases(5)
    done = []

    def progress(n, total, failed):
        done.append(n)

    killer_done = threading.Event()

    def kill_after_first_run():
        while not done and time.monotonic() < deadline:
            time.sleep(0.05)
        workers[1].kill()  # SIGKILL: no goodbye to the scheduler
        killer_done.set()

    deadline = time.monotonic() + 300
    killer = threading.Thread(target=kill_after_first_run, daemon=True)
    killer.start()
    report = run_sweep(cases, tmp_path, scheduler=address, progress=progress, budget=120)
    killer.join(timeout=5)
    assert killer_done.is_set() and workers[1].poll() is not None
    assert report.complete and report.lost == 0 and report.ran == len(cases)
    rows = ResultStore(tmp_path).rows()
    assert sorted(r["case_id"] for r in rows) == sorted(c.case_id for c in cases)
    assert all(r["task"] == "reach-engine-test" for r in rows)
    again = run_sweep(cases, tmp_path, scheduler=address, progress=False)
    assert again.skipped == len(cases) and again.ran == 0
