"""One process: the median CPU time [ms] of a control call at N = 5 SQP, N = 5 RTI and N = 50 RTI (paper-1).

As ``alternate_old_new.py``, to alternate between two installs in one shell loop, but
each call is timed in the calling thread's CPU time (``time.thread_time``), which the
other processes on a shared machine inflate far less than the wall time:

    for i in $(seq 10); do for v in old line; do echo $v $(/work/venvs/$v/bin/python benchmarks/alternate_cpu.py); done; done
"""

from dataclasses import replace

import numpy as np

import brachio
from brachio.controllers import NMPC, NMPCSettings
from replay_minima import Recorder  # benchmarks/ is on the path of a script run from it


robot = brachio.Robot()
x0 = np.array([-np.pi, 0.0, np.pi / 2, 0, 0, 0])
paper = NMPCSettings.paper()
out = []
for settings, duration in ((paper, 5.0), (replace(paper, mode="rti"), 5.0), (replace(paper, horizon=50, mode="rti"), 4.0)):
    controller = NMPC(robot, settings)
    controller.warm_up()
    timed = Recorder(controller)
    brachio.simulate(robot, x0, timed, duration=duration)
    out.append(np.median(timed.times) * 1e3)
print(" ".join(f"{t:.4f}" for t in out))
