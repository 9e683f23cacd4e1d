"""Specification of brachio.dynamics: Pinocchio's dynamics agree with the hand-derived equations.

Each robot is paired with a hand-derived reference (``brachio.analytic``, tests/robot_pairs.py).
"""

from __future__ import annotations

import numpy as np
import pytest
from robot_pairs import assert_matches_reference, central_difference, close, pair, states  # noqa: F401 - pair is a fixture

from brachio import LinkParams, Robot, RobotParams


DYNAMICS = {
    "mass_matrix": ("q",),  # M(θ), CRBA
    "coriolis": ("q", "v"),  # V(θ, θ̇)θ̇
    "gravity": ("q",),  # G(θ)
    "friction": ("v",),  # F_v θ̇, from the URDF's <dynamics damping>
    "forward_dynamics": ("q", "v", "u"),  # θ̈ = M⁻¹(Bu − Vθ̇ − G − F_vθ̇), ABA with damping
}


@pytest.mark.parametrize("quantity", sorted(DYNAMICS))
def test_dynamics_match_the_hand_derived_model(pair, quantity):
    """Each quantity of Robot equals the hand-derived one at 200 random states, to 1e-10."""
    assert_matches_reference(pair, DYNAMICS, quantity)


def test_mass_matrix_is_exactly_symmetric(pair):
    """M(θ) is returned full and exactly symmetric (crba may fill the upper triangle only)."""
    robot, _ = pair
    for q, _, _ in states(robot):
        M = robot.mass_matrix(q)
        np.testing.assert_array_equal(M, M.T)


def test_rk4_step_is_the_textbook_scheme_on_the_hand_derived_dynamics(pair):
    """rk4_step equals k1..k4 of the oracle's accelerations, with an external torque too."""
    robot, reference = pair
    rng = np.random.default_rng(9)
    nq, dt = robot.nq, 0.01
    for _ in range(10):
        x = np.concatenate([rng.uniform(-np.pi, np.pi, nq), rng.uniform(-3.0, 3.0, robot.nv)])
        u = rng.uniform(-10.0, 10.0, robot.nu)
        tau_ext = rng.normal(0.0, 2.0, robot.nv)

        def f(y):
            q, v = y[:nq], y[nq:]
            M = reference.mass_matrix(q)
            rhs = robot.B @ u + tau_ext - reference.nonlinear_effects(q, v) - reference.friction(v)
            return np.concatenate([v, np.linalg.solve(M, rhs)])

        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        close(robot.rk4_step(x, u, dt, tau_ext), x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4), scale=1.0)


def test_rk4_step_derivatives_match_finite_differences(pair):
    """A and B of rk4_step_derivatives equal central differences of rk4_step to 1e-6."""
    robot, _ = pair
    rng = np.random.default_rng(10)
    dt, eps = 0.02, 1e-6
    x = np.concatenate([rng.uniform(-np.pi, np.pi, robot.nq), rng.uniform(-3.0, 3.0, robot.nv)])
    u = rng.uniform(-10.0, 10.0, robot.nu)
    _, A, B = robot.rk4_step_derivatives(x, u, dt)
    for i in range(x.size):
        dx = np.zeros_like(x)
        dx[i] = eps
        column = (robot.rk4_step(x + dx, u, dt) - robot.rk4_step(x - dx, u, dt)) / (2 * eps)
        np.testing.assert_allclose(A[:, i], column, atol=1e-6, err_msg=f"A[:, {i}]")
    for i in range(u.size):
        du = np.zeros_like(u)
        du[i] = eps
        column = (robot.rk4_step(x, u + du, dt) - robot.rk4_step(x, u - du, dt)) / (2 * eps)
        np.testing.assert_allclose(B[:, i], column, atol=1e-6, err_msg=f"B[:, {i}]")


def test_inverse_dynamics_inverts_forward_dynamics(pair):
    """RNEA with damping returns Bu for the accelerations that ABA gives under u."""
    robot, reference = pair
    for q, v, u in list(states(robot))[:50]:
        a = reference.forward_dynamics(q, v, u)
        close(robot.inverse_dynamics(q, v, a), robot.B @ u)


def test_energy(pair):
    """Kinetic and potential energy agree with the hand-derived ones, up to a constant."""
    robot, reference = pair
    offsets = []
    for q, v, _ in list(states(robot))[:50]:
        close(robot.kinetic_energy(q, v), reference.kinetic_energy(q, v))
        offsets.append(robot.potential_energy(q) - reference.potential_energy(q))
    close(offsets, np.full(len(offsets), offsets[0]), scale=max(abs(offsets[0]), 1.0))


def test_dynamics_derivatives_match_finite_differences(pair):
    """∂θ̈/∂θ, ∂θ̈/∂θ̇ (damping included) and ∂θ̈/∂u meet central differences to 1e-6."""
    robot, _ = pair
    for q, v, u in list(states(robot, seed=7))[:20]:
        ddq_dq, ddq_dv, ddq_du = robot.dynamics_derivatives(q, v, u)
        fd_q = central_difference(lambda x: robot.forward_dynamics(x, v, u), q)
        fd_v = central_difference(lambda x: robot.forward_dynamics(q, x, u), v)
        fd_u = central_difference(lambda x: robot.forward_dynamics(q, v, x), u)
        for name, analytic, numeric in (("dq", ddq_dq, fd_q), ("dv", ddq_dv, fd_v), ("du", ddq_du, fd_u)):
            scale = max(np.max(np.abs(numeric)), 1.0)
            assert np.max(np.abs(analytic - numeric)) < 1e-6 * scale, f"Wrong ddq_{name}."


def test_state_space_form(pair):
    """f(x) + g(x)u of eq. (2) is the forward dynamics, and euler_step is eq. (19)."""
    robot, _ = pair
    for q, v, u in list(states(robot, seed=9))[:20]:
        x = np.concatenate([q, v])
        xdot = robot.f(x) + robot.g(x) @ u
        close(xdot, np.concatenate([v, robot.forward_dynamics(q, v, u)]))
        close(robot.euler_step(x, u, 0.01), x + 0.01 * xdot)


def test_rk4_conserves_energy_without_damping_or_torque():
    """With zero damping and zero torque, RK4 at 1 ms drifts less than 1e-6 J over 5 s."""
    params = RobotParams.paper()
    links = tuple(LinkParams(l.name, l.mass, l.length, 0.0) for l in params.links)
    robot = Robot(RobotParams(links=links))
    x = np.array([-np.pi, 0.0, np.pi / 2, 0.0, 0.0, 0.0])
    u = np.zeros(robot.nu)
    energy0 = robot.energy(x[:3], x[3:])
    drift = 0.0
    for _ in range(5000):
        x = robot.rk4_step(x, u, 1e-3)
        drift = max(drift, abs(robot.energy(x[:3], x[3:]) - energy0))
    assert drift < 1e-6
    assert np.max(np.abs(x[3:])) > 1.0  # it did swing


def test_gravity_setting_reaches_pinocchio():
    """The parameters' gravity is the model's: with g = 0 a robot at rest stays at rest."""
    params = RobotParams(gravity=0.0)
    robot = Robot(params)
    q = np.array([-2.0, 0.5, 1.0])
    np.testing.assert_array_equal(robot.gravity(q), np.zeros(3))
