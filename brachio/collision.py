r"""Clearance between the robot's links and spheres on the line, with its gradient in θ.

Each link's collision shape is a *capsule*: the segment :math:`[a, b]` from the link's
joint to its tip, swept by a ball of radius :math:`r_c`. The URDF (``brachio.urdf``)
writes it as a ``<collision>`` cylinder of that radius along the link, since URDF has no
capsule element; :func:`capsules` reads Pinocchio's collision ``GeometryModel`` and takes
each cylinder's axis as the segment (the capsule holds the cylinder, so a clearance
measured to it is on the safe side by at most the end caps).

An obstacle is a :class:`brachio.line.Sphere` of centre :math:`c` and radius :math:`r_s` in the
robot's plane. The signed clearance of capsule and sphere, in the plane (both centre
lines lie in it), is

.. math::

    d(\theta) = \lVert p^*(\theta) - c \rVert - r_c - r_s, \qquad
    p^* = a + t^*(b - a), \quad
    t^* = \operatorname{clip}\!\left(\frac{(c - a)\cdot(b - a)}{\lVert b - a\rVert^2}, 0, 1\right),

and, as :math:`t^*` minimises the distance over the segment (its own derivative drops
out at an interior minimum, and it is constant where clipped),

.. math::

    \frac{\partial d}{\partial\theta} = n^T\left((1 - t^*)J_a + t^* J_b\right), \qquad
    n = \frac{p^* - c}{\lVert p^* - c\rVert},

with :math:`J_a, J_b` the planar Jacobians of the segment's end points, from
Pinocchio's joint Jacobians: a point p fixed to joint i moves with
:math:`J_p = J_v - [p - o_i]_\times J_\omega` (LOCAL_WORLD_ALIGNED, at the joint's
origin :math:`o_i`). The gradient is undefined where :math:`p^* = c` (the sphere's centre
on the link's axis, far inside it); there it is taken as zero.

Positions are planar (x, y) = (world x, world z) in [m], as everywhere in brachio
(``docs/design.md``), in the frame of the robot's model (its grip at the origin).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import pinocchio as pin

from .exceptions import URDFError
from .line import Line, Sphere, closest_on_segment
from .params import RobotParams
from .plant_steps import plant_steps
from .reroot import swapped_params
from .robot import Robot
from .urdf_loading import revolute_axis



@dataclass(frozen=True)
class Capsule:
    """A link's collision capsule, fixed to one joint of the model.

    Attributes:
        name: The geometry's name in the collision model (e.g. ``"body_0"``).
        joint: Index of the Pinocchio joint that carries it.
        a, b: End points of its segment in that joint's frame [m], shape (3,).
        radius: Radius of the swept ball [m].
    """

    name: str
    joint: int
    a: np.ndarray
    b: np.ndarray
    radius: float


def capsules(robot: Robot) -> tuple[Capsule, ...]:
    """The collision capsules of ``robot``, from its URDF's ``<collision>`` cylinders.

    Raises:
        URDFError: A collision geometry is not a cylinder or a capsule.
    """
    cached = robot.__dict__.get("_capsules")
    if cached is not None and cached[0] is robot.model:
        return cached[1]
    geometry = robot.collision_model()
    found = []
    for item in geometry.geometryObjects:
        shape = item.geometry
        if not hasattr(shape, "halfLength"):
            raise URDFError(
                f"collision geometry {item.name!r} is a {type(shape).__name__}: brachio.collision "
                "reads cylinders (or capsules) along the links"
            )
        axis = item.placement.rotation[:, 2] * shape.halfLength
        centre = item.placement.translation
        found.append(Capsule(item.name, int(item.parentJoint), centre - axis, centre + axis, float(shape.radius)))
    robot.__dict__["_capsules"] = (robot.model, tuple(found))  # read once per model: a control call builds rows
    return tuple(found)


class Clearance:
    r"""Signed clearances :math:`d_{ks}(\theta)` of every capsule k to every sphere s.

    Rows are capsule-major: row ``k * len(spheres) + s``.

    Args:
        robot: The robot; its collision capsules are read once (:func:`capsules`).
        spheres: The obstacles, in the robot model's frame.
    """

    def __init__(self, robot: Robot, spheres: Sequence[Sphere]) -> None:
        self.robot = robot
        self.capsules = capsules(robot)
        self.spheres = tuple(spheres)
        self._centres = np.array([s.center for s in self.spheres]).reshape(-1, 2)
        self._radii = np.array([[c.radius + s.radius for s in self.spheres] for c in self.capsules])
        self._data = robot.model.createData()
        # Per capsule: the joints that move it (its joint and their ancestors) and the sign
        # of each joint's axis along the plane's normal.
        model, normal = robot.model, np.cross(robot.plane[0], robot.plane[1])
        pin.forwardKinematics(model, self._data, pin.neutral(model))
        self._chains = []
        for capsule in self.capsules:
            chain = [j for j in model.supports[capsule.joint] if j > 0]
            signs = [float(np.sign(self._data.oMi[j].rotation @ revolute_axis(model.joints[j], model.joints[j].shortname()) @ normal)) for j in chain]
            self._chains.append((chain, signs))

    @property
    def size(self) -> int:
        """Number of rows: capsules × spheres."""
        return len(self.capsules) * len(self.spheres)

    def _end_points(self, Q: np.ndarray, jacobians: bool):
        r"""Planar end points (K, C, 2, 2) at the angles ``Q`` (K, nq), and, if asked, their
        Jacobians (K, C, 2, 2, nq): a point p on a link moves with joint j, an ancestor of
        the link, as :math:`\partial p/\partial\theta_j = s_j\,(p - o_j)^\perp` (the
        joint's origin :math:`o_j`, :math:`(x, y)^\perp = (-y, x)`, :math:`s_j = \pm1` its
        axis along the plane's normal): one forward kinematics per knot, no Jacobian call."""
        model, data, plane = self.robot.model, self._data, self.robot.plane
        K, C = Q.shape[0], len(self.capsules)
        points = np.empty((K, C, 2, 2))
        origins = np.empty((K, model.njoints, 2))
        for k in range(K):
            pin.forwardKinematics(model, data, Q[k])
            for j in range(1, model.njoints):
                origins[k, j] = plane @ data.oMi[j].translation
            for c, capsule in enumerate(self.capsules):
                placement = data.oMi[capsule.joint]
                points[k, c, 0] = plane @ placement.act(capsule.a)
                points[k, c, 1] = plane @ placement.act(capsule.b)
        if not jacobians:
            return points, None
        jac = np.zeros((K, C, 2, 2, model.nv))
        for c, (chain, signs) in enumerate(self._chains):
            for joint, sign in zip(chain, signs):
                arm = points[:, c] - origins[:, None, joint]  # (K, 2 ends, 2)
                column = model.joints[joint].idx_v
                jac[:, c, :, 0, column] = -sign * arm[..., 1]
                jac[:, c, :, 1, column] = sign * arm[..., 0]
        return points, jac

    def _closest(self, points: np.ndarray, origin: np.ndarray | None = None):
        """Segment parameters t* (K, C, S), offsets p* − c (K, C, S, 2) and their norms (K, C, S)."""
        centres = self._centres if origin is None else self._centres - origin
        t, offset = closest_on_segment(points[:, :, 0, None, :], points[:, :, 1, None, :], centres)
        return t, offset, np.linalg.norm(offset, axis=-1)

    def distances(self, q: np.ndarray, origin: np.ndarray | None = None) -> np.ndarray:
        """Signed clearances [m] at the angles ``q``, shape (capsules·spheres,).

        ``origin``: where the model's root is in the spheres' frame [m] (a travel's grip), if not at (0, 0).
        """
        points, _ = self._end_points(np.asarray(q, dtype=float).reshape(1, -1), jacobians=False)
        _, _, norm = self._closest(points, None if origin is None else np.asarray(origin, dtype=float))
        return (norm[0] - self._radii).reshape(-1)

    def distances_and_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        r"""Signed clearances [m], shape (r,), and :math:`\partial d/\partial\theta` [m/rad], (r, nq)."""
        d, grad = self.batch(np.asarray(q, dtype=float).reshape(1, -1))
        return d[0], grad[0]

    def batch(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        r"""Clearances (K, r) [m] and their gradients (K, r, nq) [m/rad] at K sets of angles ``Q`` (K, nq)."""
        points, jac = self._end_points(np.asarray(Q, dtype=float), jacobians=True)
        t, offset, norm = self._closest(points)
        safe = np.where(norm > 0.0, norm, 1.0)
        normal = np.where(norm[..., None] > 0.0, offset / safe[..., None], 0.0)  # (K, C, S, 2)
        # J_{p*} = (1 − t) J_a + t J_b, per capsule and sphere: (K, C, S, 2, nq)
        jp = (1.0 - t)[..., None, None] * jac[:, :, None, 0] + t[..., None, None] * jac[:, :, None, 1]
        gradient = np.einsum("kcsi,kcsij->kcsj", normal, jp)
        K = Q.shape[0]
        return (norm - self._radii).reshape(K, -1), gradient.reshape(K, self.size, -1)


def trajectory_clearance(states, robots: Sequence[Robot], spheres: Sequence[Sphere]) -> np.ndarray:
    """The smallest clearance [m] of any link to any sphere at each state of a travel run.

    Args:
        states: A run of :func:`brachio.travel.travel` (its samples) or its
            :class:`brachio.plant_steps.PlantSteps` (every plant step): ``q`` (M, nq) in
            the holding root's coordinates, ``hand`` (M,) which root, ``grip`` (M, 2) where it hangs.
        robots: The robot rooted at each hand (index by ``hand``).
        spheres: The obstacles, in world coordinates.

    Returns:
        Shape (M,); inf where there is no sphere.
    """
    q, hands, grips = (np.asarray(a) for a in (states.q, states.hand, states.grip))
    out = np.full(len(q), np.inf)
    if not spheres:
        return out
    for hand in np.unique(hands):
        rows = np.flatnonzero(hands == hand)
        clearance = Clearance(robots[int(hand)], spheres)
        points, _ = clearance._end_points(q[rows], jacobians=False)
        _, _, norm = clearance._closest(points + grips[rows, None, None, :])  # in the spheres' frame
        out[rows] = (norm - clearance._radii[None, :, :]).min(axis=(1, 2))
    return out


def plant_clearance(trajectory, params: RobotParams, line: Line) -> tuple[np.ndarray, np.ndarray]:
    """Times [s] and the smallest clearance [m] of any link to any of ``line``'s spheres at every plant step.

    The travel run ``trajectory`` of ``params`` on ``line`` is replayed RK4 substep by
    substep (:func:`brachio.plant_steps.plant_steps`), so that a link passing nearer a
    sphere between two samples than at either is seen. Shapes (M,), M = K · substeps + 1.
    """
    steps = plant_steps(trajectory, params, line)
    robots = (Robot(params), Robot(swapped_params(params)))
    return steps.t, trajectory_clearance(steps, robots, line.obstacles)


__all__ = ["Capsule", "Clearance", "capsules", "plant_clearance", "trajectory_clearance"]
