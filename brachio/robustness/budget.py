"""A wall-time budget for one run: the run goes in a forked child, killed when over budget.

Some plant departures give the controller QPs that ProxSuite does not finish (seen with
the reach preset behind a 40 ms delay or an overshooting actuator: one QP ran for
minutes, past ProxSuite's own iteration limit). A call stuck in compiled code cannot be
interrupted from Python, so :func:`call_with_budget` runs the call in a child made by
``os.fork`` (it shares the parent's loaded kernels: no start-up cost) and kills it when
the budget is spent. ``os.fork`` rather than ``multiprocessing``: Dask's worker
processes are daemonic, and may not have ``multiprocessing`` children.
"""

from __future__ import annotations

import math
import os
import pickle
import select
import signal
import time
from typing import Any, Callable

from brachio.exceptions import BrachioError


def _die_with_parent(seconds: float) -> None:
    """In the child: end at the budget, and at once when the parent dies (Linux).

    The child holds copies of the parent's sockets (a Dask worker's link to its
    scheduler); a child outliving a killed worker would keep the worker looking alive.
    SIGALRM's default action ends the child at the budget even inside compiled code.
    """
    signal.signal(signal.SIGALRM, signal.SIG_DFL)
    signal.alarm(int(math.ceil(seconds)) + 1)
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # not Linux: the alarm still ends it
        pass
    if os.getppid() == 1:  # the parent died before the request was made
        os._exit(0)


class BudgetExceeded(BrachioError):
    """A call did not return within its wall-time budget.

    Attributes:
        seconds: The budget [s].
    """

    def __init__(self, seconds: float) -> None:
        self.seconds = seconds
        super().__init__(f"no result within the budget of {seconds:g} s of wall time")


def call_with_budget(function: Callable[[Any], Any], argument: Any, seconds: float) -> Any:
    """``function(argument)`` in a forked child; its result, or :class:`BudgetExceeded`.

    The result travels back pickled through a pipe. An exception in the child comes
    back as a :class:`BrachioError` naming it.
    """
    read_end, write_end = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: compute, send, leave without running the parent's exit handlers
        try:
            os.close(read_end)
            _die_with_parent(seconds)
            try:
                payload = pickle.dumps((True, function(argument)))
            except BaseException as error:  # noqa: BLE001 - reported to the parent
                payload = pickle.dumps((False, f"{type(error).__name__}: {error}"))
            with os.fdopen(write_end, "wb") as pipe:
                pipe.write(payload)
        finally:  # whatever happens (a parent gone: a broken pipe), never return into the caller
            os._exit(0)
    os.close(write_end)
    deadline = time.monotonic() + seconds
    chunks = []
    try:
        with os.fdopen(read_end, "rb") as pipe:
            while True:
                left = deadline - time.monotonic()
                if left <= 0 or not select.select([pipe], [], [], left)[0]:
                    os.kill(pid, signal.SIGKILL)
                    raise BudgetExceeded(seconds)
                chunk = os.read(pipe.fileno(), 1 << 16)
                if not chunk:
                    break
                chunks.append(chunk)
    finally:
        os.waitpid(pid, 0)
    if not chunks:
        raise BrachioError("the run's process died without a result")
    ok, value = pickle.loads(b"".join(chunks))
    if not ok:
        raise BrachioError(value)
    return value


__all__ = ["BudgetExceeded", "call_with_budget"]
