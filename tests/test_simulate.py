"""Specification of brachio.simulate: zero-order hold on an RK4 plant, failures recorded."""

import numpy as np
import pytest

from brachio import ParamsError, Robot, simulate
from brachio.controllers import Controller, ZeroTorque

X1 = np.array([-np.pi, 0.0, np.pi / 2, 0.0, 0.0, 0.0])


@pytest.fixture(scope="module")
def robot():
    return Robot()


class Recorder(Controller):
    """Returns a torque that changes at every call, and remembers its calls."""

    def __init__(self):
        self.calls, self.resets = [], []

    def reset(self, x0):
        self.resets.append(x0.copy())

    def __call__(self, t, x):
        self.calls.append(t)
        return np.array([np.sin(len(self.calls)), np.cos(len(self.calls))])

    def step_info(self):
        return {"cost": float(len(self.calls)), "status": "ok"}


def test_hanging_at_rest_stays_at_rest(robot):
    """With no torque, the robot hanging straight down is an equilibrium."""
    x0 = np.array([-np.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0])
    trajectory = simulate(robot, x0, ZeroTorque(), 1.0)
    np.testing.assert_allclose(trajectory.x, np.tile(x0, (101, 1)), atol=1e-12)


def test_zero_order_hold(robot):
    """The controller is called every control interval and its torque held in between."""
    controller = Recorder()
    trajectory = simulate(robot, X1, controller, 0.5, dt=0.01, control_interval=0.03)
    assert len(trajectory.t) == 51 and trajectory.u.shape == (50, 2)
    np.testing.assert_allclose(controller.calls, 0.03 * np.arange(17), atol=1e-12)
    np.testing.assert_allclose(trajectory.control_t, controller.calls)
    for k in range(50):
        np.testing.assert_array_equal(trajectory.u[k], trajectory.u[3 * (k // 3)])
    np.testing.assert_array_equal(controller.resets[0], X1)


def test_step_info_is_recorded(robot):
    """What step_info() reports lands in the trajectory's stats, one entry per call."""
    trajectory = simulate(robot, X1, Recorder(), 0.2)
    np.testing.assert_array_equal(trajectory.stats["cost"], np.arange(1, 11))
    assert list(trajectory.stats["status"]) == ["ok"] * 10
    assert trajectory.stats["solve_time"].shape == (10,)
    assert not trajectory.stats["fallback"].any()


def test_plant_matches_fine_rk4(robot):
    """Each sample is `substeps` RK4 steps of the plant under the held torque."""
    trajectory = simulate(robot, X1, Recorder(), 0.1, substeps=3)
    x = X1.copy()
    for k in range(10):
        for _ in range(3):
            x = robot.rk4_step(x, trajectory.u[k], 0.01 / 3)
    np.testing.assert_allclose(trajectory.x[-1], x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(trajectory.ee[-1], robot.end_effector(x[:3]), atol=1e-12)
    np.testing.assert_allclose(trajectory.ee_vel[-1], robot.end_effector_velocity(x[:3], x[3:]), atol=1e-12)


def test_damped_free_swing_loses_energy(robot):
    """With friction and no torque, mechanical energy never increases."""
    trajectory = simulate(robot, X1, ZeroTorque(), 3.0)
    energy = np.array([robot.energy(q, v) for q, v in zip(trajectory.q, trajectory.v)])
    assert np.all(np.diff(energy) <= 1e-9)
    assert energy[-1] < energy[0] - 1.0


class Failing(Controller):
    """Raises on its third call and returns NaN on its fifth."""

    def __init__(self):
        self.n = 0

    def __call__(self, t, x):
        self.n += 1
        if self.n == 3:
            raise RuntimeError("solver exploded")
        if self.n == 5:
            return np.array([np.nan, 0.0])
        return np.array([float(self.n), -float(self.n)])


def test_failed_control_call_is_recorded_not_fatal(robot):
    """An exception or a NaN torque holds the previous torque, is recorded, and the run goes on
    (to its end, but 2 fallbacks of 10 calls are more than a successful run allows)."""
    trajectory = simulate(robot, X1, Failing(), 0.2)
    assert trajectory.status == "ok" and len(trajectory.t) == 21
    assert not trajectory.success
    np.testing.assert_array_equal(trajectory.failed_steps, [2, 4])
    assert "solver exploded" in trajectory.stats["error"][2]
    assert "non-finite" in trajectory.stats["error"][4]
    np.testing.assert_array_equal(trajectory.u[4], [2.0, -2.0])  # call 3 held call 2's torque
    np.testing.assert_array_equal(trajectory.u[8], [4.0, -4.0])  # call 5 held call 4's torque


def test_torque_saturates_at_the_actuator(robot):
    """A torque beyond τ_max is clipped by the plant and the clip is flagged."""
    trajectory = simulate(robot, X1, lambda t, x: np.array([100.0, -5.0]), 0.1)
    np.testing.assert_array_equal(trajectory.u, np.tile([30.0, -5.0], (10, 1)))
    assert trajectory.stats["clipped"].all()


def test_divergence_stops_the_run_and_keeps_what_was_simulated(robot):
    """A plant driven to a non-finite state stops early with the samples so far and a status."""
    trajectory = simulate(robot, X1, lambda t, x: np.array([1e300, 1e300]), 0.5, saturate=False)
    assert not trajectory.success and trajectory.status.startswith("diverged")
    assert len(trajectory.t) < 51 and np.all(np.isfinite(trajectory.x))
    assert len(trajectory.u) == len(trajectory.t) - 1


def test_disturbance_pushes_the_plant(robot):
    """An external joint torque changes the motion; a zero one changes nothing."""
    free = simulate(robot, X1, ZeroTorque(), 0.5)
    zero = simulate(robot, X1, ZeroTorque(), 0.5, disturbance=lambda t, x: np.zeros(3))
    pushed = simulate(robot, X1, ZeroTorque(), 0.5, disturbance=lambda t, x: np.array([5.0, 0, 0]))
    np.testing.assert_allclose(zero.x, free.x, atol=1e-12)
    assert np.max(np.abs(pushed.q - free.q)) > 0.05


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"x0": np.zeros(5)}, "x0"),
        ({"x0": np.array([np.nan, 0, 0, 0, 0, 0])}, "x0"),
        ({"control_interval": 0.025}, "control_interval"),
        ({"control_interval": 0.0}, "control_interval"),
        ({"dt": -0.01}, "dt"),
        ({"duration": 0.0}, "duration"),
        ({"substeps": 0}, "substeps"),
    ],
)
def test_bad_arguments_name_the_field(robot, kwargs, field):
    """Refused arguments raise ParamsError naming the argument."""
    arguments = {"x0": X1, "duration": 0.1, **kwargs}
    x0 = arguments.pop("x0")
    duration = arguments.pop("duration")
    with pytest.raises(ParamsError) as caught:
        simulate(robot, x0, ZeroTorque(), duration, **arguments)
    assert caught.value.field == field
