"""Tests of brachio.viz.viewer: standalone HTML, live Meshcat server, and real-browser pixels.

The browser tests open pages in headless Chromium (software WebGL) and check the
screenshot's pixels against where the camera of :class:`Viewer` projects each link.
Outside CI they skip when Chromium is missing; with ``CI`` set they must run.
"""

from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest
from matplotlib.colors import rgb_to_hsv
from reference_models import DOUBLE_PENDULUM_TIP_3D, double_pendulum_urdf_path

import brachio
from brachio import cli
from brachio.controllers import ZeroTorque
from brachio.scenarios import SCENARIOS
from brachio.urdf import HAND_COLOR, LINK_COLORS
from brachio.viz import meshcat_process
from brachio.viz.playback import export_html
from brachio.viz.scene import SPHERE_COLOR
from brachio.viz.viewer import FOV, Viewer, frame_indices

WIDTH, HEIGHT = 1000, 700
URL = re.compile(r"(https?|wss?|tcp)://", re.IGNORECASE)


@pytest.fixture(scope="module")
def robot() -> brachio.Robot:
    return brachio.Robot()


@pytest.fixture(scope="module")
def swing(robot: brachio.Robot) -> brachio.Trajectory:
    """0.6 s of free swing from the paper's first initial state (arms along the line)."""
    scenario = SCENARIOS["paper-1"]
    return brachio.simulate(robot, scenario.initial_state, ZeroTorque(robot.nu), 0.6)


def _chromium() -> str:
    """Path of Chromium; skip (fail in CI) when it is missing."""
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    if os.environ.get("CI"):
        pytest.fail("CI is set but chromium is not on PATH (.ci/run installs Debian's chromium)")
    pytest.skip("chromium not found on PATH: apt-get install chromium to run the browser tests")


def _screenshot(url: str, tmp_path, name: str, budget_ms: int = 3000) -> np.ndarray:
    """Render ``url`` in headless Chromium and return the RGB screenshot, (H, W, 3) floats in [0, 1]."""
    from PIL import Image

    out = tmp_path / f"{name}.png"
    for attempt in range(2):  # headless Chromium now and then hangs at start (seen once in ~10 quiet runs): once more, afresh
        stderr = _chromium_screenshot(url, tmp_path, f"{name}-{attempt}", out, budget_ms)
        if out.is_file():
            break
    assert out.is_file(), f"chromium wrote no screenshot in two tries:\n{stderr[-2000:]}"
    image = np.asarray(Image.open(out).convert("RGB"), dtype=float) / 255.0
    assert image.shape == (HEIGHT, WIDTH, 3)
    return image


def _chromium_screenshot(url: str, tmp_path, profile: str, out, budget_ms: int) -> str:
    """One headless Chromium run writing the screenshot of ``url`` to ``out``; its stderr.

    A run that outlives 60 s is killed: by then it has either written the file or hung.
    """
    command = [
        _chromium(),
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--enable-unsafe-swiftshader",  # WebGL through software, opted in explicitly
        f"--user-data-dir={tmp_path / f'profile-{profile}'}",
        f"--screenshot={out}",
        f"--window-size={WIDTH},{HEIGHT}",
        f"--virtual-time-budget={budget_ms}",
        url,
    ]
    try:
        return subprocess.run(command, capture_output=True, text=True, timeout=60).stderr
    except subprocess.TimeoutExpired as hung:
        return hung.stderr.decode(errors="replace") if isinstance(hung.stderr, bytes) else (hung.stderr or "")


def _pixels(viewer: Viewer, points: np.ndarray) -> np.ndarray:
    """Pixel (column, row) of planar points (x, y) [m] for the viewer's side camera."""
    scale = (HEIGHT / 2.0) / (viewer.distance * math.tan(math.radians(FOV) / 2.0))
    points = np.atleast_2d(points) - viewer.centre
    return np.column_stack([WIDTH / 2.0 + scale * points[:, 0], HEIGHT / 2.0 - scale * points[:, 1]])


