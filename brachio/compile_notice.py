"""Say on stderr when numba compiles brachio's kernels, and how long that took.

brachio's kernels (``brachio/kernels.py``, ``controllers/kernels.py``,
``controllers/solvers/active_set.py``) are compiled by numba on their first call and
cached on disk next to their modules (``__pycache__/*.nbi``, ``*.nbc``). A run that
finds them cached loads them in well under a second; the first run after an install
(or after their source changed) compiles them, which takes tens of seconds and would
otherwise look like a hang. :func:`compile_notice` listens to numba's
``"numba:compile"`` events, which numba sends for real compilations only, never for a
load from the cache: at the first one of a brachio kernel it prints one line, and on
leaving it prints how many were compiled and how long they took. A run with every kernel
cached prints nothing.
"""

from __future__ import annotations

import sys
import time
from contextlib import contextmanager
from typing import Iterator, TextIO

from numba.core import event

from . import compile_ahead

_PACKAGE = "brachio."


class CompileListener(event.Listener):
    """Counts and times the top-level compilations of brachio's kernels (nested ones are part of them).

    Attributes:
        count: Kernels compiled.
        seconds: Wall time spent compiling them [s].
    """

    def __init__(self, stream: TextIO) -> None:
        self.stream = stream
        self.count = 0
        self.seconds = 0.0
        self._depth = 0
        self._start = 0.0

    def on_start(self, ev: event.Event) -> None:
        self._depth += 1
        if self._depth > 1 or not _is_brachio(ev):
            return
        if self.count == 0:
            print(
                "brachio: compiling the numba kernels, once after an install (they are cached for later runs)...",
                file=self.stream,
                flush=True,
            )
        self._start = time.perf_counter()

    def on_end(self, ev: event.Event) -> None:
        self._depth -= 1
        if self._depth == 0 and _is_brachio(ev):
            self.count += 1
            self.seconds += time.perf_counter() - self._start


def _is_brachio(ev: event.Event) -> bool:
    dispatcher = ev.data.get("dispatcher")
    module = getattr(getattr(dispatcher, "py_func", None), "__module__", "") or ""
    return module.startswith(_PACKAGE)


@contextmanager
def compile_notice(stream: TextIO | None = None) -> Iterator[CompileListener]:
    """Within the block, announce the compilation of brachio's kernels on ``stream`` (stderr), and sum it up at the end."""
    listener = CompileListener(sys.stderr if stream is None else stream)
    try:
        with event.install_listener("numba:compile", listener):
            yield listener
    finally:
        if listener.count:
            beside = f", and waited {compile_ahead.waited:.1f} s for the ones compiled beside them" if compile_ahead.waited >= 0.05 else ""
            print(
                f"brachio: compiled {listener.count} kernels in {listener.seconds:.1f} s{beside} (cached from now on)",
                file=listener.stream,
                flush=True,
            )


__all__ = ["CompileListener", "compile_notice"]
