"""The model-based state filter (brachio.controllers.state_filter)."""

import numpy as np
import pytest

from brachio import ParamsError, Robot
from brachio.controllers.state_filter import ModelStateFilter

ROBOT = Robot()
HANGING = np.array([-np.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0])  # both arms and the body straight down: at rest


class Seen:
    def __init__(self):
        self.x = []

    def __call__(self, t, x):
        self.x.append(np.array(x))
        return np.zeros(2)


def test_unit_speed_gain_passes_the_measurement_through():
    """With L_v = 1 and L_q = 0 the controller sees the measured state."""
    inner = Seen()
    pass_through = ModelStateFilter(inner, ROBOT, speed_gain=1.0, angle_gain=0.0)
    for k, speed in enumerate((0.3, -0.2, 0.5)):
        x = HANGING + np.array([0, 0, 0, speed, 0, 0])
        pass_through(0.02 * k, x)
        np.testing.assert_allclose(inner.x[-1], x, atol=1e-12)


def test_the_filter_cuts_the_speed_noise_of_a_robot_at_rest():
    """At rest, speed noise of 0.3 rad/s reaches the controller with less than half its spread."""
    inner = Seen()
    filtered = ModelStateFilter(inner, ROBOT)
    rng = np.random.default_rng(0)
    filtered.reset(HANGING)
    for k in range(300):
        x = HANGING.copy()
        x[3:] += 0.3 * rng.standard_normal(3)
        filtered(0.02 * k, x)
    seen = np.array(inner.x[50:])
    np.testing.assert_array_equal(seen[:, :3], np.tile(HANGING[:3], (len(seen), 1)))
    assert seen[:, 3:].std() < 0.15


def test_bad_gains_are_refused_by_name():
    """A speed gain outside (0, 1] raises a ParamsError naming it."""
    with pytest.raises(ParamsError, match="speed_gain"):
        ModelStateFilter(Seen(), ROBOT, speed_gain=0.0)
