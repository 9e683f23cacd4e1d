"""Torque noise and speed noise told apart in the innovation (brachio.controllers.innovation_noise)."""

import numpy as np
import pytest

from brachio import ParamsError
from brachio.controllers.innovation_noise import InnovationNoise, PersistentShare

RNG_SEED = 3


def _sensitivity(rng):
    """A sensitivity like the robot's (h/2 M⁻¹B, ~0.02 rad/s per N·m), changing with the state."""
    base = np.array([[-0.001, -0.007], [0.020, 0.002], [0.002, 0.020]])
    return base * (1.0 + 0.2 * rng.standard_normal(base.shape))


def _feed(sigma_w, sigma_v, calls=400, estimate=None):
    """Feed ``calls`` innovations r = A w + n; the estimator, and the last 200 (w, ŵ, A)."""
    rng = np.random.default_rng(RNG_SEED)
    estimate = InnovationNoise() if estimate is None else estimate
    kept = []
    for k in range(calls):
        a = _sensitivity(rng)
        w = sigma_w * rng.standard_normal(2)
        r = a @ w + sigma_v * rng.standard_normal(3)
        w_hat = estimate.update(a, r)
        if k >= calls - 200:
            kept.append((w, w_hat, a))
    return estimate, kept


@pytest.mark.parametrize("sigma_w", [2.75, 5.5])
def test_exact_speeds_and_torque_noise_give_the_torque(sigma_w):
    """No speed noise: the variances read are σ_w² (within 20 %) and ~0, and ŵ is the drawn torque to 1e-9."""
    estimate, kept = _feed(sigma_w, 0.0)
    assert estimate.torque_variance == pytest.approx(sigma_w**2, rel=0.2)
    assert estimate.speed_variance < 1e-20
    for w, w_hat, _ in kept:
        np.testing.assert_allclose(w_hat, w, atol=1e-9)


@pytest.mark.parametrize("sigma_v", [0.1, 0.5])
def test_speed_noise_alone_is_left_out(sigma_v):
    """No torque noise: σ_v² is read within 20 %, no torque variance, and ŵ = 0 (the speeds from the angles alone)."""
    estimate, kept = _feed(0.0, sigma_v)
    assert estimate.speed_variance == pytest.approx(sigma_v**2, rel=0.2)
    assert estimate.torque_variance == 0.0
    assert all(np.all(w_hat == 0.0) for _, w_hat, _ in kept)


def test_both_noises_weigh_the_measured_speeds_by_their_variances():
    """Torque noise dominating a small speed noise: A ŵ is closer to A w than either extreme (0 or the least squares)."""
    estimate, kept = _feed(5.5, 0.01)
    assert 0.0 < estimate.torque_variance
    error = np.mean([np.sum((a @ (w_hat - w)) ** 2) for w, w_hat, a in kept])
    ignored = np.mean([np.sum((a @ w) ** 2) for w, _, a in kept])
    assert error < 0.2 * ignored


def test_nothing_is_used_before_min_weight_calls():
    """Without forgetting, the first min_weight − 1 updates return ŵ = 0 from exact torque-noise readings; the next does not."""
    estimate, kept = _feed(5.5, 0.0, calls=9, estimate=InnovationNoise(forgetting=1.0, min_weight=10.0))
    assert len(kept) == 9 and all(np.all(w_hat == 0.0) for _, w_hat, _ in kept)
    a = _sensitivity(np.random.default_rng(0))
    np.testing.assert_allclose(estimate.update(a, a @ np.array([1.0, -2.0])), [1.0, -2.0], atol=1e-9)


@pytest.mark.parametrize("field, value", [("forgetting", 0.0), ("forgetting", 1.5), ("margin", 0.5), ("min_weight", -1.0)])
def test_bad_settings_are_refused_by_name(field, value):
    """A setting out of its range raises a ParamsError naming it."""
    with pytest.raises(ParamsError, match=field):
        InnovationNoise(**{field: value})


def test_a_sensitivity_of_the_wrong_shape_is_refused():
    """A sensitivity with as many torques as speeds leaves no room to read the speed noise: refused by name."""
    with pytest.raises(ParamsError, match="sensitivity"):
        InnovationNoise().update(np.eye(3), np.zeros(3))


def _shares(defects, estimate=None):
    """PersistentShare's weights over a sequence of defects (calls × components)."""
    estimate = PersistentShare() if estimate is None else estimate
    return np.array([estimate.update(d) for d in defects])


def test_a_white_defect_gets_no_weight_a_lasting_one_all():
    """White noise of 5.5 N·m: under 1 % mean weight; the same noise on a lasting 20 N·m: over 0.9 once the mean has its weight."""
    rng = np.random.default_rng(RNG_SEED)
    white = 5.5 * rng.standard_normal((500, 3))
    assert _shares(white).mean() < 0.01
    estimate = PersistentShare()
    _shares(white[:200], estimate)  # the white power is learnt first
    lasting = _shares(20.0 + white[200:260], estimate)
    assert lasting[5:].mean() > 0.9


def test_a_push_on_a_quiet_defect_is_taken_from_its_second_call():
    """A 0.01 N·m white defect, then a Gaussian pulse of 20 N·m over 3.5 calls: weight > 0.9 from its second call over 1 N·m."""
    rng = np.random.default_rng(RNG_SEED)
    calls = np.arange(60)
    pulse = 20.0 * np.exp(-0.5 * ((calls - 45) / 3.5) ** 2)
    shares = _shares((0.01 * rng.standard_normal(60) + pulse)[:, None])[:, 0]
    over = np.flatnonzero(pulse > 1.0)
    assert shares[over[1] : over[-1] + 1].min() > 0.9


@pytest.mark.parametrize("restart", [False, True])
def test_a_catch_restarts_the_mean_and_keeps_the_white_power(restart):
    """After 10 calls of 20 N·m on a quiet defect, a zero one still has the fast mean's weight (10 N·m); after restart none. The white power is kept."""
    estimate = PersistentShare()
    quiet = 0.01 * np.random.default_rng(RNG_SEED).standard_normal((100, 2))
    _shares(np.vstack([quiet, np.full((10, 2), 20.0)]), estimate)
    power = np.array(estimate.white_power)
    if restart:
        estimate.restart()
    np.testing.assert_array_equal(estimate.white_power, power)
    share = estimate.update(np.zeros(2))
    assert np.all(share == 0.0) if restart else np.all(share > 0.9)


@pytest.mark.parametrize("field, value", [("forgetting", 1.0), ("margin", 0.0), ("fast", 1.5), ("fast", True)])
def test_bad_persistence_settings_are_refused_by_name(field, value):
    """A PersistentShare setting out of its range raises a ParamsError naming it."""
    with pytest.raises(ParamsError, match=field):
        PersistentShare(**{field: value})
