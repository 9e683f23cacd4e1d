"""Tests of brachio.analytic, the hand-derived oracle, verified without Pinocchio.

The closed-form M, V·θ̇ and G are checked against finite differences of the
Lagrangian L = T − U, where T and U are computed from the link positions and
velocities (not from M), against the rigid-body meaning of each entry (inertias and
gravity moments about the joints), against energy balance, and on the known
configurations of docs/design.md.
"""

from __future__ import annotations

import numpy as np
import pytest

from brachio.analytic import BranchedThreeLink, TwoLink, rotation
from brachio.exceptions import ParamsError
from brachio.params import RobotParams
from analytic_models import (  # noqa: F401 - model and rng are fixtures
    imported_modules, PI, N_STATES, cross, directional, gradient, jacobian, lagrangian, model, random_states, rng, undamped,
)
from reference_models import (
    DOUBLE_PENDULUM_TIP,
    random_robot_params,
    double_pendulum_urdf_path,
    two_link_from_double_pendulum_urdf,
)

# Structure ------------------------------------------------------------------------


def test_analytic_imports_only_numpy_and_plain_brachio_modules():
    """brachio.analytic imports numpy and brachio's plain-data modules, never Pinocchio."""
    imported = imported_modules("analytic.py")
    assert imported <= {"__future__", "dataclasses", "typing", "numpy", "numpy.typing",
                        ".params", ".exceptions", ".analytic_kinematics"}


def test_dimensions_and_input_matrix(model):
    """nq = nv = nu + 1 and B = [0; I]: joint 1 passive, every other joint actuated."""
    assert model.nq == model.nv == model.nu + 1
    assert model.nv == (3 if isinstance(model, BranchedThreeLink) else 2)
    np.testing.assert_array_equal(model.B, np.vstack([np.zeros(model.nu), np.eye(model.nu)]))


def test_three_link_input_matrix_is_eq_4():
    """The 3-link B is [[0,0],[1,0],[0,1]] of eq. (4) of the paper."""
    np.testing.assert_array_equal(BranchedThreeLink().B, [[0, 0], [1, 0], [0, 1]])


def test_wrong_shapes_are_refused(model):
    """q, v or u of the wrong length raise a ParamsError (a ValueError) naming it."""
    q, v, u = np.zeros(model.nq), np.zeros(model.nv), np.zeros(model.nu)
    with pytest.raises(ParamsError, match="q"):
        model.mass_matrix(np.zeros(model.nq + 1))
    with pytest.raises(ValueError, match="v"):
        model.coriolis(q, np.zeros(model.nv - 1))
    with pytest.raises(ValueError, match="u"):
        model.forward_dynamics(q, v, np.zeros(model.nu + 1))
    model.forward_dynamics(q, v, u)


def test_two_link_refuses_non_physical_parameters():
    """TwoLink refuses a non-positive mass, a negative inertia or damping, bad shapes."""
    good = dict(mass=(1.0, 1.0), com=((0.0, 0.5), (0.0, 0.5)), inertia=(0.1, 0.1),
                joint_offset=(0.0, 1.0), tip=(0.0, 1.0))
    TwoLink(**good)
    for change in (dict(mass=(0.0, 1.0)), dict(inertia=(0.1, -0.1)),
                   dict(damping=(-1.0, 0.0)), dict(com=((0.0, 0.5),)), dict(tip=(1.0,)),
                   dict(base=(0.0, float("nan")))):
        with pytest.raises(ParamsError):
            TwoLink(**{**good, **change})


# Mass matrix ----------------------------------------------------------------------


