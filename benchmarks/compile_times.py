"""Compile time of the numba kernels of a first ``brachio simulate paper-1``, per module, from an empty cache.

Numba's cache goes to a new temporary directory (``NUMBA_CACHE_DIR``), so every kernel
the run needs is compiled and no file of the install is touched. Each compilation is
timed in the process's CPU time by numba's ``numba:compile`` events; a kernel's time
excludes the kernels it compiles on the way (they count for their own modules). Prints
one line per module and the total, then one per brachio kernel [s]:

    python benchmarks/compile_times.py
"""

import os
import tempfile

os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="brachio-numba-")

import time  # noqa: E402
from collections import defaultdict  # noqa: E402

from numba.core import event  # noqa: E402


class _Exclusive(event.Listener):
    """CPU seconds of each compilation less those of the compilations nested in it, by module."""

    def __init__(self):
        self.stack, self.by_module, self.by_function = [], defaultdict(float), defaultdict(float)

    def on_start(self, ev):
        self.stack.append([time.process_time(), 0.0])

    def on_end(self, ev):
        start, nested = self.stack.pop()
        spent = time.process_time() - start
        if self.stack:
            self.stack[-1][1] += spent
        function = getattr(ev.data.get("dispatcher"), "py_func", None)
        module = getattr(function, "__module__", "?")
        self.by_module[module] += spent - nested
        if module.startswith("brachio"):
            self.by_function[f"{module}.{function.__name__}"] += spent - nested


listener = _Exclusive()
with event.install_listener("numba:compile", listener):
    from brachio.experiments import run_scenario

    run_scenario("paper-1")
for module, seconds in sorted(listener.by_module.items(), key=lambda item: -item[1]):
    print(f"{module:40s} {seconds:6.1f}")
print(f"{'total':40s} {sum(listener.by_module.values()):6.1f}")
print()
for function, seconds in sorted(listener.by_function.items(), key=lambda item: -item[1]):
    print(f"{function:60s} {seconds:6.1f}")