def _colour_mask(image: np.ndarray, rgba) -> np.ndarray:
    """Pixels whose hue is that of ``rgba`` (within 0.03 of a turn), saturated and not dark."""
    hsv = rgb_to_hsv(image)
    want = rgb_to_hsv(np.array(rgba[:3]))
    dh = np.abs(hsv[..., 0] - want[0])
    dh = np.minimum(dh, 1.0 - dh)
    return (dh < 0.03) & (hsv[..., 1] > 0.4) & (hsv[..., 2] > 0.25)


def _segments(robot: brachio.Robot, q: np.ndarray) -> dict[int, np.ndarray]:
    """Planar end points [m] of each link at ``q``: link index -> [[x0, y0], [x1, y1]]."""
    shoulder = np.array([math.cos(q[0]), math.sin(q[0])]) * robot.params.links[0].length
    ends = {0: (np.zeros(2), shoulder)}
    for i in (1, 2):
        angle = q[0] + q[i]
        ends[i] = (shoulder, shoulder + robot.params.links[i].length * np.array([math.cos(angle), math.sin(angle)]))
    return {i: np.array(pair) for i, pair in ends.items()}


def _near_segment(shape: tuple[int, int], a: np.ndarray, b: np.ndarray, radius: float) -> np.ndarray:
    """Boolean image of the pixels within ``radius`` [px] of the segment a–b (pixels)."""
    rows, cols = np.mgrid[0 : shape[0], 0 : shape[1]]
    p = np.stack([cols, rows], axis=-1).astype(float)
    ab = b - a
    s = np.clip(((p - a) @ ab) / max(ab @ ab, 1e-12), 0.0, 1.0)
    return np.linalg.norm(p - (a + s[..., None] * ab), axis=-1) < radius


def _assert_links_drawn(image: np.ndarray, viewer: Viewer, q: np.ndarray) -> None:
    """Each link's colour appears along its projected segment, and mostly only there."""
    for link, (a, b) in _segments(viewer.robot, q).items():
        mask = _colour_mask(image, LINK_COLORS[link])
        pa, pb = _pixels(viewer, np.array([a, b]))
        hits = 0
        for s in np.linspace(0.2, 0.8, 10):  # away from the shared shoulder
            col, row = (pa + s * (pb - pa)).round().astype(int)
            hits += bool(mask[max(row - 5, 0) : row + 6, max(col - 5, 0) : col + 6].any())
        assert hits >= 8, f"link {link}: colour {LINK_COLORS[link]} found at {hits}/10 points of its segment"
        near = _near_segment(mask.shape, pa, pb, radius=20.0)
        inside = mask[near].sum() / max(mask.sum(), 1)
        assert inside > 0.9, f"link {link}: only {inside:.0%} of its colour lies near its segment"


def test_export_html_is_one_offline_file(tmp_path, swing, robot):
    """The exported HTML inlines meshcat's viewer and the animation, and names no network address."""
    path = export_html(swing, tmp_path / "swing.html", robot, target=(1.0, 0.0))
    text = path.read_text(encoding="utf-8")
    assert "MeshCat.Viewer" in text and "handle_command_bytearray" in text
    assert URL.search(text) is None, f"network address in the file: {URL.search(text).group(0)!r}"
    assert "<script src" not in text and "<link" not in text
    assert text.count("_cmd(") > 20  # robot, line, target, path segments and the animation


def test_export_html_draws_the_collision_capsules_when_asked(tmp_path, swing, robot):
    """collisions=True adds the three links' collision shapes to the scene (one object each, set and moved)."""
    plain = export_html(swing, tmp_path / "plain.html", robot).read_text(encoding="utf-8")
    capsules = export_html(swing, tmp_path / "capsules.html", robot, collisions=True).read_text(encoding="utf-8")
    assert capsules.count("_cmd(") >= plain.count("_cmd(") + 3
    assert len(capsules) > len(plain)


