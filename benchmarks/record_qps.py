"""Record every QP the NMPC solves in the closed loops of paper-1, paper-2 and N = 50 (RTI).

Registers a backend, ``"recording"``, that solves as the default chain does and keeps
each QP (the registry at work: one class, one line), runs the three closed loops with
it, and writes one ``.npz`` per loop, the QPs' arrays stacked along a first axis
(``H`` (k, n, n), ``g``, ``C``, ``l``, ``u``, ``lb``, ``ub``). The recordings are
generated, not committed (``out/`` is ignored); ``benchmarks/compare_qp_solvers.py``
reads them.

    python benchmarks/record_qps.py [OUT_DIR]        # default out/qps
"""

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from brachio.controllers import NMPCSettings, solvers
from brachio.controllers.solvers import ChainSolver
from brachio.experiments import run_scenario
from brachio.scenarios import SCENARIOS

FIELDS = ("H", "g", "C", "l", "u", "lb", "ub")
RECORDED: list = []


class Recording(ChainSolver):
    """The default chain, keeping a copy of each QP it is given."""

    def solve(self, qp, warm=None):
        RECORDED.append({name: np.array(getattr(qp, name)) for name in FIELDS})
        return super().solve(qp, warm)


solvers.register("recording", Recording)
out = Path(sys.argv[1] if len(sys.argv) > 1 else "out/qps")
out.mkdir(parents=True, exist_ok=True)
paper = replace(NMPCSettings.paper(), qp_solver="recording")
cases = {
    "paper-1": (SCENARIOS["paper-1"], paper),
    "paper-2": (SCENARIOS["paper-2"], paper),
    "n50": (replace(SCENARIOS["paper-1"], iterations=200), replace(paper, horizon=50, mode="rti")),
}
for name, (scenario, settings) in cases.items():
    RECORDED.clear()
    run_scenario(scenario, settings)
    stacked = {field: np.stack([qp[field] for qp in RECORDED]) for field in FIELDS}
    np.savez_compressed(out / f"{name}.npz", **stacked)
    print(f"{name}: {len(RECORDED)} QPs of {stacked['g'].shape[1]} variables and {stacked['C'].shape[1]} rows -> {out / name}.npz")
