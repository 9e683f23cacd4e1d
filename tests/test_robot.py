"""Specification of brachio.robot: one builder for every robot, frame kinematics in world coordinates, the base.

Each robot is paired with a hand-derived reference (``brachio.analytic``, tests/robot_pairs.py).
"""

from __future__ import annotations

import numpy as np
import pytest
from reference_models import DOUBLE_PENDULUM_TIP_3D, double_pendulum_urdf_path
from robot_pairs import assert_matches_reference, central_difference, close, double_pendulum_pair, pair, states  # noqa: F401 - pair is a fixture

from brachio import FrameNotFound, ParamsError, Robot, RobotParams, urdf
from brachio.placement import Base


KINEMATICS = {
    "end_effector": ("q",),  # planar (x, y)
    "end_effector_velocity": ("q", "v"),
    "end_effector_jacobian": ("q",),
    "center_of_mass": ("q",),
}


@pytest.mark.parametrize("quantity", sorted(KINEMATICS))
def test_kinematics_match_the_hand_derived_model(pair, quantity):
    """Each quantity of Robot equals the hand-derived one at 200 random states, to 1e-10."""
    assert_matches_reference(pair, KINEMATICS, quantity)


def test_end_effector_derivatives_agree(pair):
    """The one-pass end_effector_derivatives returns the same X, Ẋ, J as the single calls."""
    robot, reference = pair
    for q, v, _ in list(states(robot))[:20]:
        X, Xdot, J, _ = robot.end_effector_derivatives(q, v)
        close(X, reference.end_effector(q))
        close(Xdot, reference.end_effector_velocity(q, v))
        close(J, reference.end_effector_jacobian(q))


def test_end_effector_velocity_derivatives_match_finite_differences(pair):
    """∂Ẋ/∂θ of end_effector_derivatives meets central differences of the hand velocity."""
    robot, _ = pair
    for q, v, _ in list(states(robot, seed=8))[:20]:
        _, _, J, dXdot_dq = robot.end_effector_derivatives(q, v)
        fd = central_difference(lambda x: robot.end_effector_velocity(x, v), q)
        assert np.max(np.abs(dXdot_dq - fd)) < 1e-6 * max(np.max(np.abs(fd)), 1.0)
        fd_v = central_difference(lambda x: robot.end_effector_velocity(q, x), v)
        assert np.max(np.abs(J - fd_v)) < 1e-6 * max(np.max(np.abs(fd_v)), 1.0)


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


def test_double_pendulum_from_example_robot_data():
    """example-robot-data's double pendulum loads as a two-link brachiator, first joint passive."""
    robot, _ = double_pendulum_pair()
    assert (robot.nq, robot.nu) == (2, 1)
    np.testing.assert_array_equal(robot.B, [[0], [1]])
    np.testing.assert_array_equal(robot.damping, [0.05, 0.05])
    assert np.all(np.isinf(robot.q_upper)) and np.all(np.isinf(robot.tau_max))
    np.testing.assert_allclose(robot.plane, [[0, 1, 0], [0, 0, 1]])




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


def _same_robot(first, second, frames):
    """Two robots with bit-identical dynamics, limits and frame kinematics at seeded states."""
    for name in ("B", "damping", "plane", "q_lower", "q_upper", "v_max", "tau_max", "actuated"):
        np.testing.assert_array_equal(getattr(first, name), getattr(second, name), err_msg=name)
    assert first.end_effector_frame == second.end_effector_frame
    for q, v, u in list(states(first, seed=4))[:20]:
        np.testing.assert_array_equal(first.forward_dynamics(q, v, u), second.forward_dynamics(q, v, u))
        np.testing.assert_array_equal(first.mass_matrix(q), second.mass_matrix(q))
        for frame in frames:
            for a, b in zip(first.frame_derivatives(q, v, frame), second.frame_derivatives(q, v, frame)):
                np.testing.assert_array_equal(a, b, err_msg=frame)


def test_from_params_and_from_urdf_are_equal_constructors():
    """The brachiator from its parameters and from its URDF string are the same robot, bit for bit."""
    params = RobotParams.paper().replace_link(2, mass=2.5)
    by_params = Robot.from_params(params)
    by_urdf = Robot.from_urdf(urdf.build(params), end_effector="swing_hand", support="support_hand", gravity=params.gravity)
    _same_robot(by_params, by_urdf, ["swing_hand", "support_hand", "body"])
    assert by_params.params == params and by_urdf.params is None
    _same_robot(Robot(), Robot.from_params(), ["swing_hand"])  # Robot() is Table 1's brachiator


