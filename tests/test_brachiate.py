"""Specification of brachio.controllers.brachiate: the gait layer's targets, phases and retries."""

import numpy as np
import pytest

from brachio import ParamsError, RobotParams
from brachio.controllers.brachiate import Brachiate, BrachiateSettings
from brachio.line import Gripper, Line
from brachio.travel import _Plant, start_state

LINE = Line.regular(1.0, 3)
PARAMS = RobotParams.paper()


def _gait(settings=None, grasp=1):
    plant = _Plant(PARAMS, LINE, Gripper(), grasp)
    gait = Brachiate(LINE, settings)
    gait.on_grip(plant.grip())
    return gait, plant


def test_a_swing_starts_towards_the_via_point_below_the_grip():
    """After on_grip the NMPC aims at the via point, via_depth × (l1 + l2) below the grip, on the new root's model."""
    gait, plant = _gait()
    assert gait.nmpc.robot is plant.robot
    assert gait.nmpc.settings.target == (0.0, -0.9 * 2.0)
    assert gait.phase == "down" and gait.target_grasp == 2


def test_the_target_becomes_the_grasp_point_once_the_hand_is_ahead():
    """With the hand ahead of reach_ahead × spacing, the phase is reach and the target the next grasp, local to the grip."""
    gait, plant = _gait(BrachiateSettings(switch_ahead=-0.9, reach_ahead=-0.9))
    x = start_state(PARAMS, LINE)
    x[1] -= 0.5  # the hand ahead of x = −0.9 m
    assert plant.robot.end_effector(x[:3])[0] > -0.9
    u = gait(0.0, x)
    assert gait.phase == "reach"
    assert gait.nmpc.settings.target == (1.0, 0.0)
    assert u.shape == (2,) and np.all(np.abs(u) <= 30.0)


def test_a_swing_that_does_not_catch_in_time_starts_again():
    """Past the timeout the swing is started again from the via point, and counted."""
    gait, _ = _gait(BrachiateSettings(timeout=0.5))
    x = start_state(PARAMS, LINE)
    gait(0.0, x)
    gait(0.6, x)
    assert gait.retries == 1 and gait.phase == "down"
    assert gait.step_info()["retries"] == 1


def test_past_the_last_grasp_the_gait_holds():
    """Holding the last grasp point there is no target grasp and the phase is hold."""
    gait, _ = _gait(grasp=2)
    assert gait.target_grasp is None and gait.phase == "hold"


def test_a_call_before_on_grip_is_refused():
    """The gait layer needs to know the grip before its first call."""
    with pytest.raises(ParamsError, match="grip"):
        Brachiate(LINE)(0.0, np.zeros(6))
