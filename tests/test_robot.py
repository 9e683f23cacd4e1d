"""Specification of brachio.robot: Pinocchio agrees with the hand-derived equations.

As in Crocoddyl's unit tests, each robot is a pair: the Pinocchio ``Robot`` under test
and a hand-derived reference (``brachio.analytic``) that shares no code with it. Every
quantity is compared at 200 seeded random states to 1e-10 relative.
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

from brachio import FrameNotFound, LinkParams, Robot, RobotParams, URDFError, urdf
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


@pytest.fixture(params=sorted(PAIRS), scope="module")
def pair(request):
    return PAIRS[request.param]()


def states(robot, seed=0):
    """Seeded random states and torques: angles in [−π, π], speeds and torques of size ~5."""
    rng = np.random.default_rng(seed)
    for _ in range(STATES):
        yield (
            rng.uniform(-np.pi, np.pi, robot.nq),
            rng.uniform(-5.0, 5.0, robot.nv),
            rng.uniform(-10.0, 10.0, robot.nu),
        )


QUANTITIES = {
    "mass_matrix": ("q",),  # M(θ), CRBA
    "coriolis": ("q", "v"),  # V(θ, θ̇)θ̇
    "gravity": ("q",),  # G(θ)
    "friction": ("v",),  # F_v θ̇, from the URDF's <dynamics damping>
    "forward_dynamics": ("q", "v", "u"),  # θ̈ = M⁻¹(Bu − Vθ̇ − G − F_vθ̇), ABA with damping
    "end_effector": ("q",),  # planar (x, y)
    "end_effector_velocity": ("q", "v"),
    "end_effector_jacobian": ("q",),
    "center_of_mass": ("q",),
}


@pytest.mark.parametrize("quantity", sorted(QUANTITIES))
def test_pinocchio_matches_the_hand_derived_model(pair, quantity):
    """Each quantity of Robot equals the hand-derived one at 200 random states, to 1e-10."""
    robot, reference = pair
    for q, v, u in states(robot):
        arguments = [{"q": q, "v": v, "u": u}[name] for name in QUANTITIES[quantity]]
        expected = getattr(reference, quantity)(*arguments)
        actual = getattr(robot, quantity)(*arguments)
        close(actual, expected)


def test_mass_matrix_is_exactly_symmetric(pair):
    """M(θ) is returned full and exactly symmetric (crba may fill the upper triangle only)."""
    robot, _ = pair
    for q, _, _ in states(robot):
        M = robot.mass_matrix(q)
        np.testing.assert_array_equal(M, M.T)


def test_end_effector_derivatives_agree(pair):
    """The one-pass end_effector_derivatives returns the same X, Ẋ, J as the single calls."""
    robot, reference = pair
    for q, v, _ in list(states(robot))[:20]:
        X, Xdot, J, _ = robot.end_effector_derivatives(q, v)
        close(X, reference.end_effector(q))
        close(Xdot, reference.end_effector_velocity(q, v))
        close(J, reference.end_effector_jacobian(q))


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


def central_difference(function, x, eps=1e-6):
    columns = []
    for i in range(len(x)):
        step = np.zeros(len(x))
        step[i] = eps
        columns.append((function(x + step) - function(x - step)) / (2 * eps))
    return np.stack(columns, axis=-1)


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


def test_end_effector_velocity_derivatives_match_finite_differences(pair):
    """∂Ẋ/∂θ of end_effector_derivatives meets central differences of the hand velocity."""
    robot, _ = pair
    for q, v, _ in list(states(robot, seed=8))[:20]:
        _, _, J, dXdot_dq = robot.end_effector_derivatives(q, v)
        fd = central_difference(lambda x: robot.end_effector_velocity(x, v), q)
        assert np.max(np.abs(dXdot_dq - fd)) < 1e-6 * max(np.max(np.abs(fd)), 1.0)
        fd_v = central_difference(lambda x: robot.end_effector_velocity(q, x), v)
        assert np.max(np.abs(J - fd_v)) < 1e-6 * max(np.max(np.abs(fd_v)), 1.0)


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


def test_paper_initial_states_put_both_hands_on_the_line():
    """Both initial states of the paper have both hands on y = 0 and the body hanging down."""
    robot = Robot()
    for q, swing_x in (([-np.pi, 0.0, np.pi / 2], -2.0), ([-3 * np.pi / 4, -np.pi / 2, np.pi / 4], -np.sqrt(2))):
        q = np.array(q)
        np.testing.assert_allclose(robot.end_effector(q), [swing_x, 0.0], atol=1e-12)
        np.testing.assert_allclose(robot.support_hand(q), [0.0, 0.0], atol=1e-12)
        assert q[0] + q[2] == pytest.approx(-np.pi / 2)  # body angle: straight down


def test_brachiator_attributes():
    """The brachiator's B is eq. (4), its damping and limits those of the parameters."""
    params = RobotParams.paper()
    robot = Robot(params)
    np.testing.assert_array_equal(robot.B, [[0, 0], [1, 0], [0, 1]])
    np.testing.assert_array_equal(robot.damping, [0.1, 0.1, 0.4])
    np.testing.assert_array_equal(robot.tau_max, [30.0, 30.0])
    np.testing.assert_array_equal(robot.q_upper, np.full(3, np.pi))
    np.testing.assert_array_equal(robot.plane, [[1, 0, 0], [0, 0, 1]])


