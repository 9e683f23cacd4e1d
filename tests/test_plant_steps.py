"""Specification of brachio.plant_steps: every RK4 substep of a travel run, replayed from its record."""

from dataclasses import replace

import numpy as np
import pytest

from brachio import Robot, RobotParams
from brachio.controllers import ZeroTorque
from brachio.line import Gripper, Line
from brachio.plant_steps import ReplayError, plant_steps
from brachio.travel import travel

LINE = Line.regular(1.0, 4)
WIDE = Gripper(capture_radius=1.1, capture_speed=10.0)  # the free swing catches grasp 2 (tests/test_travel.py)


@pytest.fixture(scope="module")
def run():
    return travel(RobotParams.paper(), LINE, ZeroTorque(), 1.5, gripper=WIDE)


def test_every_substep_is_recorded_and_the_samples_are_the_run_s(run):
    """M = K·substeps + 1 states; every substeps-th is the recorded sample, bit for bit, across the catch."""
    steps = plant_steps(run, RobotParams.paper(), LINE)
    substeps = run.meta["substeps"]
    assert steps.q.shape == (run.u.shape[0] * substeps + 1, 3)
    np.testing.assert_array_equal(steps.q[::substeps], run.q)
    np.testing.assert_array_equal(steps.v[::substeps], run.v)
    np.testing.assert_array_equal(steps.hand[::substeps], run.hand)
    np.testing.assert_array_equal(steps.grip[::substeps], run.grip)
    np.testing.assert_allclose(steps.t[::substeps], run.t, atol=1e-12)
    assert run.events[0]["kind"] == "catch" and set(steps.hand) == {0, 1}


def test_the_states_between_samples_are_rk4_substeps_of_the_held_torque(run):
    """Before the catch, step i is i RK4 steps of dt/substeps from the start under the recorded torque."""
    params = RobotParams.paper()
    steps = plant_steps(run, params, LINE)
    robot, h = Robot(params), run.meta["dt"] / run.meta["substeps"]
    catch = int(np.argmax(steps.hand != 0))
    x = np.concatenate([run.q[0], run.v[0]])
    for i in range(1, catch):
        x = robot.rk4_step(x, run.u[(i - 1) // run.meta["substeps"]], h)
        np.testing.assert_allclose(np.concatenate([steps.q[i], steps.v[i]]), x, atol=1e-12)
    assert catch > 100  # the check above covered many steps between samples


def test_a_record_the_plant_does_not_reproduce_is_refused(run):
    """An edited sample, or another line, is a ReplayError naming the sample."""
    q = run.q.copy()
    q[40, 1] += 1e-3
    with pytest.raises(ReplayError, match="sample 40"):
        plant_steps(replace(run, q=q), RobotParams.paper(), LINE)
    with pytest.raises(ReplayError, match="grasp"):
        plant_steps(run, RobotParams.paper(), Line.regular(0.9, 4))
    with pytest.raises(ReplayError, match="travel run"):
        plant_steps(replace(run, grip=None), RobotParams.paper(), LINE)
