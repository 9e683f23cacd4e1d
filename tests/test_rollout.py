"""Specification of brachio.rollout: batched rollouts with any frames' kinematics, and single steps as N = 1 rollouts."""

from __future__ import annotations

import numpy as np
import pytest
from robot_pairs import central_difference, close, pair  # noqa: F401 - pair is a fixture

from brachio import Robot
from brachio.rollout import rollout


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_rollouts_agree_with_the_single_steps(pair, integrator):
    """The batched rollouts give the states and Jacobians of the single steps' derivatives, and the hand of end_effector_derivatives."""
    robot, _ = pair
    rng = np.random.default_rng(7)
    dt, N = 0.01, 6
    rollout_derivatives = getattr(robot, f"{integrator}_rollout_derivatives")
    rollout = getattr(robot, f"{integrator}_rollout")
    step_derivatives = getattr(robot, f"{integrator}_step_derivatives")
    step = getattr(robot, f"{integrator}_step")
    for _ in range(3):
        x0 = np.concatenate([rng.uniform(-np.pi, np.pi, robot.nq), rng.uniform(-5.0, 5.0, robot.nv)])
        us = rng.uniform(-10.0, 10.0, (N, robot.nu))
        xs, A, B, X, Xdot, J, dXdot_dq = rollout_derivatives(x0, us, dt)
        xs_plain, X_plain, Xdot_plain = rollout(x0, us, dt)
        x = x0
        for k in range(N):
            x_next, A_k, B_k = step_derivatives(x, us[k], dt)
            close(x_next, step(x, us[k], dt), scale=1.0)
            x = x_next
            close(xs[k + 1], x, scale=1.0)
            close(xs_plain[k + 1], x, scale=1.0)
            close(A[k], A_k)
            close(B[k], B_k)
            reference = robot.end_effector_derivatives(x[: robot.nq], x[robot.nq :])
            for batched, single in zip((X, Xdot, J, dXdot_dq), reference):
                close(batched[k], single)
            close(X_plain[k], reference[0])
            close(Xdot_plain[k], reference[1])


def _random_problem(robot, rng, N):
    x0 = np.concatenate([rng.uniform(-np.pi, np.pi, robot.nq), rng.uniform(-3.0, 3.0, robot.nv)])
    return x0, rng.uniform(-10.0, 10.0, (N, robot.nu))


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_rollout_frame_kinematics_match_finite_differences(integrator):
    """For a frame other than the hand (the body's), X and Ẋ are the frame's, and J, ∂Ẋ/∂θ meet central differences."""
    robot = Robot()
    rng = np.random.default_rng(11)
    x0, us = _random_problem(robot, rng, 4)
    run = rollout(robot, x0, us, 0.02, integrator=integrator, derivatives=True, frames=["body", "swing_hand"])
    plain = rollout(robot, x0, us, 0.02, integrator=integrator, frames=["body", "swing_hand"])
    assert run.X.shape == (4, 2, 2) and run.J.shape == (4, 2, 2, robot.nq)
    nq = robot.nq
    for k in range(4):
        q, v = run.xs[k + 1, :nq], run.xs[k + 1, nq:]
        close(run.X[k, 0], robot.frame_position(q, "body"))
        close(run.Xdot[k, 0], robot.frame_velocity(q, v, "body"))
        close(plain.X[k, 0], run.X[k, 0])
        close(plain.Xdot[k, 0], run.Xdot[k, 0])
        J = central_difference(lambda y: robot.frame_position(y, "body"), q)
        D = central_difference(lambda y: robot.frame_velocity(y, v, "body"), q)
        np.testing.assert_allclose(run.J[k, 0], J, atol=1e-7)
        np.testing.assert_allclose(run.dXdot_dq[k, 0], D, atol=1e-6 * max(np.max(np.abs(D)), 1.0))
        assert np.max(np.abs(run.J[k, 0] - run.J[k, 1])) > 0.1  # not the hand's


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_more_frames_leave_the_hand_and_the_states_as_they_were(integrator):
    """Asking for other frames beside the hand changes nothing of the hand-only rollout, bit for bit."""
    robot = Robot()
    x0, us = _random_problem(robot, np.random.default_rng(12), 5)
    hand = getattr(robot, f"{integrator}_rollout_derivatives")(x0, us, 0.02)
    both = rollout(robot, x0, us, 0.02, integrator=integrator, derivatives=True, frames=["swing_hand", "body"])
    for a, b in zip(hand, (both.xs, both.A, both.B, both.X[:, 0], both.Xdot[:, 0], both.J[:, 0], both.dXdot_dq[:, 0])):
        np.testing.assert_array_equal(a, b)


def test_a_single_euler_step_is_the_N1_rollout_of_eq_19():
    """euler_step_derivatives (the N = 1 rollout) is x + T ẋ, I + T F_x, T F_u of continuous_derivatives, bit for bit."""
    robot = Robot()
    rng = np.random.default_rng(13)
    for _ in range(10):
        x, us = _random_problem(robot, rng, 1)
        xdot, Fx, Fu = robot.continuous_derivatives(x, us[0])
        x_next, A, B = robot.euler_step_derivatives(x, us[0], 0.02)
        np.testing.assert_array_equal(x_next, x + 0.02 * xdot)
        np.testing.assert_array_equal(A, np.eye(x.size) + 0.02 * Fx)
        np.testing.assert_array_equal(B, 0.02 * Fu)


def test_a_single_rk4_step_and_its_frames_are_the_N1_rollout():
    """The N = 1 RK4 rollout's state is rk4_step's, its Jacobians rk4_step_derivatives', its hand frame_derivatives' at x1."""
    robot = Robot()
    x, us = _random_problem(robot, np.random.default_rng(14), 1)
    run = rollout(robot, x, us, 0.02, integrator="rk4", derivatives=True)
    x_next, A, B = robot.rk4_step_derivatives(x, us[0], 0.02)
    close(run.xs[1], robot.rk4_step(x, us[0], 0.02), scale=1.0)  # ABA's and its derivatives' θ̈ may differ in the last bit
    np.testing.assert_array_equal(run.xs[1], x_next)
    np.testing.assert_array_equal(run.A[0], A)
    np.testing.assert_array_equal(run.B[0], B)
    for batched, single in zip((run.X, run.Xdot, run.J, run.dXdot_dq), robot.end_effector_derivatives(x_next[:3], x_next[3:])):
        close(batched[0, 0], single)


def test_unknown_integrator_is_named():
    from brachio import ParamsError

    with pytest.raises(ParamsError, match="integrator.*'midpoint'"):
        rollout(Robot(), np.zeros(6), np.zeros((2, 2)), 0.02, integrator="midpoint")