def test_exported_html_shows_the_links_where_they_project(tmp_path, swing, robot):
    """In a real browser, each link's colour is drawn along its projected segment at the last frame."""
    path = export_html(swing, tmp_path / "swing.html", robot)
    image = _screenshot(path.as_uri(), tmp_path, "html", budget_ms=4000)
    framing = Viewer(robot, live=False)
    framing.frame_trajectory(swing)  # the camera export_html used
    _assert_links_drawn(image, framing, swing.q[-1])  # the animation played to its end
    hand = _pixels(framing, swing.ee[-1])[0].round().astype(int)
    orange = _colour_mask(image, HAND_COLOR)
    assert orange[hand[1] - 6 : hand[1] + 7, hand[0] - 6 : hand[0] + 7].any(), "no swing hand at its place"


def test_a_urdf_robot_with_meshes_is_drawn_in_its_own_plane(tmp_path):
    """example-robot-data's double pendulum (plane y–z, STL meshes) is drawn side-on, its bar where it projects."""
    pendulum = brachio.Robot.from_urdf(
        double_pendulum_urdf_path(), end_effector="link2", end_effector_offset=DOUBLE_PENDULUM_TIP_3D
    )
    swing = brachio.simulate(pendulum, np.array([2.5, 0.3, 0.0, 0.0]), ZeroTorque(1), 0.5)
    path = export_html(swing, tmp_path / "pendulum.html", pendulum)
    image = _screenshot(path.as_uri(), tmp_path, "pendulum", budget_ms=4000)
    framing = Viewer(pendulum, live=False)
    framing.frame_trajectory(swing)
    np.testing.assert_allclose(framing._in_plane()[:3, :3] @ [1.0, 0.0, 0.0], pendulum.plane[0])
    # The bar of link 2 (grey STL) lies between joint 2 and the tip, at the last frame.
    q = swing.q[-1]
    joint2 = pendulum.model.joints[2].id
    pin.forwardKinematics(pendulum.model, pendulum.data, q)
    a = pendulum.plane @ pendulum.data.oMi[joint2].translation
    b = pendulum.end_effector(q)
    hsv = rgb_to_hsv(image)
    grey = (hsv[..., 1] < 0.2) & (hsv[..., 2] > 0.45) & (hsv[..., 2] < 0.9)
    hits = 0
    for s in np.linspace(0.3, 0.7, 9):
        col, row = _pixels(framing, a + s * (b - a))[0].round().astype(int)
        hits += bool(grey[max(row - 4, 0) : row + 5, max(col - 4, 0) : col + 5].any())
    assert hits >= 8, f"the pendulum's bar found at {hits}/9 points of its segment"
    assert grey.sum() < 0.1 * grey.size, "grey everywhere: not a picture of the pendulum"


def test_live_server_pictures_differ_where_the_swing_arm_moved(tmp_path, robot):
    """After display(q) for two poses that differ only in θ2, the live page changes around the swing arm only."""
    q_a = np.array([-math.pi, 0.0, math.pi / 2])
    q_b = np.array([-math.pi, 1.2, math.pi / 2])
    _chromium()  # skip before starting a server
    viewer = Viewer(robot)
    process = viewer._process
    try:
        assert viewer.url.startswith("http://127.0.0.1:")
        viewer.display(q_a)
        image_a = _screenshot(viewer.url, tmp_path, "live-a")
        viewer.display(q_b)
        image_b = _screenshot(viewer.url, tmp_path, "live-b")
    finally:
        viewer.close()
    assert process.poll() is not None, "the Meshcat server is still running after close()"
    _assert_links_drawn(image_a, viewer, q_a)
    _assert_links_drawn(image_b, viewer, q_b)
    changed = np.abs(image_a - image_b).max(axis=-1) > 0.15
    moved = np.zeros(changed.shape, dtype=bool)
    for q in (q_a, q_b):
        a, b = _pixels(viewer, _segments(robot, q)[1])
        moved |= _near_segment(changed.shape, a, b, radius=25.0)
    assert changed[moved].sum() > 500, "the swing arm's region did not change"
    assert changed[~moved].sum() < 0.02 * changed.sum() + 50, "pixels changed away from the swing arm"


