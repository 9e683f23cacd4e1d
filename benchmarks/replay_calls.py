"""One process: the CPU time [ms] of a control call at N = 5 SQP, N = 5 RTI and N = 50 RTI, replayed.

Each controller records the states of a 2 s paper-1 closed loop, then answers that same
sequence of states seven times over (reset before each), each call timed in the
thread's CPU time; printed: the smallest of the seven medians. The same work in every
repetition, so that the machine's load shows as the spread, not in the minimum.
Alternate it between two installs, as ``alternate_old_new.py``:

    for i in 1 2 3 4 5; do for v in old line; do echo $v $(/work/venvs/$v/bin/python benchmarks/replay_calls.py); done; done
"""

import time
from dataclasses import replace

import numpy as np

import brachio
from brachio.controllers import NMPC, NMPCSettings


class _Recorder:
    """A controller wrapper that keeps each call's time and state."""

    def __init__(self, inner):
        self.inner, self.calls = inner, []

    def reset(self, x0=None):
        self.inner.reset()

    def step_info(self):
        return self.inner.step_info()

    def __call__(self, t, x):
        self.calls.append((t, x.copy()))
        return self.inner(t, x)


robot = brachio.Robot()
x0 = np.array([-np.pi, 0.0, np.pi / 2, 0, 0, 0])
paper = NMPCSettings.paper()
out = []
for settings in (paper, replace(paper, mode="rti"), replace(paper, horizon=50, mode="rti")):
    controller = NMPC(robot, settings)
    controller.warm_up()
    recorder = _Recorder(controller)
    brachio.simulate(robot, x0, recorder, duration=2.0)
    medians = []
    for _ in range(7):
        controller.reset()
        times = []
        for t, x in recorder.calls:
            start = time.thread_time()
            controller(t, x)
            times.append(time.thread_time() - start)
        medians.append(np.median(times))
    out.append(min(medians) * 1e3)
print(" ".join(f"{t:.4f}" for t in out))
