"""The state observer in front of a controller (brachio.controllers.observer)."""

import numpy as np
import pytest

from brachio import ParamsError, Robot, simulate
from brachio.controllers.observer import ObserverGains, StateObserver
from brachio.robustness.wrappers import DelayedState, NoisyTorque, NoisyVelocity

ROBOT = Robot()
HANGING = np.array([-np.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0])  # both arms and the body straight down: at rest
SWINGING = np.array([-2.0, 0.5, 1.0, 0.0, 0.0, 0.0])  # released away from rest: it swings


class Seen:
    """A controller that records what it sees and sends a fixed torque."""

    def __init__(self, u=(0.0, 0.0)):
        self.x = []
        self.u = np.asarray(u, dtype=float)

    def __call__(self, t, x):
        self.x.append(np.array(x))
        return self.u.copy()


def test_pass_through_gains_show_the_measurement():
    """L_v = 1, L_q = L_d = 0 and no delay: the controller sees the measured state."""
    inner = Seen()
    observer = StateObserver(inner, ROBOT, ObserverGains(speed=1.0, angle=0.0))
    for k, speed in enumerate((0.3, -0.2, 0.5)):
        x = HANGING + np.array([0, 0, 0, speed, 0, 0])
        observer(0.02 * k, x)
        np.testing.assert_allclose(inner.x[-1], x, atol=1e-12)


def test_speed_noise_is_cut_to_a_tenth_at_rest():
    """At rest, speed noise of 0.5 rad/s reaches the controller with under a tenth of its spread; angles as measured."""
    inner = Seen()
    observer = StateObserver(inner, ROBOT)
    observer.reset(HANGING)
    rng = np.random.default_rng(0)
    for k in range(200):
        x = HANGING.copy()
        x[3:] += 0.5 * rng.standard_normal(3)
        observer(0.02 * k, x)
    seen = np.array(inner.x[20:])
    np.testing.assert_array_equal(seen[:, :3], np.tile(HANGING[:3], (len(seen), 1)))
    assert seen[:, 3:].std() < 0.05


def _seen_while_swinging(gains, sigma, seed=1, duration=2.0, torque_sigma=0.0):
    """The swinging robot under a constant torque, its speeds measured with noise σ (its torques with ``torque_sigma``):
    what the controller saw, the truth."""
    inner = Seen((0.5, -0.3))
    sensor = NoisyVelocity(StateObserver(inner, ROBOT, gains), sigma, ROBOT.nq, np.random.default_rng(seed))
    sensor = NoisyTorque(sensor, torque_sigma, np.random.default_rng(seed + 1))
    trajectory = simulate(ROBOT.copy(), SWINGING, sensor, duration, dt=0.01, control_interval=0.02)  # 4 RK4 substeps
    seen = np.array(inner.x)
    return seen, trajectory.x[::2][: len(seen)]


@pytest.mark.parametrize("speed", [0.0, 0.05])
def test_noise_free_the_estimate_is_the_true_state(speed):
    """No noise, the model's RK4 step that of the plant (2.5 ms): the controller sees the true state to 1e-12."""
    seen, truth = _seen_while_swinging(ObserverGains(speed=speed, max_step=0.0025), 0.0)
    assert np.abs(truth[:, 3:]).max() > 1.0  # it does swing
    np.testing.assert_allclose(seen, truth, rtol=0.0, atol=1e-12)


@pytest.mark.parametrize("gains", [ObserverGains(speed=0.0), ObserverGains(speed=0.05), ObserverGains(speed=0.2),
                                   ObserverGains(speed=0.0, torque_noise=True)])  # fmt: skip
def test_speed_noise_reaches_the_controller_with_the_weight_squared(gains):
    """Exact angles, σ = 0.5 rad/s while swinging: the speed error's variance is L_v² σ² (dead-beat angle term).

    Measured 2026-12-16: 0.00217 σ² at L_v = 0.05 (0.0025 expected), 3e-12 at L_v = 0 (the
    10 ms model step against the plant's 2.5 ms). The torque noise model finds no torque
    noise in it and keeps to the angles.
    """
    sigma = 0.5
    seen, truth = _seen_while_swinging(gains, sigma, duration=4.0)
    np.testing.assert_array_equal(seen[:, :3], truth[:, :3])
    factor = float(np.mean((seen[1:, 3:] - truth[1:, 3:]) ** 2)) / sigma**2
    assert factor == pytest.approx(gains.speed**2, rel=0.3, abs=1e-8)


