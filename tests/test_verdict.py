"""Specification of brachio.verdict: a run succeeds only if it ran to the end, controlled, within its limits."""

import numpy as np
import pytest

from brachio import Robot, RobotParams, simulate
from brachio.controllers import ZeroTorque
from brachio.params import Limits
from brachio.verdict import LIMIT_TOLERANCE, MAX_FALLBACK_FRACTION, failures, limit_violations

HANGING = np.array([-np.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0])
X1 = np.array([-np.pi, 0.0, np.pi / 2, 0.0, 0.0, 0.0])


@pytest.fixture(scope="module")
def robot():
    return Robot()


class FailsFrom:
    """Returns zero torque, then NaN from call ``first`` on."""

    def __init__(self, first):
        self.first, self.n = first, 0

    def __call__(self, t, x):
        self.n += 1
        return np.array([np.nan, np.nan]) if self.n >= self.first else np.zeros(2)


def test_a_run_at_rest_within_its_limits_is_a_success(robot):
    """A run to the end with no fallback and no limit broken is a success, with no reason listed."""
    trajectory = simulate(robot, HANGING, ZeroTorque(), 0.2)
    assert trajectory.success and failures(trajectory) == []
    assert limit_violations(trajectory) == {"q": 0.0, "v": 0.0, "u": 0.0}


def test_a_controller_that_always_fails_is_not_a_success(robot):
    """A controller whose every call returns NaN (all fallbacks) fails the run, though the plant ran to the end."""
    trajectory = simulate(robot, HANGING, FailsFrom(1), 0.2)
    assert trajectory.status == "ok"
    assert not trajectory.success
    assert any("10 of 10 control calls fell back" in reason for reason in trajectory.failures)


def test_a_few_fallbacks_are_tolerated_up_to_the_stated_fraction(robot):
    """Fallbacks up to MAX_FALLBACK_FRACTION of the calls keep the run a success; one more fails it."""
    calls = 50  # 1 s of 20 ms calls
    allowed = int(MAX_FALLBACK_FRACTION * calls)
    kept = simulate(robot, HANGING, FailsFrom(calls - allowed + 1), 1.0)
    assert len(kept.failed_steps) == allowed and kept.success
    failed = simulate(robot, HANGING, FailsFrom(calls - allowed), 1.0)
    assert len(failed.failed_steps) == allowed + 1 and not failed.success


def test_a_diverged_plant_is_not_a_success(robot):
    """A plant driven to a non-finite state fails the run with its status as the reason."""
    trajectory = simulate(robot, X1, lambda t, x: np.array([1e300, 1e300]), 0.5, saturate=False)
    assert not trajectory.success and trajectory.failures[0].startswith("diverged")


def test_a_broken_speed_limit_is_not_a_success():
    """A free swing faster than v_max breaks the limit: the run fails, naming θ̇ and the excess."""
    slow = Robot(RobotParams(limits=Limits(v_max=0.5)))
    trajectory = simulate(slow, X1, ZeroTorque(), 0.5)
    excess = limit_violations(trajectory)["v"]
    assert excess > LIMIT_TOLERANCE
    assert np.isclose(excess, np.max(np.abs(trajectory.v)) - 0.5)
    assert not trajectory.success and any("θ̇" in reason for reason in trajectory.failures)


def test_an_unsaturated_torque_over_the_limit_is_not_a_success(robot):
    """Without the actuator's clip, a torque beyond τ_max breaks the torque limit."""
    trajectory = simulate(robot, HANGING, lambda t, x: np.array([31.0, 0.0]), 0.05, saturate=False)
    assert limit_violations(trajectory)["u"] == pytest.approx(1.0)
    assert not trajectory.success


def test_a_trajectory_without_recorded_limits_is_judged_on_status_and_fallbacks(robot):
    """A trajectory whose meta has no limits (an older file) is not checked for limits."""
    trajectory = simulate(Robot(RobotParams(limits=Limits(v_max=0.5))), X1, ZeroTorque(), 0.5)
    del trajectory.meta["limits"]
    assert limit_violations(trajectory) == {} and trajectory.success