def test_mass_matrix_symmetric_positive_definite(model, rng):
    """M(q) is symmetric positive definite at random configurations."""
    for q, _, _ in random_states(model, rng, 20):
        M = model.mass_matrix(q)
        np.testing.assert_array_equal(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 0.0


def test_kinetic_energy_is_quadratic_form_of_mass_matrix(model, rng):
    """T(q, v), summed over the links' velocities, equals ½ vᵀ M(q) v."""
    for q, v, _ in random_states(model, rng):
        T = model.kinetic_energy(q, v)
        assert T == pytest.approx(0.5 * v @ model.mass_matrix(q) @ v, rel=1e-12)


def test_mass_matrix_is_hessian_of_kinetic_energy(model, rng):
    """M(q) equals the central finite-difference Hessian ∂²T/∂v² of the kinetic energy."""
    h = 1e-3  # T is quadratic in v: the second difference is exact up to rounding
    for q, v, _ in random_states(model, rng):
        def dT_dv(w, q=q):
            return gradient(lambda x: model.kinetic_energy(q, x), w, h)

        hessian = jacobian(dT_dv, v, h)
        M = model.mass_matrix(q)
        np.testing.assert_allclose(hessian, M, rtol=0, atol=1e-8 * np.abs(M).max())


def test_mass_matrix_entries_are_rigid_body_inertias_about_the_joints(model, rng):
    """M_00 is the whole robot's inertia about joint 1, M_jj child j's about the shoulder,
    M_0j the cross term I_j + m_j (p_cj − p_0)·(p_cj − s), children uncoupled."""
    m, inertia = model.link_masses, model.link_inertias
    for q, _, _ in random_states(model, rng):
        p = model.com_positions(q) - model.support_hand(q)
        r = model.com_positions(q) - model.shoulder(q)
        M = model.mass_matrix(q)
        expected = np.diag(inertia + m * np.sum(r**2, axis=1))
        expected[0, 0] = np.sum(inertia + m * np.sum(p**2, axis=1))
        expected[0, 1:] = expected[1:, 0] = inertia[1:] + m[1:] * np.sum(p[1:] * r[1:], axis=1)
        np.testing.assert_allclose(M, expected, rtol=1e-12, atol=1e-14 * np.abs(M).max())


# Coriolis and gravity -------------------------------------------------------------


def test_euler_lagrange_equations(model, rng):
    """V(q,v)v + G(q) equals (∂²L/∂v∂q) v − ∂L/∂q, by finite differences of L = T − U."""
    hv, hq = 1e-3, 1e-5  # L is quadratic in v: ∂L/∂v by central differences is exact
    for q, v, _ in random_states(model, rng):
        def momentum(x, v=v):
            return gradient(lambda w: lagrangian(model, x, w), v, hv)

        mixed = directional(momentum, q, v, hq)  # (∂²L/∂v∂q) v
        dL_dq = gradient(lambda x: lagrangian(model, x, v), q, hq)
        coriolis, gravity = model.coriolis(q, v), model.gravity(q)
        scale = np.abs(coriolis).max() + np.abs(gravity).max()
        np.testing.assert_allclose(coriolis + gravity, mixed - dL_dq, rtol=0, atol=1e-7 * scale)


def test_gravity_is_gradient_of_potential_energy(model, rng):
    """G(q) equals the central finite-difference gradient ∂U/∂q."""
    for q, _, _ in random_states(model, rng):
        G = model.gravity(q)
        expected = gradient(model.potential_energy, q, 1e-6)
        np.testing.assert_allclose(G, expected, rtol=0, atol=1e-8 * np.abs(G).max())


def test_gravity_is_moment_of_weights_about_the_joints(model, rng):
    """G_0 = −Σ_i (p_ci − p_0) × m_i g and G_j = −(p_cj − s) × m_j g for each child j."""
    weights = model.link_masses[:, None] * model.gravity_acceleration
    for q, _, _ in random_states(model, rng):
        p = model.com_positions(q) - model.support_hand(q)
        r = model.com_positions(q) - model.shoulder(q)
        expected = -np.array([cross(r[i], weights[i]) for i in range(model.nv)])
        expected[0] = -sum(cross(p[i], weights[i]) for i in range(model.nv))
        G = model.gravity(q)
        np.testing.assert_allclose(G, expected, rtol=0, atol=1e-12 * np.abs(G).max())


def test_coriolis_vector_is_coriolis_matrix_times_velocity_and_zero_at_rest(model, rng):
    """coriolis(q, v) = V(q, v) v, it is quadratic in v, and zero when v = 0."""
    for q, v, _ in random_states(model, rng):
        np.testing.assert_allclose(model.coriolis(q, v), model.coriolis_matrix(q, v) @ v)
        np.testing.assert_allclose(model.coriolis(q, 2.0 * v), 4.0 * model.coriolis(q, v))
        np.testing.assert_array_equal(model.coriolis(q, np.zeros(model.nv)), 0.0)


def test_mdot_minus_twice_coriolis_matrix_is_skew_symmetric(model, rng):
    """Ṁ − 2V is skew-symmetric, with Ṁ = dM(q + t v)/dt by central differences."""
    for q, v, _ in random_states(model, rng):
        M_dot = directional(model.mass_matrix, q, v, 1e-5)
        N = M_dot - 2.0 * model.coriolis_matrix(q, v)
        scale = np.abs(model.mass_matrix(q)).max() * np.abs(v).max()  # of Ṁ and V
        np.testing.assert_allclose(N + N.T, 0.0, atol=1e-8 * scale)


def test_friction_is_diagonal_viscous(model, rng):
    """F_v θ̇ = diag(b) θ̇, with b the joint dampings of the parameters."""
    for _, v, _ in random_states(model, rng):
        np.testing.assert_array_equal(model.friction(v), model.joint_damping * v)
    damping = (link.damping for link in RobotParams.paper().links)
    np.testing.assert_allclose(BranchedThreeLink().friction(np.ones(3)), list(damping))


# Forward dynamics and energy ------------------------------------------------------


def test_forward_dynamics_solves_equation_of_motion(model, rng):
    """M θ̈ + V θ̇ + G = B u − F_v θ̇ holds for θ̈ = forward_dynamics(q, v, u)."""
    for q, v, u in random_states(model, rng):
        a = model.forward_dynamics(q, v, u)
        lhs = model.mass_matrix(q) @ a + model.coriolis(q, v) + model.gravity(q)
        rhs = model.B @ u - model.friction(v)
        np.testing.assert_allclose(lhs, rhs, rtol=0, atol=1e-12 * np.abs(lhs).max())


@pytest.mark.parametrize("damped", [False, True], ids=["undamped", "damped"])
@pytest.mark.parametrize("actuated", [False, True], ids=["free", "torque"])
def test_energy_rate_is_input_power_minus_friction_losses(model, rng, damped, actuated):
    """dE/dt = ∂E/∂q·v + ∂E/∂v·θ̈ (finite differences) equals vᵀBu − vᵀF_v v: zero
    when free and undamped."""
    model = model if damped else undamped(model)
    for q, v, u in random_states(model, rng):
        u = u if actuated else np.zeros(model.nu)
        a = model.forward_dynamics(q, v, u)
        dE_dq = gradient(lambda x: model.energy(x, v), q, 1e-6)
        dE_dv = gradient(lambda w: model.energy(q, w), v, 1e-3)
        rate = dE_dq @ v + dE_dv @ a
        expected = v @ model.B @ u - v @ model.friction(v)
        scale = np.abs(dE_dq * v).sum() + np.abs(dE_dv * a).sum()
        assert rate == pytest.approx(expected, rel=0, abs=1e-8 * scale)
        if not damped and not actuated:
            assert expected == 0.0


def test_energy_is_conserved_along_free_undamped_motion(model, rng):
    """Integrating θ̈ = forward_dynamics with RK4 for 2 s keeps E = T + U constant."""
    model = undamped(model)
    q, v, _ = next(random_states(model, rng))
    u = np.zeros(model.nu)
    x = np.concatenate([q, v])

    def f(x):
        return np.concatenate([x[model.nq:], model.forward_dynamics(x[:model.nq], x[model.nq:], u)])

    def energy(x):
        return model.energy(x[:model.nq], x[model.nq:])

    dt, e0 = 1e-3, energy(x)
    scale = model.kinetic_energy(q, v) + abs(model.potential_energy(q))
    for _ in range(2000):
        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    assert energy(x) == pytest.approx(e0, rel=0, abs=1e-7 * scale)
    assert np.abs(x[model.nq:]).max() > 0.1  # it did move


# The 3-link robot: known configurations --------------------------------------------


def three_link_models():
    """Table 1 and random parameters of the branched 3-link robot."""
    return [BranchedThreeLink(RobotParams.paper())] + [
        BranchedThreeLink(random_robot_params(np.random.default_rng(seed)))
        for seed in range(3)
    ]


def test_initial_state_1_both_hands_on_line_body_vertical():
    """q0 = [−π, 0, π/2]: grip at (0, 0), swing hand at (−2, 0), shoulder at (−1, 0),
    body COM straight below the shoulder."""
    robot = BranchedThreeLink(RobotParams.paper())
    q = [-PI, 0.0, PI / 2]
    np.testing.assert_allclose(robot.support_hand(q), [0.0, 0.0])
    np.testing.assert_allclose(robot.end_effector(q), [-2.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(robot.shoulder(q), [-1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(robot.com_positions(q)[2], [-1.0, -0.75], atol=1e-15)
    assert robot.link_angles(q)[2] == pytest.approx(-PI / 2)


def test_initial_state_2_both_hands_on_line_body_vertical():
    """q0 = [−3π/4, −π/2, π/4]: grip at (0, 0), swing hand at (−√2, 0), body vertical."""
    robot = BranchedThreeLink(RobotParams.paper())
    q = [-3 * PI / 4, -PI / 2, PI / 4]
    np.testing.assert_allclose(robot.support_hand(q), [0.0, 0.0])
    np.testing.assert_allclose(robot.end_effector(q), [-np.sqrt(2.0), 0.0], atol=1e-15)
    body = robot.com_positions(q)[2] - robot.shoulder(q)
    np.testing.assert_allclose(body, [0.0, -0.75], atol=1e-15)
    assert robot.link_angles(q)[2] == pytest.approx(-PI / 2)


def test_hanging_straight_down_is_an_equilibrium():
    """At θ1 = −π/2, θ2 = θ3 = 0 at rest, G = 0 and θ̈ = 0, whatever the parameters."""
    q, v = [-PI / 2, 0.0, 0.0], np.zeros(3)
    for robot in three_link_models():
        np.testing.assert_allclose(robot.gravity(q), 0.0, atol=1e-13)
        np.testing.assert_allclose(robot.forward_dynamics(q, v, np.zeros(2)), 0.0, atol=1e-13)


def test_potential_energy_known_values():
    """U = 0 when the robot lies along the line, ±g(m1c1 + (m2+m3)l1 + m2c2 + m3c3)
    straight up / down, and positive G1 when lying along +x (gravity pulls θ1 down)."""
    for robot in three_link_models():
        params = robot.params
        (m1, m2, m3) = (link.mass for link in params.links)
        (c1, c2, c3) = (link.com for link in params.links)
        l1 = params.links[0].length
        moment = params.gravity * (m1 * c1 + (m2 + m3) * l1 + m2 * c2 + m3 * c3)
        assert robot.potential_energy([0.0, 0.0, 0.0]) == pytest.approx(0.0, abs=1e-12)
        assert robot.potential_energy([PI / 2, 0.0, 0.0]) == pytest.approx(moment)
        assert robot.potential_energy([-PI / 2, 0.0, 0.0]) == pytest.approx(-moment)
        assert robot.gravity([0.0, 0.0, 0.0])[0] == pytest.approx(moment)


def test_paper_mass_matrix_closed_form_values():
    """Table 1, θ2 = θ3 = 0: M11 = Σ I_i + m1c1² + m2(l1+c2)² + m3(l1+c3)² = 10.5 kg·m²,
    M12 = I2 + m2c2(l1+c2) = 1.25, M13 = I3 + m3c3(l1+c3) = 3, M22 = 0.5, M33 = 1.5."""
    M = BranchedThreeLink(RobotParams.paper()).mass_matrix([0.3, 0.0, 0.0])
    I1, I2, I3 = 1.5 / 12, 1.5 / 12, 2.0 * 1.5**2 / 12
    assert I1 + I2 + I3 + 1.5 * 0.5**2 + 1.5 * 1.5**2 + 2.0 * 1.75**2 == pytest.approx(10.5)
    expected = [[10.5, 1.25, 3.0], [1.25, 0.5, 0.0], [3.0, 0.0, 1.5]]
    np.testing.assert_allclose(M, expected, rtol=1e-14)


def test_three_link_with_locked_body_is_a_two_link():
    """With θ3 locked, M, V·θ̇, G, energies and the hand of the 3-link robot restricted to
    (θ1, θ2) equal those of a TwoLink whose link 1 is link 1 and the body welded (its COM
    then lies off the link line)."""
    rng = np.random.default_rng(7)
    for robot in three_link_models():
        links, g = robot.params.links, robot.params.gravity
        theta3 = rng.uniform(-PI, PI)
        (m1, m2, m3), l1 = (link.mass for link in links), links[0].length
        body_com = np.array([l1, 0.0]) + rotation(theta3) @ [links[2].com, 0.0]
        arm_com = np.array([links[0].com, 0.0])
        com = (m1 * arm_com + m3 * body_com) / (m1 + m3)
        inertia = (links[0].inertia + m1 * np.sum((arm_com - com) ** 2)
                   + links[2].inertia + m3 * np.sum((body_com - com) ** 2))
        two = TwoLink(
            mass=(m1 + m3, m2), com=(tuple(com), (links[1].com, 0.0)),
            inertia=(inertia, links[1].inertia), joint_offset=(l1, 0.0),
            tip=(links[1].length, 0.0), damping=(links[0].damping, links[1].damping),
            gravity_vector=(0.0, -g),
        )
        for _ in range(N_STATES):
            q2, v2 = rng.uniform(-PI, PI, 2), rng.uniform(-3.0, 3.0, 2)
            q3, v3 = np.r_[q2, theta3], np.r_[v2, 0.0]
            np.testing.assert_allclose(two.mass_matrix(q2), robot.mass_matrix(q3)[:2, :2])
            np.testing.assert_allclose(two.coriolis(q2, v2), robot.coriolis(q3, v3)[:2],
                                       atol=1e-12)
            np.testing.assert_allclose(two.gravity(q2), robot.gravity(q3)[:2], atol=1e-12)
            assert two.energy(q2, v2) == pytest.approx(robot.energy(q3, v3), abs=1e-12)
            np.testing.assert_allclose(two.end_effector(q2), robot.end_effector(q3),
                                       atol=1e-14)


# The double pendulum of example-robot-data -----------------------------------------


def test_double_pendulum_urdf_is_read_in_its_y_z_plane():
    """The URDF gives masses, (y, z) COMs, ixx, (y, z) joint offsets, damping 0.05 and
    the base at joint 1's origin (0, 0.035); its x offsets, along the axes, drop out."""
    model = two_link_from_double_pendulum_urdf(double_pendulum_urdf_path())
    assert model.mass == (0.26703, 0.33238)
    assert model.com == ((2.1727e-06, 0.036012), (1.9371e-10, 0.10088))
    assert model.inertia == (0.00040827, 0.0011753)
    assert model.joint_offset == (0.0, 0.1)
    assert model.base == (0.0, 0.035)
    assert model.damping == (0.05, 0.05)
    assert model.gravity_vector == (0.0, -9.81)
    assert model.tip == DOUBLE_PENDULUM_TIP


def test_double_pendulum_zero_configuration_is_inverted():
    """At q = 0 both links point up (+z) and U is at its maximum; at q = (π, 0) they hang
    down with the tip at base − (0, 0.3)."""
    model = two_link_from_double_pendulum_urdf(double_pendulum_urdf_path())
    np.testing.assert_allclose(model.end_effector([0.0, 0.0]), [0.0, 0.335])
    np.testing.assert_allclose(model.end_effector([PI, 0.0]), [0.0, -0.265], atol=1e-15)
    up, down = model.potential_energy([0.0, 0.0]), model.potential_energy([PI, 0.0])
    rng = np.random.default_rng(3)
    others = [model.potential_energy(q) for q in rng.uniform(-PI, PI, (50, 2))]
    assert down < min(others) and max(others) < up
