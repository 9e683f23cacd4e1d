"""Pushes: Gaussian torque pulses and a push on the body (brachio.robustness.pushes)."""

import math

import numpy as np
import pytest

from brachio import ParamsError, Robot
from brachio.robustness.pushes import Pulse, Pushes, body_push_jacobian

ROBOT = Robot()


def test_the_held_samples_carry_the_pulse_exact_impulse():
    """The per-sample means of a pulse add up to its impulse Aσ√(2π)."""
    pulse = Pulse(time=1.0, width=0.07, amplitude=-12.0)
    dt = 0.01
    total = sum(pulse.mean_over(k * dt, dt) * dt for k in range(300))
    assert total == pytest.approx(pulse.impulse, rel=1e-9)
    assert pulse.impulse == pytest.approx(-12.0 * 0.07 * math.sqrt(2 * math.pi))


def test_drawn_pulses_keep_their_ranges_and_spacing():
    """Every pulse lies in the window, its width and amplitude in range, a joint's pulses 1 s apart."""
    pushes = Pushes(window=(0.5, 3.5), amplitudes=(2.5, 25.0))
    rng = np.random.default_rng(3)
    for _ in range(20):
        joints, body = pushes.draw(rng, 3)
        assert len(body) == 1 and all(len(p) == 3 for p in joints)
        for pulses in joints:
            times = [p.time for p in pulses]
            assert np.all(np.diff(times) >= 1.0 - 1e-12)
        for p in [*body, *(p for pulses in joints for p in pulses)]:
            assert 0.5 <= p.time <= 3.5 and 0.05 <= p.width <= 0.1 and 2.5 <= abs(p.amplitude) <= 25.0


def test_body_push_jacobian_matches_the_planar_kinematics():
    """The body's centre of mass moves along the line as -l1 sin θ1 - c3 sin(θ1+θ3) (and -c3 sin(θ1+θ3))."""
    q = np.array([-2.1, 0.7, 1.3])
    l1, c3 = ROBOT.params.links[0].length, ROBOT.params.links[2].com
    expected = [-l1 * math.sin(q[0]) - c3 * math.sin(q[0] + q[2]), 0.0, -c3 * math.sin(q[0] + q[2])]
    np.testing.assert_allclose(body_push_jacobian(ROBOT, q), expected, atol=1e-12)


def test_pulses_that_cannot_fit_are_refused():
    """Three pulses 1 s apart do not fit a 1.5 s window: a ParamsError names the spacing."""
    with pytest.raises(ParamsError, match="spacing"):
        Pushes(window=(0.5, 2.0))