@pytest.mark.parametrize("torque_sigma", [2.75, 5.5])
def test_a_torque_noise_model_keeps_the_exact_speeds_of_a_torque_noise(torque_sigma):
    """Exact speeds, torque noise held over each call: from the angles alone the speeds are off by half the noise's
    speed change (rms > 0.05 rad/s); with ``torque_noise`` the controller sees them within 1 mrad/s once 10 calls are
    read (measured 2026-12-16: 3.5e-5 and 1.6e-4 rad/s, the model's 10 ms step and the sensitivity's linearisation)."""
    plain = ObserverGains(speed=0.0)
    for gains, within in ((plain, None), (ObserverGains(speed=0.0, torque_noise=True), 1e-3)):
        seen, truth = _seen_while_swinging(gains, 0.0, duration=2.0, torque_sigma=torque_sigma)
        error = np.abs(seen[12:, 3:] - truth[12:, 3:])
        if within is None:
            assert np.sqrt(np.mean(error**2)) > 0.05
        else:
            assert error.max() < within


def test_the_first_estimate_fuses_the_measurement_with_the_reset_state():
    """The first call's speeds: the prior's plus L_v times the innovation; the measurement when the angles moved."""
    x0 = SWINGING.copy()
    measured = x0 + np.array([0, 0, 0, 0.4, -0.2, 0.1])
    for speed in (0.0, 0.25, 1.0):
        inner = Seen()
        observer = StateObserver(inner, ROBOT, ObserverGains(speed=speed))
        observer.reset(x0)
        observer(0.0, measured)
        np.testing.assert_allclose(inner.x[-1], x0 + speed * (measured - x0), atol=1e-15)
    inner = Seen()
    observer = StateObserver(inner, ROBOT, ObserverGains(speed=0.0))
    observer.reset(x0)
    moved = measured + np.array([0.01, 0, 0, 0, 0, 0])
    observer(0.0, moved)
    np.testing.assert_array_equal(inner.x[-1], moved)


def _seen_against_truth(delay, gains, tau_ext=None, u=(0.0, 0.0), duration=1.0):
    """Run the swinging robot with its sensor ``delay`` late; what the controller saw and the true states."""
    inner = Seen(u)
    observer = StateObserver(inner, ROBOT, gains, delay=delay)
    sensor = DelayedState(observer, delay, ROBOT.nq)
    ext = np.zeros(3) if tau_ext is None else np.asarray(tau_ext, dtype=float)

    def disturbance(t, x):
        sensor.record(t, x)
        return ext

    trajectory = simulate(ROBOT.copy(), SWINGING, sensor, duration, dt=0.01, control_interval=0.02, disturbance=disturbance)
    truth = trajectory.x[::2][: len(inner.x)]
    return np.array(inner.x), truth, observer


def test_a_known_delay_is_predicted_over():
    """40 ms late, the controller sees the present state within 1 mrad and 10 mrad/s, where the late state is 0.1 rad off."""
    seen, truth, _ = _seen_against_truth(0.04, ObserverGains())
    error = np.abs(seen[5:] - truth[5:])
    assert error[:, :3].max() < 1e-3 and error[:, 3:].max() < 1e-2
    bare = Seen()
    sensor = DelayedState(bare, 0.04, ROBOT.nq)
    trajectory = simulate(ROBOT.copy(), SWINGING, sensor, 1.0, dt=0.01, control_interval=0.02,
                          disturbance=lambda t, x: sensor.record(t, x) or np.zeros(3))  # fmt: skip
    late = np.array(bare.x)
    assert np.abs(late[5:, :3] - trajectory.x[::2][5 : len(late), :3]).max() > 0.1


def test_the_offset_estimate_finds_a_constant_joint_torque():
    """A constant external torque on every joint: the offset estimate settles within 10 % of it."""
    tau = np.array([0.5, -1.0, 2.0])
    _, _, observer = _seen_against_truth(0.0, ObserverGains(offset=0.3), tau_ext=tau, duration=2.0)
    np.testing.assert_allclose(observer.offset, tau, rtol=0.1, atol=0.05)


def test_the_persistent_offset_learns_a_constant_joint_torque():
    """persistent: a constant external torque on every joint is still learnt within 10 %."""
    tau = np.array([0.5, -1.0, 2.0])
    _, _, observer = _seen_against_truth(0.0, ObserverGains(offset=0.3, persistent=True), tau_ext=tau, duration=2.0)
    np.testing.assert_allclose(observer.offset, tau, rtol=0.1, atol=0.05)


