"""Robots paired with their hand-derived references (``brachio.analytic``), for the tests of the robot's modules.

As in Crocoddyl's unit tests, each robot is a pair: the Pinocchio ``Robot`` under test
and a hand-derived reference that shares no code with it. Quantities are compared at
200 seeded random states to 1e-10 relative.
"""

from __future__ import annotations

import numpy as np
import pytest
from reference_models import (
    DOUBLE_PENDULUM_TIP_3D,
    double_pendulum_urdf_path,
    random_robot_params,
    two_link_from_double_pendulum_urdf,
)

from brachio import Robot, RobotParams
from brachio.analytic import BranchedThreeLink

RTOL = 1e-10
STATES = 200


def close(actual, expected, scale=None):
    """Relative agreement to RTOL, relative to the size of the expected quantity."""
    actual, expected = np.asarray(actual), np.asarray(expected)
    scale = max(np.max(np.abs(expected)), 1.0) if scale is None else scale
    np.testing.assert_allclose(actual, expected, rtol=0.0, atol=RTOL * scale)


def brachiator_pair(params):
    return Robot(params), BranchedThreeLink(params)


def double_pendulum_pair():
    path = double_pendulum_urdf_path()
    robot = Robot.from_urdf(path, end_effector="link2", end_effector_offset=DOUBLE_PENDULUM_TIP_3D)
    return robot, two_link_from_double_pendulum_urdf(path)


PAIRS = {
    "table1": lambda: brachiator_pair(RobotParams.paper()),
    "random1": lambda: brachiator_pair(random_robot_params(np.random.default_rng(1))),
    "random2": lambda: brachiator_pair(random_robot_params(np.random.default_rng(2))),
    "random3": lambda: brachiator_pair(random_robot_params(np.random.default_rng(3))),
    "double_pendulum": double_pendulum_pair,
}


def states(robot, seed=0):
    """Seeded random states and torques: angles in [−π, π], speeds and torques of size ~5."""
    rng = np.random.default_rng(seed)
    for _ in range(STATES):
        yield (
            rng.uniform(-np.pi, np.pi, robot.nq),
            rng.uniform(-5.0, 5.0, robot.nv),
            rng.uniform(-10.0, 10.0, robot.nu),
        )


@pytest.fixture(params=sorted(PAIRS), scope="module")
def pair(request):
    """Each robot of PAIRS with its reference (import this fixture into a test module)."""
    return PAIRS[request.param]()


def assert_matches_reference(pair, quantities: dict, quantity: str) -> None:
    """Robot's ``quantity`` equals the hand-derived one at 200 random states, to 1e-10; its arguments named in ``quantities``."""
    robot, reference = pair
    for q, v, u in states(robot):
        arguments = [{"q": q, "v": v, "u": u}[name] for name in quantities[quantity]]
        close(getattr(robot, quantity)(*arguments), getattr(reference, quantity)(*arguments))


def central_difference(function, x, eps=1e-6):
    """Central differences of ``function`` at ``x``, the derivative along the last axis."""
    columns = []
    for i in range(len(x)):
        step = np.zeros(len(x))
        step[i] = eps
        columns.append((function(x + step) - function(x - step)) / (2 * eps))
    return np.stack(columns, axis=-1)
