"""The Meshcat server process behind a live viewer: started on 127.0.0.1, probed, stopped.

The server is :mod:`brachio.viz._server` in a subprocess of its own process group (so
that it is stopped as one), or an existing server joined by its ZMQ address. Meshcat
is imported lazily; when it is missing the error says ``pip install meshcat``.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path
from typing import Any

from brachio.exceptions import ViewerError

SERVER_COMMAND = [sys.executable, "-u", "-m", "brachio.viz._server"]
"""The command that starts the server (it prints ``zmq_url=`` and ``web_url=`` lines)."""


def import_meshcat() -> Any:
    """Import meshcat, or raise an ImportError that says what to install."""
    try:
        with warnings.catch_warnings():
            # meshcat 0.3's server module imports zmq.eventloop.ioloop, deprecated.
            warnings.simplefilter("ignore", DeprecationWarning)
            import meshcat
            import meshcat.animation
            import meshcat.geometry
            import meshcat.visualizer
    except ImportError as error:  # pragma: no cover - meshcat is a dependency
        raise ImportError(
            "brachio.viz.viewer needs meshcat: pip install meshcat"
        ) from error
    return meshcat


def start_server(timeout: float) -> tuple[subprocess.Popen, str, Path]:
    """Start :mod:`brachio.viz._server`; return the process, its ZMQ URL and log folder.

    Raises:
        ViewerError: The process exited, or did not print its URLs within ``timeout``.
    """
    logs = Path(tempfile.mkdtemp(prefix="brachio-meshcat-"))
    stdout = open(logs / "stdout", "wb")
    stderr = open(logs / "stderr", "wb")
    try:
        process = subprocess.Popen(
            SERVER_COMMAND,
            stdin=subprocess.DEVNULL,
            stdout=stdout,
            stderr=stderr,
            start_new_session=True,  # its own process group, killed as one in close()
        )
    except OSError as error:
        raise ViewerError(f"cannot run {SERVER_COMMAND[0]!r}: {error}") from None
    finally:
        stdout.close()
        stderr.close()
    deadline = time.monotonic() + timeout
    while True:
        lines = (logs / "stdout").read_text(errors="replace").splitlines()
        urls = dict(line.split("=", 1) for line in lines if "=" in line)
        if "zmq_url" in urls and "web_url" in urls:
            return process, urls["zmq_url"].strip(), logs
        code = process.poll()
        if code is not None or time.monotonic() > deadline:
            if code is None:
                stop(process)
            why = (
                f"the server exited with code {code}"
                if code is not None
                else f"the server printed no URL within {timeout:g} s"
            )
            tail = (logs / "stderr").read_text(errors="replace").strip()[-800:]
            shutil.rmtree(logs, ignore_errors=True)
            raise ViewerError(why + (f":\n{tail}" if tail else ""))
        time.sleep(0.05)


def probe(zmq_url: str, timeout: float) -> None:
    """Ask the server at ``zmq_url`` for its web URL, or raise ViewerError."""
    import zmq

    context = zmq.Context.instance()
    socket = context.socket(zmq.REQ)
    socket.setsockopt(zmq.LINGER, 0)
    socket.setsockopt(zmq.RCVTIMEO, int(timeout * 1000))
    try:
        socket.connect(zmq_url)
        socket.send(b"url")
        socket.recv()
    except zmq.ZMQError as error:
        raise ViewerError(
            f"no Meshcat server answered at {zmq_url} within {timeout:g} s ({error})"
        ) from None
    finally:
        socket.close()


def stop(process: subprocess.Popen) -> None:
    """Terminate a server process and its group, then reap it."""
    if process.poll() is not None:
        return
    for sig, wait in ((signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
        try:
            os.killpg(process.pid, sig)
        except ProcessLookupError:
            return
        try:
            process.wait(timeout=wait)
            return
        except subprocess.TimeoutExpired:
            continue


__all__ = ["SERVER_COMMAND", "import_meshcat", "probe", "start_server", "stop"]
