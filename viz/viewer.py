r"""Watch a brachiation robot swing in Meshcat: live playback and standalone HTML.

:class:`Viewer` is Pinocchio's ``MeshcatVisualizer`` on the robot's own URDF visuals
(``pin.buildGeomFromUrdfString``: the coloured links of :data:`brachio.urdf.LINK_COLORS`
and the orange hands), plus a scene:

- the line, a long thin grey cylinder along the world x axis at height 0 (y = 0 in the
  paper's plane);
- the target grasp point, a purple cross in the plane, when there is one;
- the swing hand's path, a line drawn as the robot moves.

The camera looks at the x–z plane from the side (from −y, x to the right, z up), so
that positive angles turn counter-clockwise on screen as in the paper. Meshcat's orbit
controls always aim at the world origin, so the viewer frames a run by shifting the
whole ``/meshcat`` tree by :math:`-c` (``c`` = :attr:`Viewer.centre`) and placing the
camera at the distance :attr:`Viewer.distance` that fits the run in a 75° vertical
field of view (meshcat's default camera).

Two windows back a viewer:

- ``live=True``: a Meshcat server started in a subprocess, listening on 127.0.0.1 only
  (:mod:`brachio.viz._server`), or an existing one given by its ``zmq_url``. Open the
  printed URL in a browser; :meth:`Viewer.play` then plays a trajectory in real time.
- ``live=False``: an in-process recorder of the scene, no server and no socket, from
  which :meth:`Viewer.static_html` writes one self-contained HTML file (meshcat's
  viewer script inlined, no network address). :func:`export_html` uses it.

Meshcat is imported lazily; when it is missing the error says ``pip install meshcat``.
This module does not simulate or solve: it only reads ``Trajectory.q`` (and ``t``).
"""

from __future__ import annotations

import atexit
import base64
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import warnings
from os import PathLike
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import pinocchio as pin

from brachio.exceptions import ViewerError
from brachio.io import write_text
from brachio.robot import Robot
from brachio.trajectory import Trajectory

__all__ = ["Viewer", "ViewerError", "export_html", "play"]

LINE_COLOR = 0x555555
"""Colour of the line (the power line the robot hangs from)."""

LINE_RADIUS = 0.015
"""Radius of the line's cylinder [m], for the brachiator (scaled with a robot's reach)."""

LINE_LENGTH = 20.0
"""Length of the line's cylinder along x [m], centred on the grip (scaled likewise)."""

TARGET_COLOR = 0x9467BD
"""Colour of the target grasp point's marker: purple."""

TARGET_RADIUS = 0.07
"""Half-size of the target marker, a cross in the plane [m] (scaled likewise)."""

PATH_COLOR = 0x333333
"""Colour of the swing hand's path."""

SPHERE_COLOR = 0xFF4F00
"""Colour of the obstacles on the line: the aviation orange of aircraft warning spheres."""

FOV = 75.0
"""Vertical field of view of meshcat's default perspective camera [deg]."""

ASPECT = 1.5
"""Width / height of the window the camera distance is fitted for."""

MARGIN = 0.3
"""Free space kept around the framed run [m]."""

DEFAULT_FPS = 30.0
"""Frame rate of playback and of exported animations [1/s]."""

_SERVER_COMMAND = [sys.executable, "-u", "-m", "brachio.viz._server"]
_ROBOT_NODE = "brachiator"
_SCENE_NODE = "scene"
_CAMERA_NODE = "/Cameras/default/rotated/<object>"
_URL_SCHEME = re.compile(r"\b(https?|wss?|tcp)://")


def _import_meshcat() -> Any:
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


