"""Specification of brachio.impact: the catch's inelastic impact on the floating robot."""

import math

import numpy as np
import pinocchio as pin
import pytest

from brachio import Robot, RobotParams
from brachio.impact import FloatingRobot
from brachio.reroot import swapped_params
from line_fixtures import body_points, unequal_params

PARAMS = [RobotParams.paper(), unequal_params()]
IDS = ["table1", "unequal"]


def _states(count, seed=0):
    rng = np.random.default_rng(seed)
    return zip(rng.uniform(-math.pi, math.pi, (count, 3)), rng.uniform(-6, 6, (count, 3)))


@pytest.mark.parametrize("params", PARAMS, ids=IDS)
def test_the_catch_stops_the_hand_and_conserves_angular_momentum_about_it(params):
    """After the impact the hand is at rest, and the angular momentum about it is the same to 1e-9."""
    robot = Robot(params)
    floating = FloatingRobot(robot)
    for q, v in _states(30):
        impact = floating.catch(q, v)
        qf = floating.configuration(q)
        hand = robot.end_effector(q)
        np.testing.assert_allclose(floating.hand_jacobian(qf) @ impact.v_after, 0.0, atol=1e-12)
        before = floating.angular_momentum(qf, impact.v_before, hand)
        after = floating.angular_momentum(qf, impact.v_after, hand)
        assert after == pytest.approx(before, abs=1e-9)
        assert impact.hand_speed == pytest.approx(np.linalg.norm(robot.end_effector_velocity(q, v)), abs=1e-12)


@pytest.mark.parametrize("params", PARAMS, ids=IDS)
def test_the_catch_never_adds_kinetic_energy_and_records_the_loss(params):
    """Kinetic energy after ≤ before; the loss is ½ (Jν⁻)ᵀ(JM⁻¹Jᵀ)⁻¹(Jν⁻) and the fixed robot's energy before."""
    robot = Robot(params)
    floating = FloatingRobot(robot)
    for q, v in _states(30, seed=1):
        impact = floating.catch(q, v)
        qf = floating.configuration(q)
        assert impact.energy_lost >= 0.0
        assert impact.energy_before == pytest.approx(robot.kinetic_energy(q, v), rel=1e-12)
        assert impact.energy_after == pytest.approx(floating.kinetic_energy(qf, impact.v_after), rel=1e-12)
        M, J = floating.mass_matrix(qf), floating.hand_jacobian(qf)
        w = J @ impact.v_before
        loss = 0.5 * w @ np.linalg.solve(J @ np.linalg.solve(M, J.T), w)
        assert impact.energy_lost == pytest.approx(loss, rel=1e-9)


def test_the_projection_is_pinocchios_impulse_dynamics():
    """ν⁺ and the impulse agree with pin.impulseDynamics on the in-plane rows to 1e-10."""
    robot = Robot()
    floating = FloatingRobot(robot)
    for q, v in _states(10, seed=2):
        impact = floating.catch(q, v)
        qf = floating.configuration(q)
        J = floating.hand_jacobian(qf)
        v_after = pin.impulseDynamics(floating.model, floating.data, qf, impact.v_before, J, 0.0, 0.0)
        np.testing.assert_allclose(v_after, impact.v_after, atol=1e-10)
        np.testing.assert_allclose(floating.data.impulse_c, impact.impulse, atol=1e-10)


@pytest.mark.parametrize("params", PARAMS, ids=IDS)
def test_after_the_catch_every_body_keeps_its_velocity_on_the_new_root(params):
    """The re-rooted state gives every body the floating model's position and velocity to 1e-12."""
    robot, new = Robot(params), Robot(swapped_params(params))
    floating = FloatingRobot(robot)
    for q, v in _states(10, seed=3):
        impact = floating.catch(q, v)
        qf = floating.configuration(q)
        pin.forwardKinematics(floating.model, floating.data, qf, impact.v_after)
        expected = body_points(floating.model, floating.data, (3, 2, 4))  # swing arm, support arm, body
        nq = new.nq
        q_new, v_new = impact.x_after[:nq], impact.x_after[nq:]
        pin.forwardKinematics(new.model, new.data, q_new, v_new)
        grip = new.plane.T @ robot.end_effector(q)
        got = body_points(new.model, new.data, (1, 2, 3))
        for (c0, v0, w0), (c1, v1, w1) in zip(expected, got):
            np.testing.assert_allclose(c1 + grip, c0, atol=1e-12)
            np.testing.assert_allclose(v1, v0, atol=1e-12)
            np.testing.assert_allclose(w1, w0, atol=1e-12)
