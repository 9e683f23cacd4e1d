"""Time the QP backends on the QPs recorded from the closed loops, against ProxSuite.

Reads the recordings of ``benchmarks/record_qps.py`` and solves every QP by each
backend: ``proxsuite`` (the reference), the default ``chain``, the hand-written dual
active-set method alone (``active_set``), DAQP (``daqp``: the backend, a
``daqp.solve`` per QP; ``daqp_model``: one reused ``daqp.Model`` updated per QP;
``daqp_presolved``: the backend on the rows that can be active) and
quadprog (its Goldfarb–Idnani code, through the adapter below). Each QP is solved ``REPEATS`` times by
each, the backends taking turns in a rotating order, so that the load of the machine
falls on all of them alike; a QP's time is its fastest repeat. Prints, per loop and
backend: failures (not found, or a KKT residual above 1e-6), the median, p99 and total
time per QP [µs], and the largest distance of z to ProxSuite's and to the hand-written
method's.

    python benchmarks/compare_qp_solvers.py [QP_DIR] [REPEATS]     # default out/qps 5
"""

import sys
import time
from pathlib import Path

import numpy as np
import daqp
import quadprog

from brachio.controllers.qp import QP, QPResult
from brachio.controllers.solvers import make_solver
from brachio.controllers.solvers.base import QPSolver
from brachio.controllers.solvers.daqp import DAQPSolver
from brachio.controllers.solvers.proxsuite import _needed_rows

FIELDS = ("H", "g", "C", "l", "u", "lb", "ub")


class QuadprogSolver(QPSolver):
    """quadprog's ``solve_qp`` (min ½zᵀGz − aᵀz s.t. Cᵀz ≥ b): each finite bound a ≥ row."""

    name = "quadprog"

    def solve(self, qp, warm=None):
        n = qp.n
        rows = [(qp.C, qp.l, 1.0), (qp.C, qp.u, -1.0), (np.eye(n), qp.lb, 1.0), (np.eye(n), qp.ub, -1.0)]
        normals, bounds, index = [], [], []
        for k, (matrix, bound, sign) in enumerate(rows):
            finite = np.flatnonzero(np.isfinite(bound))
            normals.append(sign * matrix[finite])
            bounds.append(sign * bound[finite])
            index.append((k, finite))
        try:
            z, _, _, iterations, lam, _ = quadprog.solve_qp(qp.H, -qp.g, np.vstack(normals).T, np.concatenate(bounds))
        except ValueError as error:
            return QPResult(qp, False, status=f"error: {error}")
        w, w_box, start = np.zeros(qp.n_in), np.zeros(n), 0
        for (k, finite), sign in zip(index, (-1.0, 1.0, -1.0, 1.0)):
            target = w if k < 2 else w_box
            target[finite] += sign * lam[start : start + finite.size]
            start += finite.size
        return QPResult(qp, True, z=z, w=w, w_box=w_box, iterations=int(iterations[0]), status="solved")


class DAQPModelSolver(QPSolver):
    """DAQP through one reused ``daqp.Model`` (``update`` of H, f, A and the bounds, then ``solve``): rows and bounds only."""

    name = "daqp_model"

    def __init__(self):
        super().__init__()
        self._model, self._shape = daqp.Model(), None

    def solve(self, qp, warm=None):
        upper = np.minimum(np.r_[qp.ub, qp.u], 1e30)
        lower = np.maximum(np.r_[qp.lb, qp.l], -1e30)
        if self._shape != qp.C.shape:
            self._model.setup(qp.H, qp.g, qp.C, upper, lower, np.zeros(upper.size, dtype=np.int32))
            self._shape = qp.C.shape
        else:
            self._model.update(H=qp.H, f=qp.g, A=qp.C, bupper=upper, blower=lower)
        z, _, exitflag, info = self._model.solve()
        lam = np.asarray(info["lam"])
        return QPResult(qp, exitflag == 1, z=np.asarray(z), w=lam[qp.n :], w_box=lam[: qp.n], status=str(exitflag))


class PresolvedDAQPSolver(DAQPSolver):
    """The ``"daqp"`` backend on the rows that can be active within the bounds (the ProxSuite backend's presolve)."""

    name = "daqp_presolved"

    def solve(self, qp, warm=None):
        keep = _needed_rows(qp)
        if keep is None:
            return super().solve(qp, warm)
        reduced = super().solve(QP(H=qp.H, g=qp.g, C=qp.C[keep], l=qp.l[keep], u=qp.u[keep], lb=qp.lb, ub=qp.ub))
        w = np.zeros(qp.n_in)
        w[keep] = reduced.w if reduced.w is not None else 0.0
        return QPResult(qp, reduced.found, z=reduced.z, w=w, w_box=reduced.w_box, status=reduced.status)


def backends() -> dict:
    return {
        "proxsuite": make_solver("proxsuite"),
        "chain": make_solver("chain"),
        "active_set": make_solver("active_set"),
        "daqp": DAQPSolver(),
        "daqp_model": DAQPModelSolver(),
        "daqp_presolved": PresolvedDAQPSolver(),
        "quadprog": QuadprogSolver(),
    }


def compare(path: Path, repeats: int) -> None:
    with np.load(path) as data:
        stacked = {name: data[name] for name in FIELDS}
    qps = [QP(**{name: stacked[name][k] for name in FIELDS}) for k in range(stacked["g"].shape[0])]
    solvers = backends()
    names = list(solvers)
    times = {name: np.full(len(qps), np.inf) for name in names}
    results = {name: [None] * len(qps) for name in names}
    for k, qp in enumerate(qps):
        for r in range(repeats):
            for name in names[(k + r) % len(names) :] + names[: (k + r) % len(names)]:
                start = time.perf_counter()
                result = solvers[name].solve(qp)
                times[name][k] = min(times[name][k], time.perf_counter() - start)
                results[name][k] = result
    reference = [result.z for result in results["proxsuite"]]
    exact = [result.z for result in results["active_set"]]
    print(f"\n{path.stem}: {len(qps)} QPs, n = {qps[0].n}, {qps[0].n_in} rows, {repeats} repeats")
    print("| backend | failures | median [µs] | p99 [µs] | total [ms] | max ‖z − z_ProxSuite‖∞ | max ‖z − z_active_set‖∞ |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for name in names:
        failed = [
            k
            for k, res in enumerate(results[name])
            if not res.found or max(res.primal_residual(), res.dual_residual(), res.complementarity()) > 1e-6
        ]
        agree = [
            max((np.max(np.abs(res.z - z)) for res, z in zip(results[name], ref) if res.found), default=np.nan)
            for ref in (reference, exact)
        ]
        t = times[name] * 1e6
        print(
            f"| {name} | {len(failed)} | {np.median(t):.1f} | {np.percentile(t, 99):.1f} | {t.sum() / 1e3:.2f} "
            f"| {agree[0]:.1e} | {agree[1]:.1e} |"
        )
    methods = [res.extras.get("method") for res in results["chain"]]
    print(f"chain: {methods.count('proxsuite')} of {len(qps)} QPs went on to ProxSuite")


directory = Path(sys.argv[1] if len(sys.argv) > 1 else "out/qps")
repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 5
for name in ("paper-1", "paper-2", "n50"):
    compare(directory / f"{name}.npz", repeats)