class _SceneRecorder:
    """In-process stand-in for a meshcat server's window: it keeps the scene tree.

    It offers what ``meshcat.Visualizer`` asks of a window (``send``, ``get_scene``),
    so the scene is built exactly as for a live viewer, with no process or socket.
    Its :meth:`get_scene` inlines meshcat's viewer script and replays the recorded
    commands synchronously, objects first and the animation last.
    """

    web_url = None

    def __init__(self) -> None:
        from meshcat.servers.tree import SceneTree

        self.tree = SceneTree()
        self.animation: bytes | None = None

    def send(self, command: Any) -> None:
        """Record one meshcat command, as a server would."""
        import umsgpack
        from meshcat.servers.tree import SceneTree, find_node

        data = command.lower()
        packed = umsgpack.packb(data)
        path = [entry for entry in data["path"].split("/") if entry]
        kind = data["type"]
        if kind == "set_animation":
            self.animation = packed
        elif kind == "delete":
            if path:
                find_node(self.tree, path[:-1]).pop(path[-1], None)
            else:
                self.tree = SceneTree()
        else:
            node = find_node(self.tree, path)
            if kind == "set_object":
                node.object, node.properties = packed, []
            elif kind == "set_transform":
                node.transform = packed
            elif kind == "set_property":
                node.properties.append(packed)

    def get_scene(self) -> str:
        """Return the scene as one self-contained HTML page that plays offline."""
        import meshcat
        from meshcat.servers.tree import walk

        blobs: list[bytes] = []
        for node in walk(self.tree):
            if node.object is not None:
                blobs.append(node.object)
            blobs.extend(node.properties)
            if node.transform is not None:
                blobs.append(node.transform)
        if self.animation is not None:
            blobs.append(self.animation)
        commands = "\n".join(
            f'_cmd("{base64.b64encode(blob).decode("ascii")}");' for blob in blobs
        )
        viewer_root = Path(meshcat.__file__).parent / "viewer" / "dist"
        script = (viewer_root / "main.min.js").read_text(encoding="utf-8")
        # The script names two URLs, in string literals only: the XHTML namespace and
        # the default WebSocket address (unused offline). "\/" is "/" in a JS string,
        # so escaping the slashes keeps their values and leaves no address in the file.
        script = _URL_SCHEME.sub(lambda match: match.group(1) + r":\/\/", script)
        return _HTML.format(script=script, commands=commands)

    def close(self) -> None:
        """Nothing to release."""


