"""Sensors and actuators that depart from the ideal (brachio.robustness.wrappers)."""

import numpy as np
import pytest

from brachio import ParamsError
from brachio.robustness.wrappers import DelayedState, FirstOrderActuator, NoisyTorque, NoisyVelocity


class Echo:
    """Returns the first two entries of the state it sees, and remembers it."""

    def __init__(self):
        self.seen = []
        self.resets = 0

    def reset(self, x0):
        self.resets += 1

    def __call__(self, t, x):
        self.seen.append(np.array(x))
        return x[:2].copy()

    def step_info(self):
        return {"calls": len(self.seen)}


def test_velocity_noise_touches_only_the_speeds_and_is_seeded():
    """Noisy velocity leaves the angles alone, and the same seed gives the same noise."""
    x = np.arange(6.0)
    a, b = Echo(), Echo()
    NoisyVelocity(a, 0.3, 3, np.random.default_rng(1))(0.0, x)
    NoisyVelocity(b, 0.3, 3, np.random.default_rng(1))(0.0, x)
    np.testing.assert_array_equal(a.seen[0][:3], x[:3])
    assert np.all(a.seen[0][3:] != x[3:])
    np.testing.assert_array_equal(a.seen[0], b.seen[0])


def test_torque_noise_has_the_asked_spread():
    """The applied torque's noise has the standard deviation asked for."""
    wrapped = NoisyTorque(lambda t, x: np.zeros(2), 2.0, np.random.default_rng(0))
    u = np.array([wrapped(0.0, np.zeros(6)) for _ in range(4000)])
    assert abs(u.std() - 2.0) < 0.1


def test_first_order_actuator_follows_the_command_and_saturates():
    """k = 1 is the ideal actuator, k = 0.5 goes half way per call, and the torque saturates."""
    command = lambda t, x: np.array([10.0, -40.0])  # noqa: E731
    ideal = FirstOrderActuator(command, 1.0, np.array([30.0, 30.0]))
    np.testing.assert_allclose(ideal(0.0, None), [10.0, -30.0])
    slow = FirstOrderActuator(command, 0.5, np.array([30.0, 30.0]))
    np.testing.assert_allclose(slow(0.0, None), [5.0, -20.0])
    np.testing.assert_allclose(slow(0.0, None), [7.5, -30.0])
    slow.reset(None)
    np.testing.assert_allclose(slow.tau, [0.0, 0.0])


def test_wrappers_forward_reset_and_step_info():
    """A wrapper resets its inner controller and reports the inner controller's stats."""
    inner = Echo()
    wrapped = NoisyVelocity(inner, 0.0, 3, np.random.default_rng(0))
    wrapped.reset(np.zeros(6))
    wrapped(0.0, np.zeros(6))
    assert inner.resets == 1 and wrapped.step_info() == {"calls": 1}


def test_delayed_state_interpolates_a_cubic_motion_exactly():
    """Between samples the delayed angle is the cubic Hermite one (exact for a cubic motion), the
    speed the linear one (off by at most h²·max|v''|/8)."""
    inner = Echo()
    delayed = DelayedState(inner, 0.013, 1)
    q = lambda t: 1.0 + 2.0 * t - 3.0 * t**2 + 0.5 * t**3  # noqa: E731
    v = lambda t: 2.0 - 6.0 * t + 1.5 * t**2  # noqa: E731
    for k in range(5):
        t = 0.01 * k
        delayed.record(t, np.array([q(t), v(t)]))
    delayed(0.04, np.array([q(0.04), v(0.04)]))
    np.testing.assert_allclose(inner.seen[-1][0], q(0.04 - 0.013), atol=1e-12)
    np.testing.assert_allclose(inner.seen[-1][1], v(0.04 - 0.013), rtol=0, atol=0.01**2 * 3.0 / 8)


def test_delayed_state_holds_the_first_state_before_the_run():
    """Before the first sample the controller sees the initial state; with no delay, the current one."""
    inner = Echo()
    delayed = DelayedState(inner, 0.04, 1)
    delayed(0.0, np.array([1.0, 0.0]))
    delayed(0.02, np.array([2.0, 0.0]))
    np.testing.assert_array_equal(inner.seen[-1], [1.0, 0.0])
    now = DelayedState(inner, 0.0, 1)
    now(0.0, np.array([3.0, 1.0]))
    np.testing.assert_array_equal(inner.seen[-1], [3.0, 1.0])


@pytest.mark.parametrize("make", [
    lambda: NoisyVelocity(Echo(), -1.0, 3, np.random.default_rng(0)),
    lambda: DelayedState(Echo(), float("nan"), 3),
    lambda: FirstOrderActuator(Echo(), 0.0, np.ones(2)),
])  # fmt: skip
def test_bad_sizes_are_refused_by_name(make):
    """A negative noise, a non-finite delay or a null gain raise a ParamsError naming the field."""
    with pytest.raises(ParamsError, match="sigma|delay|gain"):
        make()


class Gripping(Echo):
    """An Echo that also records the grips it is told of."""

    def __init__(self):
        super().__init__()
        self.grips = []

    def on_grip(self, grip):
        self.grips.append(grip)


def test_wrappers_forward_each_grip():
    """On a line a wrapper tells its inner controller of each catch (``on_grip``), through any depth."""
    inner = Gripping()
    wrapped = NoisyTorque(NoisyVelocity(inner, 0.1, 3, np.random.default_rng(0)), 0.1, np.random.default_rng(1))
    wrapped.on_grip("grip 2")
    assert inner.grips == ["grip 2"]
    NoisyVelocity(Echo(), 0.1, 3, np.random.default_rng(0)).on_grip("grip 2")  # an inner without on_grip is fine


def test_after_a_catch_the_delay_sees_the_old_states_in_the_new_root():
    """The recorded states are re-rooted at a catch, their angles continuous up to the new root's wrapped one."""
    from brachio.reroot import reroot_state, wrap

    inner = Gripping()
    delayed = DelayedState(inner, 0.02, 3)
    states = [np.array([0.3 + 0.4 * k, 2.9 + 0.05 * k, -0.2, 1.0, 0.5, -2.0]) for k in range(4)]
    for k, x in enumerate(states):
        delayed.record(0.01 * k, x)
    delayed.on_grip("grip")
    for k, x in enumerate(states):
        seen = delayed.state_at(0.01 * k)
        np.testing.assert_allclose(wrap(seen[:3]), reroot_state(x)[:3], atol=1e-12)
        np.testing.assert_allclose(seen[3:], reroot_state(x)[3:], atol=1e-12)
    angles = np.array([delayed.state_at(0.01 * k)[:3] for k in range(4)])
    assert np.max(np.abs(np.diff(angles, axis=0))) < 0.5  # no 2π jump to interpolate across
    np.testing.assert_allclose(angles[-1], reroot_state(states[-1])[:3], atol=1e-12)
    assert inner.grips == ["grip"]


def test_after_a_catch_the_actuator_holds_the_same_generalised_force():
    """The actuator's held torque is mapped to the new root as the plant maps the torque, P^T τ."""
    from brachio.reroot import P

    actuator = FirstOrderActuator(Gripping(), 0.5, np.array([30.0, 30.0]))
    actuator.tau = np.array([4.0, -3.0])
    actuator.on_grip("grip")
    np.testing.assert_allclose(actuator.tau, (P.T @ np.array([0.0, 4.0, -3.0]))[1:])
    assert actuator.inner.grips == ["grip"]
