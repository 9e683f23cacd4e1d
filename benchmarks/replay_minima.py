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


def record(path: str) -> None:
    import brachio
    from brachio.controllers import NMPC, NMPCSettings

    robot = brachio.Robot()
    x0 = np.array([-np.pi, 0.0, np.pi / 2, 0, 0, 0])
    paper = NMPCSettings.paper()
    settings = {"sqp5": paper, "rti5": replace(paper, mode="rti"), "rti50": replace(paper, horizon=50, mode="rti")}
    out = {}
    for name in CASES:
        controller = NMPC(robot, settings[name])
        controller.warm_up()
        calls = []

        class Recorder:
            def reset(self, x0=None):
                controller.reset()

            def step_info(self):
                return controller.step_info()

            def __call__(self, t, x):
                calls.append((t, x.copy()))
                return controller(t, x)

        brachio.simulate(robot, x0, Recorder(), duration=2.0)
        times = np.empty((9, len(calls)))
        for r in range(9):
            controller.reset()
            for i, (t, x) in enumerate(calls):
                start = time.thread_time()
                controller(t, x)
                times[r, i] = time.thread_time() - start
        out[name] = times.min(axis=0)
    np.savez(path, **out)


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
