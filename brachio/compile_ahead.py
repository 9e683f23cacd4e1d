"""On a first run, compile the condensing in a second process while this one compiles the rest.

The condensed linearisation (:func:`brachio.controllers.condensing.linearization`, with the
kernels it calls) is about two fifths of the kernels' compile time of a first run, and
the dual active-set kernel with the KKT residuals a fifth (``docs/first-run.md``).
When the linearisation is not in numba's cache and a core is free (no other task
runnable now, :func:`runnable`), :func:`start`
compiles it in a child process (``python -m brachio.compile_ahead``: one linearisation
of the paper's horizon at a made-up point, with the argument types of the NMPC's), while
this process compiles the rollouts and the terms' rows. Before its first linearisation,
this process calls :func:`wait`: while the child is still at work it compiles the dual
active-set kernel and the KKT residuals itself (one small QP), then it waits and loads
the child's kernels from the cache. The compiled code is the same either way; if
the child fails, this process compiles the kernels itself at their first call.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import time

_child: subprocess.Popen | None = None
waited = 0.0  # seconds this process spent waiting for the child [s]


def cached(kernel) -> bool:
    """True when numba's cache holds ``kernel`` (a numba dispatcher) for its present source, or cannot be read."""
    try:
        return bool(kernel._cache._cache_file._load_index())  # numba's internals: {} when stale or absent
    except Exception:  # another numba version: do nothing ahead
        return True


def runnable() -> int:
    """Tasks running or ready to run now, this one included: the least of three looks at ``/proc/loadavg``, 5 ms apart.

    The load average lags by a minute: right after ``pip install`` it says 1 on an idle
    machine, where the tasks runnable now say whether another job holds a core. Without
    ``/proc`` (not Linux), the load average rounded up.
    """
    counts = []
    for look in range(3):
        try:
            with open("/proc/loadavg") as f:
                counts.append(int(f.read().split()[3].split("/")[0]))
        except (OSError, ValueError, IndexError):
            return 1 + math.ceil(os.getloadavg()[0])
        if look < 2:
            time.sleep(0.005)
    return min(counts)


def start(kernel) -> bool:
    """Start the child when ``kernel`` (the condensed linearisation's dispatcher) is not cached and a core is free; True when started."""
    global _child
    cores = os.cpu_count() or 1
    if _child is not None or cores < 2 or cached(kernel) or runnable() > cores - 1:
        return False
    _child = subprocess.Popen(
        [sys.executable, "-m", "brachio.compile_ahead"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    return True


def running() -> bool:
    """True while a child started by :func:`start` has not been waited for."""
    return _child is not None


def wait() -> None:
    """Wait for the child (if any) to finish, adding the time to :data:`waited`; meanwhile compile the QP kernel here."""
    global _child, waited
    if _child is None:
        return
    if _child.poll() is None:
        compile_active_set()
    begin = time.perf_counter()
    _child.wait()
    waited += time.perf_counter() - begin
    _child = None


def compile_active_set() -> None:
    """Compile (or load) the dual active-set kernel and the KKT residuals: one small QP, the argument types of the NMPC's."""
    import numpy as np

    from brachio.controllers.plan import kkt_at
    from brachio.controllers.qp import QP
    from brachio.controllers.solvers.active_set import ActiveSetSolver

    n = 4
    qp = QP(H=np.eye(n), g=np.ones(n), C=np.ones((2, n)), l=-np.ones(2), u=np.ones(2), lb=-np.ones(n), ub=np.ones(n))
    result = ActiveSetSolver().solve(qp)
    kkt_at(qp, np.zeros(2), result.w, result.w_box)


def compile_condensing() -> None:
    """Compile (or load) the condensed linearisation: the paper's horizon linearised at a made-up point.

    The horizon keeps only its box constraints (the torque limits): the kernel gets the
    argument types of the NMPC's (numba compiles for types, not sizes), and no term's
    rows are compiled here, which this process would only compile twice.
    """
    import numpy as np

    import brachio
    from brachio.controllers import HorizonData, NMPC, NMPCSettings

    problem = NMPC(brachio.Robot(), NMPCSettings.paper()).problem
    problem.costs, problem.constraints = [], [c for c in problem.constraints if c.box]
    N, nu, nq = problem.horizon, problem.nu, problem.robot.nq
    nx = 2 * nq
    problem.linearize(
        HorizonData(
            x0=np.zeros(nx), us=np.zeros((N, nu)), xs=np.zeros((N + 1, nx)), X=np.zeros((N, 2)), Xdot=np.zeros((N, 2)),
            J=np.ones((N, 2, nq)), dXdot_dq=np.zeros((N, 2, nq)), A=np.tile(np.eye(nx), (N, 1, 1)), B=np.ones((N, nx, nu)),
        )  # fmt: skip
    )


if __name__ == "__main__":  # pragma: no cover - the child
    compile_condensing()
