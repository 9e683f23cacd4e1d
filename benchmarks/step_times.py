"""Median control-call times [ms] of the closed loops that speed is judged on, for the brachio that is importable.

paper-1 with the paper's settings (N = 5, SQP), the same in RTI mode, and 200 steps at
N = 50 in RTI mode; kernels loaded first (``NMPC.warm_up``). Prints one JSON line,
labelled with the first argument. To compare two versions, alternate processes of each
in the same loop (see ``docs/qp-solvers.md``):

    python benchmarks/step_times.py LABEL
"""

import json
import sys
from dataclasses import replace

import numpy as np

from brachio.controllers import NMPC, NMPCSettings
from brachio.experiments import run_scenario
from brachio.robot import Robot
from brachio.scenarios import SCENARIOS

robot, paper, case = Robot(), NMPCSettings.paper(), SCENARIOS["paper-1"]
cases = {
    "paper": (case, paper),
    "paper_rti": (case, replace(paper, mode="rti")),
    "n50": (replace(case, iterations=200), replace(paper, horizon=50, mode="rti")),
}
for _, settings in cases.values():
    NMPC(robot, settings).warm_up()
medians = {name: float(np.median(run_scenario(c, s, robot).stats["solve_time"])) * 1e3 for name, (c, s) in cases.items()}
print(sys.argv[1] if len(sys.argv) > 1 else "this", json.dumps(medians))