_HTML = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>brachio: MeshCat</title>
<style>body {{ margin: 0; }} #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>
{script}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
function _cmd(b64) {{
  var text = atob(b64), bytes = new Uint8Array(text.length);
  for (var i = 0; i < text.length; i++) bytes[i] = text.charCodeAt(i);
  viewer.handle_command_bytearray(bytes);
}}
{commands}
</script>
</body>
</html>
"""


def _start_server(timeout: float) -> tuple[subprocess.Popen, str, Path]:
    """Start :mod:`brachio.viz._server`; return the process, its ZMQ URL and log folder.

    Raises:
        ViewerError: The process exited, or did not print its URLs within ``timeout``.
    """
    logs = Path(tempfile.mkdtemp(prefix="brachio-meshcat-"))
    stdout = open(logs / "stdout", "wb")
    stderr = open(logs / "stderr", "wb")
    try:
        process = subprocess.Popen(
            _SERVER_COMMAND,
            stdin=subprocess.DEVNULL,
            stdout=stdout,
            stderr=stderr,
            start_new_session=True,  # its own process group, killed as one in close()
        )
    except OSError as error:
        raise ViewerError(f"cannot run {_SERVER_COMMAND[0]!r}: {error}") from None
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
                _stop(process)
            why = (
                f"the server exited with code {code}"
                if code is not None
                else f"the server printed no URL within {timeout:g} s"
            )
            tail = (logs / "stderr").read_text(errors="replace").strip()[-800:]
            shutil.rmtree(logs, ignore_errors=True)
            raise ViewerError(why + (f":\n{tail}" if tail else ""))
        time.sleep(0.05)


def _probe(zmq_url: str, timeout: float) -> None:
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


def _stop(process: subprocess.Popen) -> None:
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


def frame_indices(t: np.ndarray, fps: float) -> np.ndarray:
    """Indices of the samples shown at about ``fps`` frames per second.

    Args:
        t: Sample times [s], increasing, evenly spaced.
        fps: Wanted frame rate [1/s]; every sample is kept when they are sparser.

    Returns:
        Increasing indices into ``t``, starting with 0 and ending with the last sample.
    """
    if not (math.isfinite(fps) and fps > 0):
        raise ValueError(f"fps = {fps!r}: must be a positive number of frames per second")
    if len(t) < 2:
        return np.zeros(len(t), dtype=int)
    dt = float(t[1] - t[0])
    step = max(1, int(round(1.0 / (fps * dt))))
    indices = np.arange(0, len(t), step)
    if indices[-1] != len(t) - 1:
        indices = np.append(indices, len(t) - 1)
    return indices


class Viewer:
    r"""A Meshcat scene of a planar brachiation robot, its line, target and hand path.

    Attributes:
        robot: The robot drawn; its URDF's visuals are what Meshcat shows.
        target: Target grasp point (x, y) [m] in the plane, or None.
        live: True when a Meshcat server backs the viewer.
        url: Address of the viewer page (live viewers), e.g.
            ``http://127.0.0.1:7000/static/``; None otherwise.
        visualizer: Pinocchio's ``MeshcatVisualizer`` on ``robot.model``.
        meshcat: The ``meshcat.Visualizer`` at the root of the scene (``/meshcat``).
        centre: Planar point (x, y) [m] shown at the centre of the picture.
        distance: Distance [m] of the camera from the plane.
    """

    def __init__(
        self,
        robot: Robot | None = None,
        *,
        target: Sequence[float] | None = None,
        live: bool = True,
        zmq_url: str | None = None,
        start_timeout: float = 15.0,
        obstacles: Sequence[Any] = (),
        collisions: bool = False,
        line: Any = None,
    ) -> None:
        """Build the scene, starting or joining a Meshcat server when ``live``.

        Args:
            robot: The robot; the paper's (Table 1) when omitted.
            target: Target grasp point (x, y) [m], drawn as a marker; none when omitted.
            live: Start a Meshcat server on 127.0.0.1 (or join ``zmq_url``); when
                False, record the scene in-process for :meth:`static_html`.
            zmq_url: ZMQ address of a running ``meshcat-server`` to join instead of
                starting one, e.g. ``tcp://127.0.0.1:6000``.
            start_timeout: Time allowed to the server to start or answer [s].
            obstacles: Spheres (:class:`brachio.line.Sphere`) to draw, in the plane.
            collisions: Also draw the links' collision shapes (the URDF's
                ``<collision>`` geometry), translucent over the visuals.
            line: A :class:`brachio.line.Line` to draw: the line over its grasp points,
                a mark at each, and its spheres; travel runs animate along it.

        Raises:
            ViewerError: The server could not be started or did not answer.
            URDFError: A mesh of the robot's URDF cannot be found.
        """
        meshcat = _import_meshcat()
        from pinocchio.visualize import MeshcatVisualizer

        self.robot = Robot() if robot is None else robot
        visual_model = self.robot.visual_model()  # before any server: a missing mesh starts none
        self.target = None if target is None else (float(target[0]), float(target[1]))
        self.live = live
        self._process: subprocess.Popen | None = None
        self._logs: Path | None = None
        if live:
            if zmq_url is None:
                self._process, zmq_url, self._logs = _start_server(start_timeout)
            try:
                _probe(zmq_url, start_timeout)
                window = meshcat.visualizer.ViewerWindow(
                    zmq_url=zmq_url, start_server=False, server_args=[]
                )
            except Exception:
                self._shutdown_server()
                raise
            atexit.register(self.close)
        else:
            window = _SceneRecorder()
        self._window = window
        self.url: str | None = getattr(window, "web_url", None)
        self.meshcat = meshcat.Visualizer(window=window)

        model = self.robot.model
        collision_model = self.robot.collision_model() if collisions else None
        self.visualizer = MeshcatVisualizer(model, collision_model, visual_model)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # meshcat 0.3 has get_image; no need to say
            self.visualizer.initViewer(viewer=self.meshcat)
        self.visualizer.loadViewerModel(rootNodeName=_ROBOT_NODE)
        if collisions:
            self.visualizer.displayCollisions(True)
        self.line = line
        self._build_scene()
        self.draw_spheres(tuple(obstacles) + (tuple(line.obstacles) if line is not None else ()))
        if line is not None:
            self.draw_grasps(line)
        self.frame(np.array([[-self._reach(), -self._reach()], [self._reach(), 0.0]]))
        self.display(np.zeros(model.nq))

    # Scene ----------------------------------------------------------------------------

    def _build_scene(self) -> None:
        """Background, no grid or axes, the line and the target marker."""
        import meshcat.geometry as mg
        import meshcat.transformations as tf

        self.meshcat["/Background"].set_property("top_color", [1.0, 1.0, 1.0])
        self.meshcat["/Background"].set_property("bottom_color", [1.0, 1.0, 1.0])
        self.meshcat["/Grid"].set_property("visible", False)
        self.meshcat["/Axes"].set_property("visible", False)
        scene = self.meshcat[_SCENE_NODE]
        line = scene["line"]
        line.set_object(
            mg.Cylinder(LINE_LENGTH * self._scale, LINE_RADIUS * self._scale),
            mg.MeshLambertMaterial(color=LINE_COLOR),
        )
        # meshcat's cylinders lie along y: turn this one along x, then into the plane.
        in_plane = self._in_plane()
        line.set_transform(in_plane @ tf.rotation_matrix(math.pi / 2.0, [0.0, 0.0, 1.0]))
        if self.target is not None:
            # A purple cross in the plane: its arms stick out from under a hand that
            # sits on the target, and being in the plane it shows no parallax.
            centre = tf.translation_matrix(self._world(np.array(self.target)))
            size = TARGET_RADIUS * self._scale
            for i, angle in enumerate((math.pi / 4.0, -math.pi / 4.0)):
                arm = scene["target"][f"arm{i}"]
                arm.set_object(
                    mg.Box([4.0 * size, 0.3 * size, 0.3 * size]),
                    mg.MeshLambertMaterial(color=TARGET_COLOR),
                )
                arm.set_transform(centre @ tf.rotation_matrix(angle, -self._normal) @ in_plane)

    @property
    def _scale(self) -> float:
        """Size of the scene's marks relative to the brachiator's (reach 2.5 m): 1 for it."""
        return self._reach() / 2.5

    def _reach(self) -> float:
        """Radius [m] of the disc around the grip that the robot can occupy."""
        points = self._planar_extent(np.zeros(self.robot.model.nq))
        # At q = 0 every link of the brachiator points along +x from its joint (for
        # another robot, straight out too): its farthest point from the origin.
        return float(np.max(np.linalg.norm(points, axis=1)))

    @property
    def _normal(self) -> np.ndarray:
        """Unit normal n = e1 × e2 of the plane of motion (the joint axis)."""
        e1, e2 = self.robot.plane
        return np.cross(e1, e2)

    def _in_plane(self) -> np.ndarray:
        """4×4 rotation taking world x, y, z to e1, −n, e2: the x–z plane onto the robot's.

        The identity for the brachiator, whose plane is the world x–z plane.
        """
        e1, e2 = self.robot.plane
        turn = np.eye(4)
        turn[:3, :3] = np.column_stack([e1, -self._normal, e2])
        return turn

    def _world(self, points: np.ndarray) -> np.ndarray:
        """World points [m] of planar points (x, y) [m], shape (..., 3)."""
        return np.asarray(points, dtype=float) @ self.robot.plane

    def _planar_extent(self, q: np.ndarray) -> np.ndarray:
        """Planar points [m] that bound the robot's visuals at ``q``, shape (n, 2)."""
        viz = self.visualizer
        pin.forwardKinematics(viz.model, viz.data, q)
        pin.updateGeometryPlacements(viz.model, viz.data, viz.visual_model, viz.visual_data)
        points = []
        for index, geometry in enumerate(viz.visual_model.geometryObjects):
            placement = viz.visual_data.oMg[index]
            shape = geometry.geometry
            half = getattr(shape, "halfLength", None)
            if half is not None:  # a cylinder: both ends of its axis
                axis = placement.rotation[:, 2] * half
                points += [placement.translation + axis, placement.translation - axis]
            else:
                points.append(placement.translation)
        return np.asarray(points) @ self.robot.plane.T

    def frame(self, bounds: np.ndarray) -> None:
        r"""Aim the camera so that the planar box ``bounds`` fills the picture.

        Args:
            bounds: ``[[x_min, y_min], [x_max, y_max]]`` in the plane [m]; a margin of
                :data:`MARGIN` is added. The camera distance is fitted for a window of
                aspect :data:`ASPECT` and meshcat's field of view :data:`FOV`.
        """
        low = np.asarray(bounds[0], dtype=float) - MARGIN
        high = np.asarray(bounds[1], dtype=float) + MARGIN
        self.centre = (low + high) / 2.0
        half_width, half_height = (high - low) / 2.0
        tangent = math.tan(math.radians(FOV) / 2.0)
        self.distance = float(max(half_height, half_width / ASPECT) / tangent)
        # Turn the robot's plane into meshcat's x–z plane (e1 → x, e2 → z, n → −y) and
        # bring the centre to the origin; for the brachiator the turn is the identity.
        shift = self._in_plane().T
        shift[:3, 3] = -shift[:3, :3] @ self._world(self.centre)
        self.meshcat.set_transform(shift)
        # The camera sits in meshcat's y-up "rotated" frame: local (0, 0, d) is world
        # (0, -d, 0), on the −y side of the plane, looking at the origin.
        self.meshcat[_CAMERA_NODE].set_property("position", [0.0, 0.0, self.distance])

    def frame_trajectory(self, trajectory: Trajectory, samples: int = 60) -> None:
        """Frame the whole run: every link and hand over ``samples`` instants, the grip
        and the target."""
        picks = np.unique(np.linspace(0, len(trajectory.q) - 1, samples).astype(int))
        q, roots = self._poses(trajectory)
        points = [self._planar_extent(q[k]) + (0.0 if roots is None else roots[k]) for k in picks]
        points.append(np.zeros((1, 2)) if roots is None else roots)
        if self.target is not None:
            points.append(np.array([self.target]))
        points = np.vstack(points)
        self.frame(np.array([points.min(axis=0), points.max(axis=0)]))

    def display(self, q: np.ndarray) -> None:
        """Place the robot at joint angles ``q`` [rad], shape (nq,)."""
        self.visualizer.display(np.asarray(q, dtype=float))

    def draw_path(self, points: np.ndarray, name: str = "path") -> None:
        """Draw the planar polyline ``points`` (x, y) [m], shape (n, 2), as a line."""
        import meshcat.geometry as mg

        node = self.meshcat[_SCENE_NODE][name]
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        if len(points) < 2:
            node.delete()
            return
        node.set_object(
            mg.Line(
                mg.PointsGeometry(self._world(points).T.astype(np.float32)),
                mg.LineBasicMaterial(color=PATH_COLOR),
            )
        )

    def draw_spheres(self, spheres: Sequence[Any]) -> None:
        """Draw the obstacles ``spheres`` (:class:`brachio.line.Sphere`: centre (x, y), radius [m])."""
        import meshcat.geometry as mg
        import meshcat.transformations as tf

        node = self.meshcat[_SCENE_NODE]["obstacles"]
        node.delete()
        for k, sphere in enumerate(spheres):
            item = node[f"sphere{k}"]
            item.set_object(mg.Sphere(float(sphere.radius)), mg.MeshLambertMaterial(color=SPHERE_COLOR))
            item.set_transform(tf.translation_matrix(self._world(np.array([sphere.x, sphere.y]))))

    def draw_grasps(self, line: Any) -> None:
        """The line over all its grasp points (1 m beyond the ends) and a dark mark at each grasp."""
        import meshcat.geometry as mg
        import meshcat.transformations as tf

        scene = self.meshcat[_SCENE_NODE]
        start, end = line.grasps[0] - 1.0, line.grasps[-1] + 1.0
        middle = self._world(np.array([(start + end) / 2.0, line.y]))
        scene["line"].set_object(
            mg.Cylinder(end - start, LINE_RADIUS * self._scale), mg.MeshLambertMaterial(color=LINE_COLOR)
        )
        turn = self._in_plane() @ tf.rotation_matrix(math.pi / 2.0, [0.0, 0.0, 1.0])
        scene["line"].set_transform(tf.translation_matrix(middle) @ turn)
        for i, x in enumerate(line.grasps):
            mark = scene["grasps"][f"{i:03d}"]
            mark.set_object(mg.Sphere(1.6 * LINE_RADIUS * self._scale), mg.MeshLambertMaterial(color=PATH_COLOR))
            mark.set_transform(tf.translation_matrix(self._world(np.array([x, line.y]))))

    def _poses(self, trajectory: Trajectory) -> tuple[np.ndarray, np.ndarray | None]:
        """Angles per sample of the viewer's robot, and its root's planar position [m] per sample
        for a travel run (None for a run with a fixed root)."""
        if getattr(trajectory, "grip", None) is None or self.robot.params is None:
            return np.asarray(trajectory.q, dtype=float), None
        from brachio.travel import canonical_poses

        return canonical_poses(trajectory)

    def _place_root(self, viewer: Any, root: np.ndarray | None) -> None:
        """Move the robot's root to the planar point ``root`` [m] (a travel's grip)."""
        if root is not None:
            import meshcat.transformations as tf

            viewer[_ROBOT_NODE].set_transform(tf.translation_matrix(self._world(root)))

    # Playback -------------------------------------------------------------------------

    def _hand_path(self, trajectory: Trajectory) -> np.ndarray:
        """Planar swing hand positions [m] along the run, shape (K+1, 2)."""
        ee = getattr(trajectory, "ee", None)
        if ee is not None and len(ee) == len(trajectory.q):
            return np.asarray(ee, dtype=float)
        return np.array([self.robot.end_effector(q) for q in trajectory.q])

    def wait(self) -> None:
        """Block until a browser has the viewer page open (live viewers)."""
        if self.live:
            self.meshcat.wait()

    def play(
        self,
        trajectory: Trajectory,
        speed: float = 1.0,
        fps: float = DEFAULT_FPS,
        path: bool = True,
        reframe: bool = True,
    ) -> None:
        """Play ``trajectory`` in real time (scaled by ``speed``), drawing the hand path.

        Args:
            trajectory: The run; only ``t`` and ``q`` (and ``ee`` if present) are read.
            speed: Playback rate; 1 is real time, 0.5 half speed.
            fps: Frames sent per second of simulated time [1/s].
            path: Draw the swing hand's path as it goes.
            reframe: Frame the camera on the whole run first.
        """
        if not (math.isfinite(speed) and speed > 0):
            raise ValueError(f"speed = {speed!r}: must be a positive playback rate")
        if reframe:
            self.frame_trajectory(trajectory)
        hand = self._hand_path(trajectory)
        q, roots = self._poses(trajectory)
        t = np.asarray(trajectory.t, dtype=float)
        start = time.perf_counter()
        for k in frame_indices(t, fps):
            delay = start + (t[k] - t[0]) / speed - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            self.display(q[k])
            self._place_root(self.meshcat, None if roots is None else roots[k])
            if path:
                self.draw_path(hand[: k + 1])

    def animation(self, trajectory: Trajectory, fps: float = DEFAULT_FPS) -> Any:
        """A ``meshcat.animation.Animation`` of the run, one frame per kept sample.

        The robot's links move frame by frame; the swing hand's path appears piece by
        piece (a segment per frame, shown from its frame on).

        Args:
            trajectory: The run; ``t`` and ``q`` are read.
            fps: Frame rate [1/s]; the samples are decimated to it (see
                :func:`frame_indices`). Animation time is simulated time.
        """
        import meshcat.animation

        t = np.asarray(trajectory.t, dtype=float)
        picks = frame_indices(t, fps)
        rate = 1.0 / float(t[picks[1]] - t[picks[0]]) if len(picks) > 1 else fps
        animation = meshcat.animation.Animation(default_framerate=rate)
        hand = self._hand_path(trajectory)
        q, roots = self._poses(trajectory)
        segments = self.meshcat[_SCENE_NODE]["path"]
        segments.delete()
        live_viewer = self.visualizer.viewer
        try:
            for n, k in enumerate(picks):
                frame_time = float((t[k] - t[0]) * rate)
                with animation.at_frame(self.meshcat, frame_time) as frame:
                    self.visualizer.viewer = frame
                    self.visualizer.display(q[k])
                    self._place_root(frame, None if roots is None else roots[k])
                    if n > 0:
                        name = f"{_SCENE_NODE}/path/{n:05d}"
                        frame[name].set_property("visible", "boolean", True)
                if n > 0:
                    self.draw_path(hand[picks[n - 1] : k + 1], name=f"path/{n:05d}")
                    segments[f"{n:05d}"].set_property("visible", False)
                    with animation.at_frame(self.meshcat, 0) as first:
                        first[f"{_SCENE_NODE}/path/{n:05d}"].set_property(
                            "visible", "boolean", False
                        )
        finally:
            self.visualizer.viewer = live_viewer
        return animation

    def set_animation(
        self, trajectory: Trajectory, fps: float = DEFAULT_FPS, play: bool = True
    ) -> None:
        """Load the run's :meth:`animation` into the viewer (its "Animations" panel).

        Args:
            trajectory: The run.
            fps: Frame rate [1/s].
            play: Start playing at once (once, holding the last frame).
        """
        self.frame_trajectory(trajectory)
        q, roots = self._poses(trajectory)
        self.display(q[0])
        self._place_root(self.meshcat, None if roots is None else roots[0])
        self.meshcat.set_animation(self.animation(trajectory, fps), play=play, repetitions=1)

    def static_html(self) -> str:
        """The scene (and its animation, if set) as one self-contained HTML page."""
        return self.meshcat.static_html()

    # Lifetime -------------------------------------------------------------------------

    def _shutdown_server(self) -> None:
        if self._process is not None:
            _stop(self._process)
            self._process = None
        if self._logs is not None:  # the server's log folder in the temporary directory
            shutil.rmtree(self._logs, ignore_errors=True)
            self._logs = None

    def close(self) -> None:
        """Disconnect and stop the server this viewer started, if any. Idempotent."""
        socket = getattr(self._window, "zmq_socket", None)
        if socket is not None and not socket.closed:
            socket.close(linger=0)
        self._shutdown_server()
        if self.live:
            atexit.unregister(self.close)

    def __enter__(self) -> "Viewer":
        return self

    def __exit__(self, *exc_info: Any) -> None:
        self.close()

    def __repr__(self) -> str:
        where = self.url if self.live else "in-process recorder"
        return f"Viewer({self.robot!r}, {where})"


