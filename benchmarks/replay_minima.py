"""Per-call CPU time of the same recorded calls in two installs: each call's minimum over nine replays.

Each controller (N = 5 SQP with the paper's settings, N = 5 RTI, N = 50 RTI) records the
states of a 2 s paper-1 closed loop, then answers that sequence nine times (reset before
each); every call keeps the smallest of its nine thread CPU times, which the load of a
shared machine inflates least. ``record FILE`` writes them; ``compare OLD NEW`` prints the
medians and the median per-call ratio. Run both with raised priority, one after the
other, so that other jobs interfere least:

    nice -n -10 /work/venvs/old/bin/python benchmarks/replay_minima.py record /tmp/old.npz
    nice -n -10 python benchmarks/replay_minima.py record /tmp/new.npz
    python benchmarks/replay_minima.py compare /tmp/old.npz /tmp/new.npz
"""

import sys
import time
from dataclasses import replace

import numpy as np

CASES = ("sqp5", "rti5", "rti50")


class Recorder:
    """A controller wrapper that keeps each call's time and state ``(t, x)`` and its thread CPU time [s]."""

    def __init__(self, inner):
        self.inner, self.calls, self.times = inner, [], []

    def reset(self, x0=None):
        self.inner.reset()

    def step_info(self):
        return self.inner.step_info()

    def __call__(self, t, x):
        self.calls.append((t, x.copy()))
        start = time.thread_time()
        u = self.inner(t, x)
        self.times.append(time.thread_time() - start)
        return u


def settings_of(name: str):
    """The NMPC settings of a case of :data:`CASES`: the paper's, its RTI, N = 50 RTI."""
    from brachio.controllers import NMPCSettings

    paper = NMPCSettings.paper()
    return {"sqp5": paper, "rti5": replace(paper, mode="rti"), "rti50": replace(paper, horizon=50, mode="rti")}[name]


def replay_times(name: str, repeats: int) -> np.ndarray:
    """Thread CPU time [s] of each call of a 2 s paper-1 closed loop of case ``name``, replayed ``repeats`` times: (repeats, calls)."""
    import brachio
    from brachio.controllers import NMPC

    robot = brachio.Robot()
    controller = NMPC(robot, settings_of(name))
    controller.warm_up()
    recorder = Recorder(controller)
    brachio.simulate(robot, np.array([-np.pi, 0.0, np.pi / 2, 0, 0, 0]), recorder, duration=2.0)
    times = np.empty((repeats, len(recorder.calls)))
    for r in range(repeats):
        controller.reset()
        for i, (t, x) in enumerate(recorder.calls):
            start = time.thread_time()
            controller(t, x)
            times[r, i] = time.thread_time() - start
    return times


def record(path: str) -> None:
    np.savez(path, **{name: replay_times(name, 9).min(axis=0) for name in CASES})


def compare(old: str, new: str) -> None:
    a, b = np.load(old), np.load(new)
    for name in CASES:
        x, y = a[name] * 1e6, b[name] * 1e6
        print(f"{name:6s} old {np.median(x):7.1f} µs  new {np.median(y):7.1f} µs  per-call ratio new/old: median {np.median(y / x):.3f}")


if __name__ == "__main__":
    if sys.argv[1] == "record":
        record(sys.argv[2])
    else:
        compare(sys.argv[2], sys.argv[3])