def test_gravity_setting_reaches_pinocchio():
    """The parameters' gravity is the model's: with g = 0 a robot at rest stays at rest."""
    params = RobotParams(gravity=0.0)
    robot = Robot(params)
    q = np.array([-2.0, 0.5, 1.0])
    np.testing.assert_array_equal(robot.gravity(q), np.zeros(3))


def test_double_pendulum_from_example_robot_data():
    """example-robot-data's double pendulum loads as a two-link brachiator, first joint passive."""
    robot, _ = double_pendulum_pair()
    assert (robot.nq, robot.nu) == (2, 1)
    np.testing.assert_array_equal(robot.B, [[0], [1]])
    np.testing.assert_array_equal(robot.damping, [0.05, 0.05])
    assert np.all(np.isinf(robot.q_upper)) and np.all(np.isinf(robot.tau_max))
    np.testing.assert_allclose(robot.plane, [[0, 1, 0], [0, 0, 1]])




def _urdf_with_joint3(axis: str = "0.0 -1.0 0.0", kind: str = "revolute") -> str:
    text = urdf.build()
    head, tail = text.split('<joint name="joint3" type="revolute">')
    tail = tail.replace('<axis xyz="0.0 -1.0 0.0"/>', f'<axis xyz="{axis}"/>', 1)
    return head + f'<joint name="joint3" type="{kind}">' + tail


def test_loads_its_own_urdf_text():
    """Robot.from_urdf on the brachiator's URDF text gives the same dynamics as Robot()."""
    robot = Robot()
    loaded = Robot.from_urdf(urdf.build(), end_effector="swing_hand", support="support_hand")
    q, v, u = np.array([-2.0, 0.3, 1.1]), np.array([0.5, -1.0, 2.0]), np.array([1.0, -2.0])
    close(loaded.forward_dynamics(q, v, u), robot.forward_dynamics(q, v, u))
    np.testing.assert_array_equal(loaded.tau_max, [30.0, 30.0])


def test_non_planar_urdf_is_refused():
    """A joint whose axis is not parallel to the others is refused: the robot is not planar."""
    with pytest.raises(URDFError, match=r"joint3.*not planar"):
        Robot.from_urdf(_urdf_with_joint3(axis="1.0 0.0 0.0"), end_effector="swing_hand")


def test_non_revolute_urdf_is_refused():
    """A prismatic joint is refused, naming the joint; a continuous one names the cure."""
    with pytest.raises(URDFError, match=r"joint3.*revolute"):
        Robot.from_urdf(_urdf_with_joint3(kind="prismatic"), end_effector="swing_hand")
    with pytest.raises(URDFError, match="continuous"):
        Robot.from_urdf(_urdf_with_joint3(kind="continuous"), end_effector="swing_hand")


def test_malformed_urdf_is_refused():
    """A URDF that does not parse raises URDFError, and so does a missing file."""
    with pytest.raises(URDFError, match="cannot parse"):
        Robot.from_urdf("<robot name='x'><link name='a'></robot>", end_effector="a")
    with pytest.raises(URDFError, match="not found"):
        Robot.from_urdf("/nonexistent/robot.urdf", end_effector="a")


def test_meshes_are_found_beside_the_urdf_or_named_when_missing():
    """The double pendulum's package:// meshes resolve from its file; a wrong package_dirs is named."""
    path = double_pendulum_urdf_path()
    assert Robot.from_urdf(path, end_effector="link2").visual_model().ngeoms == 3
    robot = Robot.from_urdf(path, end_effector="link2", package_dirs=["/nonexistent"])
    with pytest.raises(URDFError, match=r"base_link\.stl.*/nonexistent"):
        robot.visual_model()


def test_unknown_frame_lists_the_frames():
    """Asking for a frame that is not there names it and lists those that are."""
    with pytest.raises(FrameNotFound) as caught:
        Robot.from_urdf(urdf.build(), end_effector="left_hand")
    assert "left_hand" in str(caught.value) and "swing_hand" in str(caught.value)


def test_from_toml(tmp_path):
    """Robot.from_toml builds the brachiator of a parameter file."""
    params = RobotParams.paper().replace_link(2, mass=3.0)
    params.to_toml(tmp_path / "robot.toml")
    robot = Robot.from_toml(tmp_path / "robot.toml")
    assert robot.params == params
    assert sum(inertia.mass for inertia in robot.model.inertias) == pytest.approx(6.0)


def test_copy_has_its_own_data():
    """A copy computes the same dynamics on its own Pinocchio data."""
    robot = Robot()
    other = robot.copy()
    assert other.data is not robot.data and other.model is not robot.model
    q, v, u = np.array([-2.0, 0.3, 1.1]), np.array([0.5, -1.0, 2.0]), np.array([1.0, -2.0])
    np.testing.assert_array_equal(other.forward_dynamics(q, v, u), robot.forward_dynamics(q, v, u))
