"""Specification of controllers.push_off: the recovery's push of the links near a sphere away from it."""

import numpy as np
import pytest

from brachio import ParamsError, RobotParams
from brachio.collision import Clearance
from brachio.controllers.push_off import PushOff
from brachio.line import Sphere
from brachio.robot import Robot

ROBOT = Robot(RobotParams.paper())
# Hanging from the grip, the swing arm raised forward (its absolute angle 0.6 rad), the body down.
POSE = np.array([-1.3, 1.9, -0.3])


def _sphere_at(clearance: float) -> Sphere:
    """A sphere of radius 0.3 m above the swing arm near its hand, ``clearance`` [m] from its capsule (the nearest)."""
    c = Clearance(ROBOT, [Sphere(0.0, 0.0, 0.3)])
    points, _ = c._end_points(POSE.reshape(1, -1), jacobians=False)
    a, b = points[0, 1]  # the swing arm's segment
    middle, along = a + 0.8 * (b - a), (b - a) / np.linalg.norm(b - a)
    normal = np.array([-along[1], along[0]])  # to its left, up for an arm pointing forward
    radius = 0.3 + ROBOT.params.links[1].radius
    return Sphere(*(middle + (radius + clearance) * normal), 0.3)


@pytest.mark.parametrize("field, value", [("reach", -0.1), ("stiffness", float("nan")), ("damping", True)])
def test_bad_gains_are_refused_by_name(field, value):
    with pytest.raises(ParamsError, match=f"push_off.{field}"):
        PushOff(**{field: value})


def test_a_link_within_the_reach_is_turned_away_from_the_sphere_and_one_beyond_it_is_left_alone():
    """Near: the torques' power along ∂d/∂θ_a is positive (the clearance grows under them), and nearer or
    faster toward the sphere pushes harder; beyond the reach, at rest: no torque."""
    push = PushOff(reach=0.1, stiffness=600.0, damping=60.0)
    a = ROBOT.actuated
    near = Clearance(ROBOT, [_sphere_at(0.03)])
    d, jacobian = near.distances_and_jacobian(POSE)
    assert d.min() == pytest.approx(0.03, abs=1e-9)
    rest = np.concatenate([POSE, np.zeros(3)])
    tau = push.torques(ROBOT, near, rest)
    k = int(np.argmin(d))
    assert tau @ jacobian[k, a] > 0
    np.testing.assert_allclose(tau, 600.0 * (0.1 - d[d < 0.1]) @ jacobian[d < 0.1][:, a])
    nearer = Clearance(ROBOT, [_sphere_at(0.01)])
    assert np.linalg.norm(push.torques(ROBOT, nearer, rest)) > np.linalg.norm(tau)
    toward = np.concatenate([POSE, -0.5 * jacobian[k] / np.linalg.norm(jacobian[k])])  # ḋ < 0
    assert np.linalg.norm(push.torques(ROBOT, near, toward)) > np.linalg.norm(tau)
    far = Clearance(ROBOT, [_sphere_at(0.2)])
    np.testing.assert_array_equal(push.torques(ROBOT, far, rest), np.zeros(ROBOT.nu))


def test_pushed_off_a_sphere_the_recovering_robot_keeps_clear_where_the_brake_alone_goes_in():
    """From a state swinging the raised swing arm toward a sphere: 0.4 s of the brake alone against the brake
    and the push, each clipped to the torque limits, by RK4 at 2.5 ms; the push keeps the larger clearance."""
    from brachio.controllers.recovery import brake_and_return

    sphere = _sphere_at(0.04)
    clearance = Clearance(ROBOT, [sphere])
    d, jacobian = clearance.distances_and_jacobian(POSE)
    x0 = np.concatenate([POSE, [1.5, 0.0, 0.0]])  # the grip swinging forward, the motors' joints still
    lowest = {}
    for name, push in (("brake", None), ("push", PushOff())):
        x, worst = x0.copy(), np.inf
        for _ in range(160):
            u = brake_and_return(ROBOT, x, 0.2, 60.0, 10.0)
            if push is not None:
                u = np.clip(u + push.torques(ROBOT, clearance, x), -ROBOT.tau_max, ROBOT.tau_max)
            x = ROBOT.rk4_step(x, u, 0.0025)
            worst = min(worst, clearance.distances(x[:3]).min())
        lowest[name] = worst
    assert lowest["brake"] < 0.01 and lowest["push"] > lowest["brake"] + 0.01
