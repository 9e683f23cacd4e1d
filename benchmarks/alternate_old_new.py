"""One process: paper-1 closed loop twice at N = 5 (SQP, paper settings; then RTI) and N = 50 RTI for 4 s; print the median step times [ms].

Alternate it between two installs (for instance a venv of the old commit and one of
the new) in the same shell loop, and compare the pairs, as docs/speed.md does:

    for i in 1 2 3 4 5 6; do for v in old new; do echo $v $(venvs/$v/bin/python benchmarks/alternate_old_new.py); done; done
"""
import sys, numpy as np, brachio
from dataclasses import replace
from brachio.controllers import NMPC, NMPCSettings
robot = brachio.Robot()
x0 = np.array([-np.pi, 0.0, np.pi / 2, 0, 0, 0])
out = []
paper = NMPCSettings.paper()
for settings, duration in ((paper, 5.0), (replace(paper, mode="rti"), 5.0), (replace(paper, horizon=50, mode="rti"), 4.0)):
    c = NMPC(robot, settings); c.warm_up()
    times = []
    for _ in range(2 if settings.horizon == 5 else 1):
        tr = brachio.simulate(robot, x0, c, duration=duration)
        times.append(np.median(tr.stats["solve_time"]) * 1e3)
    out.append(min(times))
print(" ".join(f"{t:.4f}" for t in out))
