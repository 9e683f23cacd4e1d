"""The first-order actuator learnt online (brachio.controllers.actuator_estimate)."""

import numpy as np
import pytest

from brachio import ParamsError
from brachio.controllers.actuator_estimate import FirstOrderActuatorEstimate

TAU_MAX = np.array([30.0, 30.0])


def _drive(estimate, gain, wanted, tau=None):
    """Send each wanted torque through the estimate's inverse to a first-order actuator of ``gain``; the applied torques."""
    tau = np.zeros(2) if tau is None else tau
    applied = []
    for target in wanted:
        command, _ = estimate.command(target)
        tau = np.clip(tau + gain * (command - tau), -TAU_MAX, TAU_MAX)
        estimate.observe(tau)  # the observer reads it back at the next call
        applied.append(tau.copy())
    return np.array(applied)


@pytest.mark.parametrize("gain", [0.1, 0.5, 1.0, 1.6, 2.0])
def test_the_gain_is_learnt_and_the_inverse_delivers_the_wanted_torque(gain):
    """From exact readings the gain is found within 1 %, after which the actuator delivers what is wanted."""
    rng = np.random.default_rng(1)
    wanted = rng.uniform(-1.0, 1.0, size=(60, 2))  # within reach of the slowest actuator through the box
    estimate = FirstOrderActuatorEstimate(TAU_MAX)
    applied = _drive(estimate, gain, wanted)
    assert estimate.gain == pytest.approx(gain, rel=0.01)
    np.testing.assert_allclose(applied[-20:], wanted[-20:], atol=1e-6)


def test_before_enough_excitation_the_command_passes_through():
    """With no reading yet the gain is 1 and the command is the wanted torque (clipped to the box)."""
    estimate = FirstOrderActuatorEstimate(TAU_MAX)
    assert estimate.gain == 1.0
    command, expected = estimate.command(np.array([1.0, 40.0]))
    np.testing.assert_array_equal(command, [1.0, 30.0])
    np.testing.assert_array_equal(expected, command)


def test_saturated_readings_are_left_out_of_the_fit():
    """Readings at the torque limit (where the actuator clips) teach nothing: the gain stays 1."""
    estimate = FirstOrderActuatorEstimate(TAU_MAX)
    for _ in range(20):
        estimate.command(np.array([30.0, -30.0]))
        estimate.observe(np.array([30.0, -30.0]))
    assert estimate.gain == 1.0


def test_a_skipped_reading_breaks_the_pair():
    """After skip() the next reading starts a new pair instead of pairing with a stale torque."""
    estimate = FirstOrderActuatorEstimate(TAU_MAX, min_excitation=1e-9)
    estimate.observe(np.zeros(2))
    estimate.command(np.array([2.0, 2.0]))
    estimate.skip()
    estimate.observe(np.array([9.0, 9.0]))  # would read as a gain of 4.5 if paired with zero
    assert estimate.gain == 1.0


@pytest.mark.parametrize("sigma", [2.75, 5.5])
def test_a_torque_noise_on_an_ideal_actuator_is_not_read_as_a_gain(sigma):
    """Readings of an ideal actuator plus white torque noise: the gain stays 1 throughout (the fit never stands 3
    standard errors off 1), where the fit without the test scatters around 1 by several percent."""
    rng = np.random.default_rng(0)
    gated, plain = FirstOrderActuatorEstimate(TAU_MAX), FirstOrderActuatorEstimate(TAU_MAX, significance=0.0)
    gains, fits = [], []
    for k in range(300):
        wanted = 8.0 * np.sin(0.05 * k + np.array([0.0, 1.0]))
        noise = sigma * rng.standard_normal(2)
        for estimate, record in ((gated, gains), (plain, fits)):
            command, _ = estimate.command(wanted)
            estimate.observe(command + noise)
            record.append(estimate.gain)
    assert all(gain == 1.0 for gain in gains)
    assert np.max(np.abs(np.array(fits[50:]) - 1.0)) > 0.02


@pytest.mark.parametrize("field, kwargs", [
    ("forgetting", {"forgetting": 0.0}), ("min_excitation", {"min_excitation": 0.0}), ("bounds", {"bounds": (1.5, 2.0)}),
    ("significance", {"significance": -1.0}),
])  # fmt: skip
def test_bad_settings_are_refused_by_name(field, kwargs):
    """Settings out of range raise a ParamsError naming the field."""
    with pytest.raises(ParamsError, match=field):
        FirstOrderActuatorEstimate(TAU_MAX, **kwargs)