def test_cli_viz_without_server_reports_and_still_writes_outputs(tmp_path, monkeypatch, capsys):
    """`brachio simulate --viz --html` with no server possible says so and still writes its files."""
    command = [sys.executable, "-c", "import sys; sys.exit(4)"]
    monkeypatch.setattr(meshcat_process, "SERVER_COMMAND", command)
    html = tmp_path / "swing.html"
    code = cli.main(["simulate", "paper-1", "--out", str(tmp_path / "out"), "--viz", "--html", str(html)])
    assert code == 0
    assert (tmp_path / "out" / "trajectory.npz").is_file() and html.is_file()
    assert "Meshcat viewer unavailable" in capsys.readouterr().err


def test_cli_view_html_starts_no_server(tmp_path, swing, monkeypatch):
    """`brachio view FILE.npz --html FILE` writes the animation without starting any server."""

    def refuse(*args, **kwargs):
        raise AssertionError("a Meshcat server was started without --viz")

    monkeypatch.setattr(meshcat_process, "start_server", refuse)
    saved = swing.save(tmp_path / "trajectory.npz")
    html = tmp_path / "view.html"
    assert cli.main(["view", str(saved), "--html", str(html)]) == 0
    assert URL.search(html.read_text(encoding="utf-8")) is None


def test_frame_indices_decimate_to_the_frame_rate_and_keep_the_ends():
    """At 30 fps, 10 ms samples are kept one in three, and the last sample is always kept."""
    t = 0.01 * np.arange(101)
    picks = frame_indices(t, 30.0)
    assert picks[0] == 0 and picks[-1] == 100
    assert np.all(np.diff(picks)[:-1] == 3)
    with pytest.raises(ValueError, match="fps"):
        frame_indices(t, 0.0)


def test_obstacle_spheres_are_drawn_where_they_project(tmp_path, robot):
    """In a real browser, a warning sphere's orange fills its projected disc and nothing far from it."""
    from brachio.line import Sphere

    sphere = Sphere(1.2, 0.0, 0.3)
    viewer = Viewer(robot, live=False, obstacles=[sphere], collisions=True)
    viewer.frame(np.array([[-2.5, -2.5], [2.5, 0.5]]))
    viewer.display(np.array([-np.pi / 2, 0.0, 0.0]))
    path = tmp_path / "sphere.html"
    path.write_text(viewer.static_html(), encoding="utf-8")
    image = _screenshot(path.as_uri(), tmp_path, "sphere")
    mask = _colour_mask(image, [c / 255 for c in SPHERE_COLOR.to_bytes(3, "big")])
    col, row = _pixels(viewer, sphere.center)[0].round().astype(int)
    assert mask[row - 3 : row + 4, col - 3 : col + 4].all(), "no sphere at its centre"
    radius_px = _pixels(viewer, sphere.center + [sphere.radius, 0.0])[0][0] - col
    far = ~_near_segment(mask.shape, np.array([col, row], float), np.array([col, row], float), 1.6 * radius_px)
    assert mask[far].sum() < 0.02 * mask.sum(), "sphere colour far from the sphere"


def test_a_travel_run_is_drawn_along_its_line(tmp_path):
    """The HTML of a travel run ends with the robot at its last grip on the line, not at the origin."""
    from brachio.line import Gripper, Line
    from brachio.travel import canonical_poses, travel

    line = Line.regular(1.0, 4)
    run = travel(brachio.RobotParams.paper(), line, ZeroTorque(), 1.5, gripper=Gripper(1.1, 10.0))
    assert run.events and run.events[0]["kind"] == "catch"
    robot = brachio.Robot()
    path = export_html(run, tmp_path / "travel.html", robot, line=line)
    image = _screenshot(path.as_uri(), tmp_path, "travel", budget_ms=5000)
    framing = Viewer(robot, live=False, line=line)
    framing.frame_trajectory(run)
    q, root = canonical_poses(run)
    for link, (a, b) in _segments(robot, q[-1]).items():
        mask = _colour_mask(image, LINK_COLORS[link])
        pa, pb = _pixels(framing, np.array([a, b]) + root[-1])
        middle = ((pa + pb) / 2).round().astype(int)
        assert mask[middle[1] - 6 : middle[1] + 7, middle[0] - 6 : middle[0] + 7].any(), f"link {link} not at its place"
