"""Specification of controllers.pump: pumping the grip's swing before a sphere, and when it ends."""

import math

import numpy as np
import pytest

from brachio import ParamsError, RobotParams
from brachio.collision import Clearance
from brachio.controllers.pump import Pump, PumpTurns
from brachio.controllers.push_off import PushOff
from brachio.line import Sphere
from brachio.robot import Robot

ROBOT = Robot(RobotParams.paper())
GAINS = (60.0, 10.0)  # the gait's recovery gains, k_p and k_d
SPHERE = Sphere(math.sqrt(0.5), 0.0, 0.449)  # between the grip and a grasp √2 m ahead (line-spheres seed 1)


@pytest.mark.parametrize("field, value", [("body", -1.0), ("ready", float("inf")), ("longest", "5")])
def test_bad_settings_are_refused_by_name(field, value):
    with pytest.raises(ParamsError, match=f"pump.{field}"):
        Pump(**{field: value})


def test_the_law_holds_the_swing_arm_behind_straight_down_and_swings_the_body_against_the_grips_side():
    """And past ``ready`` on the forward swing, the body's side is reversed."""
    pump = Pump(body=1.0, arm_back=0.3)
    ahead = np.array([-1.2, 0.0, 0.0, 0.0, 0.5, -0.5])  # the support arm ahead of the grip
    np.testing.assert_allclose(pump.torques(ROBOT, ahead, 1.0, GAINS), [60.0 * (-0.5 * math.pi - 0.3 + 1.2) - 5.0, -60.0 + 5.0])
    behind = np.array([-1.9, 0.0, 0.0, 0.0, 0.0, 0.0])
    assert pump.torques(ROBOT, behind, 1.0, GAINS)[1] == pytest.approx(60.0)
    assert pump.torques(ROBOT, behind, -1.0, GAINS)[0] == pytest.approx(60.0 * (-0.5 * math.pi + 0.3 + 1.9))  # travel to −x
    past = np.array([-0.5 * math.pi + 0.6, 0.0, 0.0, 1.0, 0.0, 0.0])  # swinging forward past ready = 0.55
    assert pump.torques(ROBOT, past, 1.0, GAINS)[1] == pytest.approx(60.0)  # the body's side reversed: energy out
    past[3] = -1.0  # on the way back: pumping again
    assert pump.torques(ROBOT, past, 1.0, GAINS)[1] == pytest.approx(-60.0)


def test_turns_end_the_pumping_at_a_back_turn_after_a_forward_turn_of_ready_or_after_the_longest():
    """A swing θ1 = −π/2 + A sin(ωt): with A = 0.4 < ready it goes on; with A = 0.6 it ends at the first back turn
    after a forward turn; and at ``longest`` in any case."""
    pump, w = Pump(ready=0.55, longest=30.0), 3.0

    def first_end(amplitude):
        turns = PumpTurns(pump, 1.0)
        for t in np.arange(0.0, 10.0, 0.02):
            x = np.array([-0.5 * math.pi + amplitude * math.sin(w * t), 0, 0, amplitude * w * math.cos(w * t), 0, 0])
            if turns.done(t, x, 3):
                return t
        return None

    assert first_end(0.4) is None
    back_turn = 3 * math.pi / (2 * w)  # the forward turn at π/(2ω), the back turn after it
    assert first_end(0.6) == pytest.approx(back_turn, abs=0.021)
    turns = PumpTurns(Pump(longest=1.0), 1.0)
    hanging = np.array([-0.5 * math.pi, 0, 0, 0, 0, 0])
    assert not turns.done(0.0, hanging, 3) and not turns.done(0.98, hanging, 3) and turns.done(1.0, hanging, 3)


def test_pumped_from_a_small_swing_the_robot_is_ready_before_any_link_comes_within_a_centimetre_of_the_sphere():
    """Table 1 hanging 0.3 rad behind straight down, the pump (with the push off the sphere) clipped to 30 N·m,
    RK4 at 2.5 ms: the grip's swing grows to ``ready`` and the turns end the pumping, every link 1 cm clear until then."""
    pump, push = Pump(), PushOff()
    clearance = Clearance(ROBOT, [SPHERE])
    x = np.array([-0.5 * math.pi - 0.3, 0.0, 0.0, 0.0, 0.0, 0.0])
    turns, lowest, forward = PumpTurns(pump, 1.0), np.inf, []
    for k in range(int(pump.longest / 0.0025)):
        t = k * 0.0025
        if k % 8 == 0 and turns.done(t, x, 3):  # the gait's 20 ms calls
            break
        u = np.clip(pump.torques(ROBOT, x, 1.0, GAINS, turns.middle) + push.torques(ROBOT, clearance, x), -30.0, 30.0)
        x = ROBOT.rk4_step(x, u, 0.0025)
        lowest = min(lowest, clearance.distances(x[:3]).min())
        forward.append(x[0] + 0.5 * math.pi)
    assert t < pump.longest - 0.1  # ended by the turns, not by the time
    assert turns.front >= pump.ready and max(forward) > 0.3 + 0.2  # the swing grew
    assert lowest > 0.01


def test_the_swings_middle_is_halfway_between_its_last_two_turns_and_switches_the_body():
    """A swing between 0.1 and 0.5 rad ahead of straight down: the middle is 0.3 rad ahead once both turns are
    seen (−π/2 before), and the body's reference changes side there, not at straight down."""
    pump, w = Pump(), 3.0
    turns = PumpTurns(pump, 1.0)
    assert turns.middle == -0.5 * math.pi
    for t in np.arange(0.0, 3.0, 0.01):
        angle = -0.5 * math.pi + 0.3 + 0.2 * math.sin(w * t)
        turns.done(t, np.array([angle, 0, 0, 0.2 * w * math.cos(w * t), 0, 0]), 3)
    assert turns.middle == pytest.approx(-0.5 * math.pi + 0.3, abs=2e-3)
    below, above = (np.array([turns.middle + e, 0.0, 0.0, 0.0, 0.0, 0.0]) for e in (-0.05, 0.05))
    assert pump.torques(ROBOT, below, 1.0, GAINS, turns.middle)[1] > 0 > pump.torques(ROBOT, above, 1.0, GAINS, turns.middle)[1]
    assert pump.torques(ROBOT, below, 1.0, GAINS)[1] < 0  # at −π/2 both would be ahead: no switch
