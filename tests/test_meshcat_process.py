"""Specification of brachio.viz.meshcat_process: a server that cannot start or answer is a ViewerError that says why."""

from __future__ import annotations

import sys

import pytest

from brachio.viz import meshcat_process
from brachio.viz.viewer import Viewer, ViewerError


def test_server_that_cannot_start_raises_a_viewer_error(monkeypatch):
    """A server process that exits at once gives a ViewerError quoting its exit code and stderr."""
    command = [sys.executable, "-c", "import sys; sys.stderr.write('no port for you'); sys.exit(3)"]
    monkeypatch.setattr(meshcat_process, "SERVER_COMMAND", command)
    with pytest.raises(ViewerError, match="exited with code 3") as error:
        Viewer()
    assert "no port for you" in str(error.value)


def test_joining_a_server_that_is_not_there_raises_a_viewer_error():
    """Joining a ZMQ address where no Meshcat server answers raises ViewerError naming it."""
    with pytest.raises(ViewerError, match="tcp://127.0.0.1:9"):
        Viewer(zmq_url="tcp://127.0.0.1:9", start_timeout=0.5)
