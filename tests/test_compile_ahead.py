"""The dual active-set kernel compiled in a second process on a first run (brachio.compile_ahead)."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from brachio import compile_ahead
from brachio.controllers.qp import QP
from brachio.controllers.solvers.active_set import ActiveSetSolver, dual_active_set


def _small_qp() -> QP:
    n = 3
    return QP(H=np.eye(n), g=np.ones(n), C=np.ones((1, n)), l=-np.ones(1), u=np.ones(1), lb=-np.ones(n), ub=np.ones(n))


def test_a_cached_kernel_is_not_compiled_again():
    assert ActiveSetSolver().solve(_small_qp()).found  # compiled (or loaded) and cached
    assert compile_ahead.cached(dual_active_set)
    assert not compile_ahead.start(dual_active_set)
    assert not compile_ahead.running()
    compile_ahead.wait()  # nothing to wait for


def test_an_unreadable_cache_counts_as_cached():
    assert compile_ahead.cached(object())


def test_the_child_compiles_the_kernel_into_the_cache(tmp_path: Path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    subprocess.run([sys.executable, "-m", "brachio.compile_ahead"], env=env, check=True, timeout=600)
    assert list(tmp_path.rglob("*dual_active_set*.nbi")), "the child wrote no cache index for the kernel"
    assert list(tmp_path.rglob("*dual_active_set*.nbc"))
