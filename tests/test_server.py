"""Specification of brachio.viz._server: `--viz` on a terminal gets past "waiting for a browser" once one opens the page."""

import os
import re
import select
import shutil
import subprocess
import sys
import time

import numpy as np
import pytest

from brachio import Robot, simulate
from brachio.controllers import ZeroTorque


def _chromium() -> str:
    path = shutil.which("chromium") or shutil.which("chromium-browser")
    if path:
        return path
    if os.environ.get("CI"):
        pytest.fail("CI is set but chromium is not on PATH")
    pytest.skip("chromium not found on PATH: apt-get install chromium to run the browser tests")


def test_view_on_a_terminal_moves_on_when_headless_chromium_opens_the_page(tmp_path):
    """`brachio view` on a pseudo-terminal waits for a browser, and goes on to its prompt once Chromium has the page."""
    import pty

    chromium = _chromium()
    run = simulate(Robot(), np.array([-1.5, 0, 0, 0, 0, 0]), ZeroTorque(), 0.2).save(tmp_path / "run.npz")
    pid, fd = pty.fork()
    if pid == 0:  # the child: brachio view on the terminal
        os.execv(sys.executable, [sys.executable, "-m", "brachio.cli", "view", str(run)])
    browser = None
    output = b""
    try:
        end = time.monotonic() + 90
        while time.monotonic() < end:
            ready, _, _ = select.select([fd], [], [], 0.5)
            if ready:
                try:
                    output += os.read(fd, 4096)
                except OSError:
                    break
            text = output.decode(errors="replace")
            url = re.search(r"viewer at (http://\S+)", text)
            if url and browser is None and "waiting for a browser" in text:
                browser = subprocess.Popen(
                    [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                     "--enable-unsafe-swiftshader", f"--user-data-dir={tmp_path / 'profile'}",
                     "--remote-debugging-port=0", url.group(1)],
                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                )  # fmt: skip
            if "Enter closes it" in text:
                break
        assert "Enter closes it" in output.decode(errors="replace"), output.decode(errors="replace")[-400:]
        os.write(fd, b"\n")
        _, status = os.waitpid(pid, 0)
        assert os.waitstatus_to_exitcode(status) == 0
        pid = None
    finally:
        if browser is not None:
            browser.kill()
        if pid is not None:
            os.kill(pid, 9)
            os.waitpid(pid, 0)
