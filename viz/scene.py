r"""What a viewer draws around the robot, in the robot's plane: the line, the target, the grasps, the spheres, the hand's path.

:class:`PlanarScene` is the part of :class:`brachio.viz.viewer.Viewer` that maps the
robot's plane (basis e1, e2, normal n = e1 × e2) into Meshcat's world and draws the
scene's marks there; it reads the viewer's ``robot``, ``meshcat``, ``visualizer`` and
``target``. Marks are sized for the brachiator (reach 2.5 m) and scaled with a robot's reach.
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np
import pinocchio as pin

ROBOT_NODE = "brachiator"
"""The scene node of the robot's visuals."""

SCENE_NODE = "scene"
"""The scene node of the marks drawn around the robot."""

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


class PlanarScene:
    """The scene's marks and the plane's map into Meshcat's world (a base of the viewer)."""

    robot: Any
    meshcat: Any
    visualizer: Any
    target: tuple[float, float] | None

    # Scene ----------------------------------------------------------------------------

    def _build_scene(self) -> None:
        """Background, no grid or axes, the line and the target marker."""
        import meshcat.geometry as mg
        import meshcat.transformations as tf

        self.meshcat["/Background"].set_property("top_color", [1.0, 1.0, 1.0])
        self.meshcat["/Background"].set_property("bottom_color", [1.0, 1.0, 1.0])
        self.meshcat["/Grid"].set_property("visible", False)
        self.meshcat["/Axes"].set_property("visible", False)
        scene = self.meshcat[SCENE_NODE]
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

    def draw_path(self, points: np.ndarray, name: str = "path") -> None:
        """Draw the planar polyline ``points`` (x, y) [m], shape (n, 2), as a line."""
        import meshcat.geometry as mg

        node = self.meshcat[SCENE_NODE][name]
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

        node = self.meshcat[SCENE_NODE]["obstacles"]
        node.delete()
        for k, sphere in enumerate(spheres):
            item = node[f"sphere{k}"]
            item.set_object(mg.Sphere(float(sphere.radius)), mg.MeshLambertMaterial(color=SPHERE_COLOR))
            item.set_transform(tf.translation_matrix(self._world(np.array([sphere.x, sphere.y]))))

    def draw_grasps(self, line: Any) -> None:
        """The line over all its grasp points (1 m beyond the ends) and a dark mark at each grasp."""
        import meshcat.geometry as mg
        import meshcat.transformations as tf

        scene = self.meshcat[SCENE_NODE]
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

    def _place_root(self, viewer: Any, root: np.ndarray | None) -> None:
        """Move the robot's root to the planar point ``root`` [m] (a travel's grip)."""
        if root is not None:
            import meshcat.transformations as tf

            viewer[ROBOT_NODE].set_transform(tf.translation_matrix(self._world(root)))


__all__ = ["PlanarScene", "ROBOT_NODE", "SCENE_NODE"]
