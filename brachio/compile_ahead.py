"""On a first run, compile the dual active-set kernel in a second process while this one compiles the rest.

The dual active-set kernel (:func:`brachio.controllers.solvers.active_set.dual_active_set`)
is about a fifth of the kernels' compile time of a first run (``docs/first-run.md``),
and nothing needs it before the first QP. When it is not in numba's cache and a core is
free, :func:`start` compiles it in a child process (``python -m brachio.compile_ahead``:
one small QP through :class:`~brachio.controllers.solvers.active_set.ActiveSetSolver`,
the same argument types as the NMPC's), while this process compiles the rollouts and the
condensing. The solver calls :func:`wait` before its first solve and then loads the
kernel from the cache the child wrote. The compiled code is the same either way; if the
child fails, this process compiles the kernel itself at its first call.
"""

from __future__ import annotations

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


def start(kernel) -> bool:
    """Start the child when ``kernel`` (the dual active-set dispatcher) is not cached and a core is free; True when started."""
    global _child
    cores = os.cpu_count() or 1
    if _child is not None or cores < 2 or os.getloadavg()[0] > cores - 1 or cached(kernel):
        return False
    _child = subprocess.Popen(
        [sys.executable, "-m", "brachio.compile_ahead"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    return True


def running() -> bool:
    """True while a child started by :func:`start` has not been waited for."""
    return _child is not None


def wait() -> None:
    """Wait for the child (if any) to finish, adding the time to :data:`waited`."""
    global _child, waited
    if _child is None:
        return
    begin = time.perf_counter()
    _child.wait()
    waited += time.perf_counter() - begin
    _child = None


if __name__ == "__main__":  # pragma: no cover - the child: one small QP, so that numba compiles and caches the kernel
    import numpy as np

    from brachio.controllers.qp import QP
    from brachio.controllers.solvers.active_set import ActiveSetSolver

    n = 4
    ActiveSetSolver().solve(QP(H=np.eye(n), g=np.ones(n), C=np.ones((2, n)), l=-np.ones(2), u=np.ones(2), lb=-np.ones(n), ub=np.ones(n)))
