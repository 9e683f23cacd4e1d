"""Closing a live viewer on SIGTERM and SIGHUP as on Ctrl-C, so that no Meshcat server is orphaned.

A live :class:`~brachio.viz.viewer.Viewer` starts a Meshcat server in its own process
group and stops it in ``close()`` (also registered with :mod:`atexit`). Python runs
``finally`` blocks and ``atexit`` handlers on Ctrl-C (KeyboardInterrupt) but not when
it is killed by SIGTERM or SIGHUP (a closed terminal), whose default action ends the
process at once: the server was left listening and its log folder in the temporary
directory. :func:`closing_on_signals` turns those signals into ``SystemExit`` for the
duration of a block, so the same cleanup runs.
"""

from __future__ import annotations

import signal
from contextlib import contextmanager
from typing import Iterator

SIGNALS = (signal.SIGTERM, signal.SIGHUP)
"""The signals that close the viewer as Ctrl-C does."""


class Terminated(SystemExit):
    """Raised in the main thread when one of :data:`SIGNALS` arrives; exit status 128 + signal."""


def _raise(signum: int, frame) -> None:  # noqa: ARG001 - a signal handler's signature
    raise Terminated(128 + signum)


@contextmanager
def closing_on_signals() -> Iterator[None]:
    """Within the block, SIGTERM and SIGHUP raise :class:`Terminated`; the old handlers come back after.

    Outside the main thread (where Python cannot set handlers) it does nothing.
    """
    try:
        previous = {sig: signal.signal(sig, _raise) for sig in SIGNALS}
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


__all__ = ["SIGNALS", "Terminated", "closing_on_signals"]
