r"""Exact state maps between the two roots of the brachiator: which hand holds the line.

The robot of ``docs/design.md`` is rooted at the support hand: θ1 is the absolute angle
of the support arm from the grip to the shoulder, θ2 and θ3 the angles of the swing arm
and of the body relative to it. When the swing hand takes the line and the support hand
lets go, the same three rigid bodies hang from the other hand: the old swing arm is the
new support arm, the old support arm the new swing arm, the body stays the body. The
robot rooted at the new hand is built by the same builder from :func:`swapped_params`;
for arms of equal mass, length and centre of mass (Table 1) that is the same model.

The angles of the new root, with every angle wrapped to (−π, π]:

.. math::

    \theta_1' = \theta_1 + \theta_2 + \pi, \qquad
    \theta_2' = -\theta_2, \qquad
    \theta_3' = \theta_3 - \theta_2 - \pi,

since the new support arm points from the new grip (the old swing hand) to the
shoulder, at the old swing arm's angle :math:`\theta_1 + \theta_2` turned by π, the old
support arm points from the shoulder to the old grip, at :math:`\theta_1 + \pi`, and
the body keeps its absolute angle :math:`\theta_1 + \theta_3`. The map is linear in the
angles, so the rates follow with the same matrix (without the π's):
:math:`\dot\theta' = P\dot\theta`. It is an involution up to 2π, and the new grip's
position is the old swing hand's.

Every body's pose is unchanged by the map once the new model is translated to the new
grip. Every body's velocity is too, when the new grip is at rest: after a catch
(:mod:`brachio.impact`), which is when the map is used. Pinocchio has no re-rooting
utility (``docs/design.md``), hence this module.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from .params import RobotParams

P = np.array([[1.0, 1.0, 0.0], [0.0, -1.0, 0.0], [0.0, -1.0, 1.0]])
"""Matrix of the map of the angles (and of their rates) to the other root, eq. above."""

OFFSET = np.array([math.pi, 0.0, -math.pi])
"""Constant part of the map of the angles [rad]."""


def wrap(angles: np.ndarray) -> np.ndarray:
    """Angles [rad] wrapped to (−π, π]."""
    angles = np.asarray(angles, dtype=float)
    wrapped = np.mod(angles + math.pi, 2.0 * math.pi) - math.pi
    return np.where(wrapped == -math.pi, math.pi, wrapped)


def swapped_params(params: RobotParams) -> RobotParams:
    r"""The parameters of the robot rooted at the other hand.

    The two arms change places. Each arm's centre of mass is measured from the arm's
    joint, which is now at its other end: :math:`c' = l - c`; its inertia about the
    centre of mass is unchanged. The joints keep their friction: joint 1 is a grip, joint 2
    the shoulder motor between the arms, whichever arm holds. The body is unchanged.
    The links keep their role names (``support_arm``, ``swing_arm``).
    """
    support, swing, body = params.links
    new_support = replace(swing, name=support.name, damping=support.damping, com=swing.length - swing.com)
    new_swing = replace(support, name=swing.name, damping=swing.damping, com=support.length - support.com)
    return replace(params, links=(new_support, new_swing, body))


def reroot_angles(q: np.ndarray) -> np.ndarray:
    """The angles [rad] of the robot rooted at the other hand, wrapped to (−π, π]."""
    return wrap(P @ np.asarray(q, dtype=float) + OFFSET)


def reroot_rates(v: np.ndarray) -> np.ndarray:
    """The joint rates [rad/s] of the robot rooted at the other hand: :math:`P\\dot\\theta`."""
    return P @ np.asarray(v, dtype=float)


def reroot_state(x: np.ndarray) -> np.ndarray:
    """The state (θ', θ̇') of the robot rooted at the other hand (valid when that hand is at rest)."""
    x = np.asarray(x, dtype=float)
    return np.concatenate([reroot_angles(x[:3]), reroot_rates(x[3:])])


__all__ = ["OFFSET", "P", "reroot_angles", "reroot_rates", "reroot_state", "swapped_params", "wrap"]
