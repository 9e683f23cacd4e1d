"""Specification of brachio.controllers.brachiate: the gait layer's plans, re-targets and retries."""

import numpy as np
import pytest

from brachio import ParamsError, RobotParams
from brachio.controllers.brachiate import Brachiate, BrachiateSettings
from brachio.line import Gripper, Line
from brachio.travel import _Plant, start_state, travel

LINE = Line.regular(1.0, 4)
PARAMS = RobotParams.paper()


def _gait(settings=None, grasp=1, line=LINE):
    plant = _Plant(PARAMS, line, Gripper(), grasp)
    gait = Brachiate(line, settings)
    gait.on_grip(plant.grip())
    return gait, plant


def test_a_swing_is_planned_over_its_whole_time_to_the_next_grasp():
    """The first call solves swing_time / dt knots with the next grasp point, local to the grip, as the target."""
    gait, plant = _gait()
    assert gait.nmpc.robot is plant.robot and gait.target_grasp == 2
    u = gait(0.0, start_state(PARAMS, LINE))
    info = gait.step_info()
    assert info["phase"] == "plan" and info["horizon"] == 50
    assert gait.nmpc.settings.target == (1.0, 0.0)
    assert u.shape == (2,) and np.all(np.abs(u) <= 30.0)


def test_the_horizon_shrinks_to_the_arrival_and_a_spent_swing_is_planned_again():
    """Each later call re-solves one knot fewer; when none is left the swing is planned again and counted."""
    gait, _ = _gait(BrachiateSettings(swing_time=0.1, min_horizon=2))
    x = start_state(PARAMS, LINE)
    horizons = []
    for k in range(6):
        gait(0.02 * k, x)
        horizons.append(gait.step_info()["horizon"])
    assert horizons == [5, 4, 3, 2, 1, 5]
    assert gait.retries == 1


def test_past_the_last_grasp_the_gait_applies_no_torque():
    """Holding the last grasp point there is no target and the torque is zero."""
    gait, _ = _gait(grasp=3)
    assert gait.target_grasp is None
    np.testing.assert_array_equal(gait(0.0, np.zeros(6)), [0.0, 0.0])


def test_a_call_before_on_grip_is_refused():
    """The gait layer needs to know the grip before its first call."""
    with pytest.raises(ParamsError, match="grip"):
        Brachiate(LINE)(0.0, np.zeros(6))


def test_two_catches_in_a_row_in_closed_loop():
    """On Table 1's robot and a 1 m line the gait catches grasps 2 then 3, hand over hand, within every limit."""
    trajectory = travel(PARAMS, LINE, Brachiate(LINE), 2.5)
    catches = [e for e in trajectory.events if e["kind"] == "catch"]
    assert [(e["grasp"], e["hand"]) for e in catches] == [(2, 1), (3, 0)]
    assert all(e["kind"] == "catch" for e in trajectory.events)
    assert all(e["hand_speed"] <= 0.3 + 1e-9 for e in catches)
    assert np.all(np.abs(trajectory.u) <= 30.0) and np.all(np.abs(trajectory.v) <= 20.0)
    assert np.all(np.abs(trajectory.q) <= np.pi)
    assert not np.any(trajectory.stats["fallback"])
