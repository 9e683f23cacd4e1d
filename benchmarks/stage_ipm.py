"""The interior point on Riccati factors against the Riccati active set and PIQP's sparse backend, on closed-loop QPs.

Collects the multiple-shooting QPs of a closed loop (paper-1, RTI, paper cost, no time
budget) at each horizon, then solves each by :class:`RiccatiSolver` (room for 400
active constraints), by :class:`StageIPMSolver` hard and soft, and, when ``piqp`` is
installed, by ``piqp.SparseSolver`` on the KKT form of ``benchmarks/proxsuite_sparse.py``
(hard rows; eps_abs 1e-9); prints CPU-time medians, iterations, how many each solved and
the largest |Δz| against the active set where both solved.

    python benchmarks/stage_ipm.py [--horizons 25 50 100 200 400] [--calls 10]
"""

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from brachio import Robot
from brachio.controllers import NMPC, NMPCSettings
from brachio.controllers.riccati import RiccatiSolver
from brachio.controllers.stage_ipm import StageIPMSolver
from brachio.scenarios import SCENARIOS
from brachio.simulate import simulate

sys.path.insert(0, str(Path(__file__).parent))
from proxsuite_sparse import kkt_form  # noqa: E402

try:
    import piqp
except ImportError:  # pragma: no cover - optional
    piqp = None


def _piqp(qp):
    H, g, A, b, C, l, u = kkt_form(qp)
    solver = piqp.SparseSolver()
    solver.settings.eps_abs, solver.settings.eps_rel, solver.settings.verbose = 1e-9, 0.0, False
    solver.setup(H, g, A, b, C.tocsc(), np.maximum(l, -1e30), np.minimum(u, 1e30))
    status = solver.solve()
    N, nx, nu = qp.B.shape
    x = np.asarray(solver.result.x).reshape(N, nu + nx)
    return status == piqp.Status.PIQP_SOLVED, x[:, :nu].reshape(-1)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--horizons", type=int, nargs="+", default=[25, 50, 100, 200, 400])
    parser.add_argument("--calls", type=int, default=10, help="closed-loop calls whose QPs are kept")
    args = parser.parse_args()
    robot, case = Robot(), SCENARIOS["paper-1"]
    for N in args.horizons:
        settings = replace(NMPCSettings.paper(), horizon=N, mode="rti", qp_structure="sparse", time_budget=float("inf"))
        controller = NMPC(robot, settings)
        qps = []
        solve = controller.stage_solver.solve
        controller.stage_solver.solve = lambda qp, *a: (qps.append(qp), solve(qp, *a))[1]
        simulate(robot, case.initial_state, controller, args.calls * case.control_interval, dt=case.dt, control_interval=case.control_interval)
        solvers = {"active_set": RiccatiSolver(max_active=400, fallback_max_n=0).solve, "ipm_hard": StageIPMSolver().solve, "ipm_soft": StageIPMSolver(soft=True).solve}
        for qp in qps[:1]:  # load the compiled kernels
            for f in solvers.values():
                f(qp)
        rows = {name: ([], [], []) for name in [*solvers, *(["piqp"] if piqp else [])]}
        for qp in qps:
            ref = None
            for name, f in solvers.items():
                start = time.process_time()
                result = f(qp)
                rows[name][0].append(time.process_time() - start)
                rows[name][1].append(result.iterations)
                found = result.found
                if name == "active_set":
                    ref = result.z if found else None
                rows[name][2].append(0.0 if not found or ref is None else float(np.max(np.abs(result.z - ref))))
                if not found:
                    rows[name][2][-1] = np.nan
            if piqp:
                start = time.process_time()
                found, z = _piqp(qp)
                rows["piqp"][0].append(time.process_time() - start)
                rows["piqp"][1].append(0)
                rows["piqp"][2].append(np.nan if not found else (0.0 if ref is None else float(np.max(np.abs(z - ref)))))
        for name, (times, its, gaps) in rows.items():
            solved = int(np.sum(~np.isnan(gaps)))
            gap = np.nanmax(gaps) if solved else np.nan
            print(f"N = {N:4d} {name:10s} median {1e3 * np.median(times):8.3f} ms  iterations {np.median(its):5.1f}  solved {solved}/{len(qps)}  max|dz| {gap:.1e}", flush=True)


if __name__ == "__main__":
    main()
