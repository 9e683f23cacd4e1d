"""Specification of brachio.viz.shutdown: SIGTERM or SIGHUP closes a live viewer's server and its folders."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from brachio.viz.shutdown import Terminated, closing_on_signals

CHILD = textwrap.dedent(
    """
    import sys, time
    from brachio.viz.shutdown import closing_on_signals
    from brachio.viz.viewer import Viewer

    viewer = Viewer(live=True)
    try:
        with closing_on_signals():
            print("SERVER", viewer._process.pid, viewer._logs, flush=True)
            time.sleep(60)
    finally:
        viewer.close()
    """
)


def test_a_signal_in_the_block_raises_terminated_and_the_old_handler_returns():
    """Inside the block SIGTERM raises Terminated (exit status 143); outside, the previous handler is back."""
    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(Terminated) as caught:
        with closing_on_signals():
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(1)
    assert caught.value.code == 128 + signal.SIGTERM
    assert signal.getsignal(signal.SIGTERM) is before


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP])
def test_killing_a_process_with_a_live_viewer_stops_its_server_and_removes_its_logs(sig):
    """After SIGTERM or SIGHUP the process exits, its Meshcat server is gone and its log folder removed."""
    child = subprocess.Popen([sys.executable, "-c", CHILD], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = []
        while not line or line[0] != "SERVER":  # meshcat prints its own lines too
            text = child.stdout.readline()
            assert text, child.stderr.read()
            line = text.split()
        server, logs = int(line[1]), line[2]
        assert os.path.isdir(logs)
        child.send_signal(sig)
        assert child.wait(timeout=30) == 128 + sig
        for _ in range(100):  # the server's group is reaped by close()
            try:
                os.kill(server, 0)
            except ProcessLookupError:
                break
            time.sleep(0.1)
        else:
            pytest.fail(f"Meshcat server {server} still running")
        assert not os.path.exists(logs)
    finally:
        if child.poll() is None:
            child.kill()
