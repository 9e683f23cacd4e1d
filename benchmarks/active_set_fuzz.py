"""Does the dual active-set method ever return a wrong solution? Random QPs against ProxSuite.

Draws strictly convex QPs of 1-24 variables and 0-29 rows, with conditioning down to
1e-4, rows that are multiples of each other, equality rows (l = u), one-sided rows and
an unbounded variable, solves each by `controllers.solvers.active_set.dual_active_set` and,
whenever that returns a solution, by ProxSuite alone. Counts how the method ended, the
worst excess of its objective over ProxSuite's (relative), and the QPs that ProxSuite
did not solve although the method found a point that meets their KKT conditions.

    python benchmarks/active_set_fuzz.py [TRIALS] [SEED]
"""

import collections
import sys

import numpy as np
from brachio.controllers.qp import QP
from brachio.controllers.solvers import ProxSuiteSolver
from brachio.controllers.solvers.active_set import STATUS, dual_active_set

trials = int(sys.argv[1]) if len(sys.argv) > 1 else 2000
rng = np.random.default_rng(int(sys.argv[2]) if len(sys.argv) > 2 else 0)
proxsuite = ProxSuiteSolver(eps_abs=1e-10)
endings, missed_by_proxsuite = collections.Counter(), collections.Counter()
worst_excess = 0.0
for _ in range(trials):
    n, m = int(rng.integers(1, 25)), int(rng.integers(0, 30))
    M = rng.normal(size=(n, n))
    H = M @ M.T + 10 ** rng.uniform(-4, 1) * np.eye(n)
    g = rng.normal(size=n) * 10 ** rng.uniform(-2, 2)
    C = rng.normal(size=(m, n))
    if m > 2 and rng.uniform() < 0.3:
        C[1] = C[0] * rng.uniform(0.5, 2.0)  # dependent rows
    l = -np.abs(rng.normal(size=m)) * 10 ** rng.uniform(-2, 1)
    u = np.abs(rng.normal(size=m)) * 10 ** rng.uniform(-2, 1)
    if m and rng.uniform() < 0.2:
        l[0] = u[0]  # an equality row
    if m and rng.uniform() < 0.2:
        l[-1] = -np.inf
    lb, ub = -np.abs(rng.normal(size=n)), np.abs(rng.normal(size=n))
    if rng.uniform() < 0.1:
        ub[0] = np.inf
    qp = QP(H=H, g=g, C=C, l=l, u=u, lb=lb, ub=ub)
    z, w, w_box = np.empty(n), np.empty(m), np.empty(n)
    status, _, _ = dual_active_set(H, g, C, l, u, lb, ub, 10, 1000, 1e-9, np.empty((n, n)), z, w, w_box)
    endings[STATUS[status]] += 1
    if STATUS[status] != "solved":
        continue
    reference = proxsuite.solve(qp)
    if reference.status != "solved":
        missed_by_proxsuite[reference.status] += 1
        continue
    best = qp.objective(reference.z)
    worst_excess = max(worst_excess, (qp.objective(z) - best) / (1.0 + abs(best)))
print(f"{trials} QPs: {dict(endings)}")
print(f"solved by the method: objective at most {worst_excess:.1e} (relative) above ProxSuite's")
print(f"solved by the method to the KKT conditions, ProxSuite's status instead of solved: {dict(missed_by_proxsuite)}")
