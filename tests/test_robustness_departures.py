"""How the plant departs from the model (brachio.robustness.departures)."""

import numpy as np
import pytest

from brachio import ParamsError, Robot
from brachio.robustness.departures import (
    CoulombFriction,
    DampingShift,
    Delay,
    LinkScale,
    Nominal,
    TorqueNoise,
    TorqueResponse,
    VelocityNoise,
)
from brachio.robustness.wrappers import DelayedState, FirstOrderActuator, NoisyTorque, NoisyVelocity

ROBOT = Robot()
RNG = np.random.default_rng(0)


def test_the_nominal_world_is_the_model():
    """No departure: the plant is the robot, the controller unwrapped, no disturbance."""
    controller = object()
    world = Nominal().apply(ROBOT, controller, RNG, 0.01)
    assert world.plant is ROBOT and world.controller is controller and world.disturbance is None


@pytest.mark.parametrize("field", ["mass", "com", "inertia"])
def test_link_scale_changes_one_parameter_of_one_link(field):
    """Scaling a link's mass, centre of mass or inertia leaves every other parameter as it was."""
    plant = LinkScale(1, field, 1.2).plant(ROBOT)
    for k, (old, new) in enumerate(zip(ROBOT.params.links, plant.params.links)):
        for name in ("mass", "com", "inertia", "length", "damping"):
            factor = 1.2 if (k == 1 and name == field) else 1.0
            assert getattr(new, name) == pytest.approx(getattr(old, name) * factor)


def test_damping_shift_never_goes_below_zero():
    """A damping shift is added to the joint's damping and clipped at zero."""
    assert DampingShift(2, 0.05).plant(ROBOT).damping[2] == pytest.approx(0.45)
    assert DampingShift(0, -0.2).plant(ROBOT).damping[0] == 0.0


def test_coulomb_friction_opposes_the_motion():
    """Coulomb friction has the asked magnitude at speed and opposes each joint's motion."""
    friction = CoulombFriction(1.0).disturbance(ROBOT, RNG, 0.01)
    tau = friction(0.0, np.array([0.0, 0.0, 0.0, 2.0, -2.0, 0.0]))
    np.testing.assert_allclose(tau, [-1.0, 1.0, 0.0], atol=1e-12)


@pytest.mark.parametrize("departure, kind", [
    (VelocityNoise(0.1), NoisyVelocity),
    (TorqueNoise(1.0), NoisyTorque),
    (TorqueResponse(0.5), FirstOrderActuator),
    (Delay(0.02), DelayedState),
])  # fmt: skip
def test_sensor_and_actuator_departures_wrap_the_controller(departure, kind):
    """Noise, actuator and delay departures wrap the controller and keep the plant."""
    world = departure.apply(ROBOT, lambda t, x: np.zeros(2), RNG, 0.01)
    assert isinstance(world.controller, kind) and world.plant is ROBOT


def test_delay_learns_the_plant_samples_through_the_disturbance_hook():
    """The delay's disturbance adds no torque and records the sample for the wrapper."""
    world = Delay(0.01).apply(ROBOT, lambda t, x: np.zeros(2), RNG, 0.01)
    x = np.arange(6.0)
    np.testing.assert_array_equal(world.disturbance(0.0, x), np.zeros(3))
    np.testing.assert_array_equal(world.controller.state_at(0.0), x)


@pytest.mark.parametrize("make, field", [
    (lambda: LinkScale(3, "mass", 1.0), "link"),
    (lambda: LinkScale(0, "length", 1.0), "field"),
    (lambda: LinkScale(0, "mass", 0.0), "scale"),
    (lambda: CoulombFriction(-1.0), "force"),
    (lambda: TorqueResponse(0.0), "gain"),
    (lambda: VelocityNoise("big"), "sigma"),
])  # fmt: skip
def test_bad_departures_name_the_field(make, field):
    """A departure with a bad field raises a ParamsError naming it and its value."""
    with pytest.raises(ParamsError) as error:
        make()
    assert error.value.field == field