def test_double_pendulum_from_its_file_and_from_its_text_are_the_same_robot():
    """example-robot-data's double pendulum loaded from its path and from its URDF text: the same robot."""
    path = double_pendulum_urdf_path()
    from_file = Robot.from_urdf(path, end_effector="link2", end_effector_offset=DOUBLE_PENDULUM_TIP_3D)
    text = open(path, encoding="utf-8").read()
    from_text = Robot.from_urdf(text, end_effector="link2", end_effector_offset=DOUBLE_PENDULUM_TIP_3D,
                                package_dirs=from_file.package_dirs)  # fmt: skip
    _same_robot(from_file, from_text, ["link2_tip", "link1"])
    assert from_text.visual_model().ngeoms == from_file.visual_model().ngeoms == 3


@pytest.mark.parametrize("build", ["brachiator", "double_pendulum"])
def test_base_moves_every_frame_and_leaves_the_dynamics(build):
    """On a base at (x, y) every frame and the centre of mass move by (x, y); velocities, Jacobians and dynamics do not change."""
    robot = Robot() if build == "brachiator" else double_pendulum_pair()[0]
    placed = robot.with_base(Base(1.25, -0.4))
    shift = np.array([1.25, -0.4])
    assert placed.base == Base(1.25, -0.4) and robot.base == Base()
    frames = [f.name for f in robot.model.frames][1:]  # all but the universe, which stays the world
    for q, v, u in list(states(robot, seed=5))[:20]:
        for frame in frames:
            X, Xdot, J, D = robot.frame_derivatives(q, v, frame)
            X_p, Xdot_p, J_p, D_p = placed.frame_derivatives(q, v, frame)
            close(X_p, X + shift)
            close(placed.frame_position(q, frame), X + shift)
            for a, b in ((Xdot_p, Xdot), (J_p, J), (D_p, D)):
                close(a, b)
        close(placed.center_of_mass(q), robot.center_of_mass(q) + shift)
        close(placed.forward_dynamics(q, v, u), robot.forward_dynamics(q, v, u))
        close(placed.mass_matrix(q), robot.mass_matrix(q))
        close(placed.inverse_dynamics(q, v, u @ robot.B.T), robot.inverse_dynamics(q, v, u @ robot.B.T))
    mass = sum(inertia.mass for inertia in robot.model.inertias[1:])  # the bodies that move (not the world)
    q = np.zeros(robot.nq)
    g = float(np.linalg.norm(robot.model.gravity.linear))
    close(placed.potential_energy(q) - robot.potential_energy(q), mass * g * -0.4)


def test_base_at_the_origin_is_the_unplaced_robot():
    """Robot(base=Base()) and with_base(Base()) give today's numbers, bit for bit."""
    _same_robot(Robot(), Robot(base=Base()), ["swing_hand", "support_hand"])
    _same_robot(Robot(), Robot().with_base(Base(2.0, 0.0)).with_base(Base()), ["swing_hand", "body"])


def test_base_hand_roots_the_brachiator_at_its_other_hand():
    """Base(hand=1) builds the robot of swapped_params; back to hand 0 gives the parameters exactly."""
    from brachio.reroot import swapped_params

    params = RobotParams.paper().replace_link(0, com=0.3)
    other = Robot(params, base=Base(0.5, 0.0, hand=1))
    assert other.params == swapped_params(params)
    assert other.with_base(Base()).params == params
    np.testing.assert_allclose(other.support_hand(np.array([-2.0, 0.4, 1.0])), [0.5, 0.0], atol=1e-12)
    with pytest.raises(ParamsError, match="base.hand"):
        double_pendulum_pair()[0].with_base(Base(hand=1))


def test_frames_are_named_or_numbered():
    """A frame is asked for by name or id; an unknown one names itself and lists the frames."""
    robot = Robot()
    q = np.array([-2.0, 0.3, 1.1])
    body = robot.model.getFrameId("body")
    np.testing.assert_array_equal(robot.frame_position(q, "body"), robot.frame_position(q, body))
    for bad in ("elbow", robot.model.nframes):
        with pytest.raises(FrameNotFound, match=str(bad)):
            robot.frame_position(q, bad)
