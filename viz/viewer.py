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
  (:mod:`brachio.viz.meshcat_process`), or an existing one given by its ``zmq_url``. Open the
  printed URL in a browser; :meth:`Viewer.play` then plays a trajectory in real time.
- ``live=False``: an in-process recorder of the scene, no server and no socket, from
  which :meth:`Viewer.static_html` writes one self-contained HTML file (meshcat's
  viewer script inlined, no network address). :func:`brachio.viz.playback.export_html` uses it.

The server process is :mod:`brachio.viz.meshcat_process`, the in-process recorder
:mod:`brachio.viz.scene_recorder`, the marks around the robot :mod:`brachio.viz.scene`,
and :func:`~brachio.viz.playback.play` and :func:`~brachio.viz.playback.export_html`
(:mod:`brachio.viz.playback`) the two ways to show a run. This module does not simulate
or solve: it only reads ``Trajectory.q`` (and ``t``).
"""

from __future__ import annotations

import atexit
import math
import shutil
import subprocess
import time
import warnings
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from brachio.exceptions import ViewerError
from brachio.robot import Robot
from brachio.trajectory import Trajectory

from . import meshcat_process
from .scene import ROBOT_NODE, SCENE_NODE, PlanarScene
from .scene_recorder import SceneRecorder

__all__ = ["Viewer", "ViewerError", "frame_indices"]

FOV = 75.0
"""Vertical field of view of meshcat's default perspective camera [deg]."""

ASPECT = 1.5
"""Width / height of the window the camera distance is fitted for."""

MARGIN = 0.3
"""Free space kept around the framed run [m]."""

DEFAULT_FPS = 30.0
"""Frame rate of playback and of exported animations [1/s]."""

_CAMERA_NODE = "/Cameras/default/rotated/<object>"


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


class Viewer(PlanarScene):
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
        meshcat = meshcat_process.import_meshcat()
        from pinocchio.visualize import MeshcatVisualizer

        self.robot = Robot() if robot is None else robot
        visual_model = self.robot.visual_model()  # before any server: a missing mesh starts none
        self.target = None if target is None else (float(target[0]), float(target[1]))
        self.live = live
        self._process: subprocess.Popen | None = None
        self._logs: Path | None = None
        if live:
            if zmq_url is None:
                self._process, zmq_url, self._logs = meshcat_process.start_server(start_timeout)
            try:
                meshcat_process.probe(zmq_url, start_timeout)
                window = meshcat.visualizer.ViewerWindow(
                    zmq_url=zmq_url, start_server=False, server_args=[]
                )
            except Exception:
                self._shutdown_server()
                raise
            atexit.register(self.close)
        else:
            window = SceneRecorder()
        self._window = window
        self.url: str | None = getattr(window, "web_url", None)
        self.meshcat = meshcat.Visualizer(window=window)

        model = self.robot.model
        collision_model = self.robot.collision_model() if collisions else None
        self.visualizer = MeshcatVisualizer(model, collision_model, visual_model)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # meshcat 0.3 has get_image; no need to say
            self.visualizer.initViewer(viewer=self.meshcat)
        self.visualizer.loadViewerModel(rootNodeName=ROBOT_NODE)
        if collisions:
            self.visualizer.displayCollisions(True)
        self.line = line
        self._build_scene()
        self.draw_spheres(tuple(obstacles) + (tuple(line.obstacles) if line is not None else ()))
        if line is not None:
            self.draw_grasps(line)
        self.frame(np.array([[-self._reach(), -self._reach()], [self._reach(), 0.0]]))
        self.display(np.zeros(model.nq))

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

    def _poses(self, trajectory: Trajectory) -> tuple[np.ndarray, np.ndarray | None]:
        """Angles per sample of the viewer's robot, and its root's planar position [m] per sample
        for a travel run (None for a run with a fixed root)."""
        if getattr(trajectory, "grip", None) is None or self.robot.params is None:
            return np.asarray(trajectory.q, dtype=float), None
        from brachio.travel import canonical_poses

        return canonical_poses(trajectory)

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
        segments = self.meshcat[SCENE_NODE]["path"]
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
                        name = f"{SCENE_NODE}/path/{n:05d}"
                        frame[name].set_property("visible", "boolean", True)
                if n > 0:
                    self.draw_path(hand[picks[n - 1] : k + 1], name=f"path/{n:05d}")
                    segments[f"{n:05d}"].set_property("visible", False)
                    with animation.at_frame(self.meshcat, 0) as first:
                        first[f"{SCENE_NODE}/path/{n:05d}"].set_property(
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
            meshcat_process.stop(self._process)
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


