"""ProxSuite's sparse backend against the Riccati active-set method on the NMPC's multiple-shooting QPs.

Collects the QPs of a closed loop (RTI, paper cost, paper-1) at each horizon, then
solves each by ``proxsuite.proxqp.sparse`` on the multiple-shooting KKT system
(variables (u_j, x_{j+1}) per stage, the dynamics as equalities, rows and the torque
box as inequalities) and by :class:`RiccatiSolver`, alternately; prints the median
times (CPU time of the process: steadier on a shared machine) and the largest
difference of the torque steps.

    python benchmarks/proxsuite_sparse.py [--horizons 25 50 100 200] [--qps 20]
"""

import argparse
import time
from dataclasses import replace

import numpy as np
import scipy.sparse as sp
from brachio.controllers.solvers.proxsuite import proxqp  # the build brachio solves with (its plain one)

from brachio import Robot
from brachio.controllers import NMPC, NMPCSettings
from brachio.controllers.riccati import RiccatiSolver
from brachio.scenarios import SCENARIOS
from brachio.simulate import simulate


def kkt_form(qp):
    """(H, g, A, b, C, l, u) of the StageQP over v = (u_0, x_1, u_1, x_2, ...), sparse CSC."""
    N, nx, nu = qp.B.shape
    m = qp.l.shape[1]
    s = nx + nu
    H = sp.block_diag([np.block([[qp.R[j], qp.M[j]], [qp.M[j].T, qp.Q[j]]]) for j in range(N)], format="csc")
    g = np.concatenate([np.concatenate([qp.r[j], qp.q[j]]) for j in range(N)])
    rows, cols, vals = [], [], []

    def put(r0, c0, block):
        i, k = np.nonzero(block)
        rows.extend(r0 + i), cols.extend(c0 + k), vals.extend(block[i, k])

    for j in range(N):  # x_{j+1} − A_j x_j − B_j u_j = 0
        put(j * nx, j * s + nu, np.eye(nx))
        put(j * nx, j * s, -qp.B[j])
        if j:
            put(j * nx, (j - 1) * s + nu, -qp.A[j])
    A = sp.csc_matrix((vals, (rows, cols)), shape=(N * nx, N * s))
    rows, cols, vals = [], [], []
    for j in range(N):
        put(j * (m + nu), j * s, np.vstack([qp.Cu[j], np.eye(nu)]))
        put(j * (m + nu), j * s + nu, np.vstack([qp.Cx[j], np.zeros((nu, nx))]))
    C = sp.csc_matrix((vals, (rows, cols)), shape=(N * (m + nu), N * s))
    l = np.concatenate([np.concatenate([qp.l[j], qp.lb[j]]) for j in range(N)])
    u = np.concatenate([np.concatenate([qp.u[j], qp.ub[j]]) for j in range(N)])
    return H, g, A, np.zeros(N * nx), C, np.clip(l, -1e20, 1e20), np.clip(u, -1e20, 1e20)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--horizons", type=int, nargs="+", default=[25, 50, 100, 200])
    parser.add_argument("--qps", type=int, default=20, help="closed-loop calls whose QPs are kept")
    args = parser.parse_args()
    robot = Robot()
    case = SCENARIOS["paper-1"]
    for N in args.horizons:
        controller = NMPC(robot, replace(NMPCSettings.paper(), horizon=N, mode="rti", qp_structure="sparse"))
        qps = []
        solve = controller.stage_solver.solve
        controller.stage_solver.solve = lambda qp, *a: (qps.append(qp), solve(qp, *a))[1]
        simulate(robot, case.initial_state, controller, 2 * args.qps * case.dt, dt=case.dt, control_interval=case.control_interval)
        riccati = RiccatiSolver()
        times, gap = ([], []), 0.0
        for qp in qps:
            H, g, A, b, C, l, u = kkt_form(qp)
            start = time.process_time()
            solver = proxqp.sparse.QP(H.shape[0], A.shape[0], C.shape[0])
            solver.settings.eps_abs, solver.settings.eps_rel, solver.settings.verbose = 1e-9, 0.0, False
            solver.init(H, g, A, b, C, l, u)
            solver.solve()
            times[0].append(time.process_time() - start)
            start = time.process_time()
            result = riccati.solve(qp)
            times[1].append(time.process_time() - start)
            z = np.asarray(solver.results.x).reshape(N, -1)[:, : qp.B.shape[2]].reshape(-1)
            gap = max(gap, float(np.max(np.abs(z - result.z))))
        med = [1e3 * float(np.median(t)) for t in times]
        print(f"N = {N:4d}: proxsuite.sparse {med[0]:8.3f} ms  riccati active set {med[1]:7.3f} ms  max |Δz| {gap:.1e}", flush=True)


if __name__ == "__main__":
    main()