@pytest.mark.parametrize("persistent, bound", [(False, (1.0, np.inf)), (True, (0.0, 0.3))])
def test_white_torque_noise_stays_out_of_the_persistent_offset(persistent, bound):
    """5.5 N·m of white torque noise a call: the plain offset (L_d = 0.5) follows it (rms over 1 N·m), the persistent one not (under 0.3)."""
    gains = ObserverGains(speed=0.0, offset=0.5, cancel=True, torque_noise=True, persistent=persistent)
    observer = StateObserver(Seen((0.5, -0.3)), ROBOT, gains)
    offsets = []

    def record(t, x):
        offsets.append(observer.offset.copy())
        return np.zeros(3)

    sensor = NoisyTorque(observer, 5.5, np.random.default_rng(2))
    simulate(ROBOT.copy(), SWINGING, sensor, 2.0, dt=0.01, control_interval=0.02, disturbance=record)
    rms = float(np.sqrt(np.mean(np.array(offsets[20:])[:, 1:] ** 2)))
    assert bound[0] < rms < bound[1]


def test_cancel_takes_the_actuated_offset_off_the_command():
    """With cancel, the command is the inner torque minus the actuated part of the offset."""
    observer = StateObserver(Seen((1.0, 1.0)), ROBOT, ObserverGains(offset=0.3, cancel=True))
    observer.offset = np.array([5.0, 0.2, -0.3])
    np.testing.assert_allclose(observer(0.0, HANGING), [0.8, 1.3])


def test_the_observer_keeps_its_own_pinocchio_data():
    """The inner controller keeps state in its robot's data between calls: the observer works on a copy."""
    observer = StateObserver(Seen(), ROBOT)
    assert observer.robot.data is not ROBOT.data


@pytest.mark.parametrize("field, value", [("speed", 1.5), ("angle", -0.1), ("offset", 2.0), ("max_step", 0.0), ("cancel", 1),
                                          ("torque_noise", 1), ("persistent", 1)])
def test_bad_gains_are_refused_by_name(field, value):
    """A gain out of its range raises a ParamsError naming it."""
    with pytest.raises(ParamsError, match=field):
        ObserverGains(**{field: value})


def test_a_negative_delay_is_refused():
    """expect_delay refuses a negative delay, naming it."""
    with pytest.raises(ParamsError, match="delay"):
        StateObserver(Seen(), ROBOT).expect_delay(-0.01)


def test_a_catch_restarts_the_estimate_on_the_grips_robot():
    """on_grip before the first call keeps the reset prior; after calls the next estimate is the measurement, on grip.robot."""
    from types import SimpleNamespace

    from brachio.params import RobotParams

    paper = RobotParams.paper()
    other = Robot(paper.replace_link(1, mass=1.1 * paper.links[1].mass))
    inner = Seen()
    observer = StateObserver(inner, ROBOT, ObserverGains(speed=0.0, actuator=True))
    observer.reset(SWINGING)
    observer.on_grip(SimpleNamespace(robot=ROBOT, hand=0))
    noisy = SWINGING + np.array([0, 0, 0, 0.3, 0.3, 0.3])
    observer(0.0, noisy)
    np.testing.assert_array_equal(inner.x[-1], SWINGING)  # the prior survived the first grip
    observer(0.02, noisy)
    assert np.abs(inner.x[-1][3:] - noisy[3:]).max() > 0.1  # from the model, not the measurement
    observer.on_grip(SimpleNamespace(robot=other, hand=1))
    jumped = SWINGING + np.array([0.5, -0.5, 0.2, 1.0, -1.0, 2.0])
    observer(0.04, jumped)
    np.testing.assert_array_equal(inner.x[-1], jumped)
    assert observer.robot.params == other.params and observer.robot is not other


def test_after_a_catch_a_late_measurement_passes_until_it_is_from_after_the_catch():
    """With a 40 ms delay the measurements of the first 40 ms after a catch pass as they are; then the estimate
    restarts from the measurement and is carried over the delay with the torques sent since the catch."""
    from types import SimpleNamespace

    inner = Seen((0.5, -0.3))
    observer = StateObserver(inner, ROBOT, ObserverGains(speed=0.0), delay=0.04)
    observer.reset(SWINGING)
    for k in range(3):
        observer(0.02 * k, SWINGING)
    observer.on_grip(SimpleNamespace(robot=ROBOT, hand=1))
    late = SWINGING + np.array([0.1, -0.1, 0.1, 2.0, -1.0, 1.5])
    for t in (0.06, 0.08):
        observer(t, late)
        np.testing.assert_array_equal(inner.x[-1], late)
    observer(0.10, late)
    carried = late
    for _ in range(4):
        carried = ROBOT.rk4_step(carried, np.array([0.5, -0.3]), 0.01)
    np.testing.assert_allclose(inner.x[-1], carried, rtol=0.0, atol=1e-12)
    assert np.abs(carried - late).max() > 0.05
