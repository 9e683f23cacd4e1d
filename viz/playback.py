"""Play a run in a live Meshcat viewer, or write it as one standalone HTML animation."""

from __future__ import annotations

from os import PathLike
from pathlib import Path
from typing import Any, Sequence

from brachio.io import write_text
from brachio.robot import Robot
from brachio.trajectory import Trajectory

from .viewer import DEFAULT_FPS, Viewer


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
    collisions: bool = False,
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
        collisions: Also draw the links' collision capsules (a new viewer only).

    Returns:
        The viewer, still open, with the run also loaded in its "Animations" panel
        for replay; call ``close()`` on it to stop its server.

    Raises:
        ViewerError: No Meshcat server could be started.
    """
    if viewer is None:
        viewer = Viewer(robot, target=_target(trajectory, target), live=True, line=line, collisions=collisions)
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
    collisions: bool = False,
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
        collisions: Also draw the links' collision capsules (the URDF's ``<collision>``
            cylinders), translucent over the visuals.

    Returns:
        The path written.
    """
    viewer = Viewer(robot, target=_target(trajectory, target), live=False, line=line, collisions=collisions)
    viewer.set_animation(trajectory, fps=fps, play=True)
    path = Path(path)
    write_text(path, viewer.static_html())  # atomically: brachio.io
    return path


__all__ = ["export_html", "play"]
