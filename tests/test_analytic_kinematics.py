"""Tests of brachio.analytic_kinematics, the oracle's hand-derived positions and Jacobians, without Pinocchio."""

from __future__ import annotations


import numpy as np
from analytic_models import directional, imported_modules, jacobian, model, random_states, rng  # noqa: F401 - model and rng are fixtures

from brachio.analytic_kinematics import rotation


def test_analytic_kinematics_imports_only_numpy_and_plain_brachio_modules():
    """brachio.analytic_kinematics imports numpy and brachio's plain-data modules, never Pinocchio."""
    imported = imported_modules("analytic_kinematics.py")
    assert imported <= {"__future__", "dataclasses", "typing", "numpy", "numpy.typing", ".exceptions"}


# Kinematics -----------------------------------------------------------------------


def test_end_effector_jacobian_matches_finite_differences(model, rng):
    """end_effector_jacobian(q) equals the central finite-difference Jacobian."""
    for q, _, _ in random_states(model, rng):
        J = model.end_effector_jacobian(q)
        np.testing.assert_allclose(J, jacobian(model.end_effector, q, 1e-6), atol=1e-9)


def test_end_effector_velocity_is_derivative_along_motion(model, rng):
    """end_effector_velocity(q, v) = J(q) v = d/dt end_effector(q + t v) at t = 0."""
    for q, v, _ in random_states(model, rng):
        velocity = model.end_effector_velocity(q, v)
        np.testing.assert_allclose(velocity, model.end_effector_jacobian(q) @ v, rtol=1e-14)
        np.testing.assert_allclose(
            velocity, directional(model.end_effector, q, v, 1e-6), atol=1e-8
        )


def test_com_jacobians_match_finite_differences(model, rng):
    """com_jacobians(q), from which T is computed, are the derivatives of com_positions."""
    for q, _, _ in random_states(model, rng):
        expected = jacobian(lambda x: model.com_positions(x).ravel(), q, 1e-6)
        np.testing.assert_allclose(
            model.com_jacobians(q), expected.reshape(-1, 2, model.nv), atol=1e-9
        )


def test_link_frames_follow_the_angle_convention(model, rng):
    """Link angles are φ_0 = q_0, φ_j = q_0 + q_j; the shoulder is at joint offset from
    the base, turned by q_0; the support hand is the base whatever q."""
    masses = model.link_masses
    for q, v, _ in random_states(model, rng):
        np.testing.assert_allclose(model.link_angles(q), np.r_[q[0], q[0] + q[1:]])
        np.testing.assert_allclose(model.angle_jacobian() @ v, np.r_[v[0], v[0] + v[1:]])
        base = model.support_hand(np.zeros(model.nq))
        np.testing.assert_array_equal(model.support_hand(q), base)
        shoulder_at_zero = model.shoulder(np.zeros(model.nq)) - base
        np.testing.assert_allclose(model.shoulder(q), base + rotation(q[0]) @ shoulder_at_zero)
        centre = masses @ model.com_positions(q) / masses.sum()
        np.testing.assert_allclose(model.center_of_mass(q), centre)
