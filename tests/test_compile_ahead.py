"""The condensing compiled in a second process on a first run, the QP kernel meanwhile in this one (brachio.compile_ahead)."""

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import brachio
from brachio import compile_ahead
from brachio.controllers import NMPC, NMPCSettings
from brachio.controllers.condensing import linearization
from brachio.controllers.solvers.active_set import dual_active_set


def test_a_cached_kernel_is_not_compiled_again():
    compile_ahead.compile_condensing()  # compiled (or loaded) and cached
    assert compile_ahead.cached(linearization)
    assert not compile_ahead.start(linearization)
    assert not compile_ahead.running()
    compile_ahead.wait()  # nothing to wait for


def test_an_unreadable_cache_counts_as_cached():
    assert compile_ahead.cached(object())


def test_the_child_compiles_the_condensing_with_the_types_the_nmpc_calls(tmp_path: Path):
    """The child caches the condensing and nothing of this process's share; a paper NMPC's first call then loads it."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    subprocess.run([sys.executable, "-m", "brachio.compile_ahead"], env=env, check=True, timeout=600)
    assert list(tmp_path.rglob("*condensing.linearization*.nbi")), "the child wrote no cache index for the kernel"
    assert list(tmp_path.rglob("*condensing.linearization*.nbc"))
    assert not list(tmp_path.rglob("*dual_active_set*.nbi")), "the QP kernel is this process's to compile"
    assert not list(tmp_path.rglob("*rows.fill_rows*.nbi")), "the terms' rows are this process's to compile"
    script = (
        "import numpy as np, brachio\n"
        "from numba.core import event\n"
        "from brachio.controllers import NMPC, NMPCSettings\n"
        "names = []\n"
        "class L(event.Listener):\n"
        "    def on_start(self, ev): names.append(ev.data['dispatcher'].py_func.__qualname__)\n"
        "    def on_end(self, ev): pass\n"
        "with event.install_listener('numba:compile', L()):\n"
        "    NMPC(brachio.Robot(), NMPCSettings.paper())(0.0, np.array([-np.pi, 0, np.pi / 2, 0, 0, 0]))\n"
        "print(' '.join(names))\n"
    )
    compiled = subprocess.run([sys.executable, "-c", script], env=env, check=True, timeout=600, capture_output=True, text=True)
    names = compiled.stdout.split()
    assert "fill_rows" in names  # this process compiled the rest (the cache was new)
    assert "linearization" not in names and "condensed_objective" not in names


def test_waiting_compiles_the_qp_kernel_meanwhile(monkeypatch):
    compiled = []
    monkeypatch.setattr(compile_ahead, "compile_active_set", lambda: compiled.append(True))
    child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(1)"])
    monkeypatch.setattr(compile_ahead, "_child", child)
    compile_ahead.wait()
    assert compiled == [True] and not compile_ahead.running() and child.returncode == 0


def test_the_qp_kernel_compiled_ahead_solves():
    compile_ahead.compile_active_set()
    assert compile_ahead.cached(dual_active_set)
    x = np.array([-np.pi, 0.0, np.pi / 2, 0.0, 0.0, 0.0])
    assert np.all(np.isfinite(NMPC(brachio.Robot(), NMPCSettings.paper())(0.0, x)))


def test_a_busy_process_holds_a_core_at_once_where_the_load_average_lags():
    """runnable() counts this task and a busy one started a moment ago (the 1-minute load average would not yet)."""
    assert compile_ahead.runnable() >= 1
    busy = subprocess.Popen([sys.executable, "-c", "import time\nend = time.time() + 3\nwhile time.time() < end: pass"])
    try:
        time.sleep(0.3)
        assert compile_ahead.runnable() >= 2
    finally:
        busy.kill()
        busy.wait()