def _target(trajectory: Trajectory, target: Sequence[float] | None) -> Sequence[float] | None:
    """The target given, else the one in the trajectory's meta, else None."""
    if target is not None:
        return target
    meta = getattr(trajectory, "meta", None) or {}
    found = meta.get("target")
    return None if found is None else tuple(found)


def play(
    trajectory: Trajectory,
    robot: Robot | None = None,
    speed: float = 1.0,
    *,
    target: Sequence[float] | None = None,
    fps: float = DEFAULT_FPS,
    viewer: Viewer | None = None,
    wait: bool = False,
    line: Any = None,
) -> Viewer:
    """Play ``trajectory`` in real time in a live Meshcat viewer; the URL is printed.

    Args:
        trajectory: The run to play.
        robot: The robot that ran it; the paper's (Table 1) when omitted.
        speed: Playback rate; 1 is real time.
        target: Target grasp point (x, y) [m]; ``trajectory.meta["target"]`` if any.
        fps: Frames sent per second of simulated time [1/s].
        viewer: A live viewer to reuse; a new one (and its server) otherwise.
        wait: Block until a browser has the page open before playing.
        line: The :class:`brachio.line.Line` of a travel run.

    Returns:
        The viewer, still open, with the run also loaded in its "Animations" panel
        for replay; call ``close()`` on it to stop its server.

    Raises:
        ViewerError: No Meshcat server could be started.
    """
    if viewer is None:
        viewer = Viewer(robot, target=_target(trajectory, target), live=True, line=line)
    print(f"brachio: Meshcat viewer at {viewer.url}", flush=True)
    if wait:
        print("brachio: waiting for a browser to open it...", flush=True)
        viewer.wait()
    viewer.play(trajectory, speed=speed, fps=fps)
    viewer.set_animation(trajectory, fps=fps, play=False)
    q, roots = viewer._poses(trajectory)
    viewer.display(q[-1])
    viewer._place_root(viewer.meshcat, None if roots is None else roots[-1])
    viewer.draw_path(viewer._hand_path(trajectory))
    return viewer


def export_html(
    trajectory: Trajectory,
    path: str | PathLike,
    robot: Robot | None = None,
    fps: float = DEFAULT_FPS,
    *,
    target: Sequence[float] | None = None,
    line: Any = None,
) -> Path:
    """Write ``trajectory`` as one standalone HTML animation that plays offline.

    No server is started: the scene is recorded in-process and saved with meshcat's
    ``static_html()``, its viewer script inlined and no network address in the file.
    The animation plays once on load (simulated time = animation time) and holds the
    last frame; the page's "Animations" panel replays it.

    Args:
        trajectory: The run.
        path: The HTML file to write.
        robot: The robot that ran it; the paper's (Table 1) when omitted.
        fps: Frame rate of the animation [1/s]; samples are decimated to it.
        target: Target grasp point (x, y) [m]; ``trajectory.meta["target"]`` if any.
        line: The :class:`brachio.line.Line` of a travel run, drawn with its grasps and spheres.

    Returns:
        The path written.
    """
    viewer = Viewer(robot, target=_target(trajectory, target), live=False, line=line)
    viewer.set_animation(trajectory, fps=fps, play=True)
    path = Path(path)
    write_text(path, viewer.static_html())  # atomically: brachio.io
    return path
