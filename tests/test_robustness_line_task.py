"""The line task: consecutive catches along a line while the plant departs (brachio.robustness.line_task)."""

import dataclasses

import numpy as np
import pytest

from brachio import ParamsError, Robot, RobotParams
from brachio.controllers.brachiate import Brachiate
from brachio.robustness import Case, LineTask, LinkScale, Nominal, get_task, run_case
from brachio.robustness.line_task import LINE_PRESET, NominalGrip
from brachio.travel import Grip, travel

ROBOT = Robot()


def test_line_is_registered_for_ten_catches_on_line_regular():
    """``line``: one start (line-regular's), 17 s of travel (1.5 s a swing and 2 s); ``line-gait`` the gait layer alone."""
    task = get_task("line")
    assert isinstance(task, LineTask) and list(task.starts()) == ["line-regular"]
    assert task.catches == 10 and task.duration == 17.0
    controller = get_task("line-gait").controller(ROBOT, task.preset)
    assert isinstance(controller, NominalGrip) and isinstance(controller.inner, Brachiate)


class _Recorder:
    def __init__(self):
        self.robots = []

    def on_grip(self, grip):
        self.robots.append(grip.robot)

    def __call__(self, t, x):
        return np.zeros(2)


def test_the_controller_keeps_the_nominal_model_when_the_plant_departs():
    """Each grip reaches the gait layer with the nominal robot of the holding hand, not the plant's."""
    recorder = _Recorder()
    controller = NominalGrip(recorder, ROBOT)
    heavy = LinkScale(1, "mass", 1.25).plant(ROBOT)
    task = get_task("line")
    grip = Grip(heavy, 1, 3, np.zeros(2), task.line)
    controller.on_grip(grip)
    controller.on_grip(dataclasses.replace(grip, hand=0))
    assert recorder.robots[0] is controller.roots[1] and recorder.robots[1] is ROBOT
    assert recorder.robots[0].params == ROBOT.params != heavy.params


def test_a_run_succeeds_with_its_catches_and_fails_without_them():
    """Two catches in a row pass a two-catch task; a plant that falls short of them fails it, saying why."""
    short = LineTask(catches=2, name="line-2")
    row = run_case(Case(short, "line-regular", Nominal()), budget=None)
    assert row["success"], row["reason"]
    figures = __import__("json").loads(row["figures"])
    assert figures["consecutive_catches"] >= 2 and figures["misses"] == 0
    idle = travel(RobotParams.paper(), short.line, lambda t, x: np.zeros(2), 1.0)  # hangs: no catch
    outcome = short.evaluate(idle, ROBOT)
    assert not outcome.success and "0 catches in a row" in outcome.reason


def test_line_puts_the_observer_inside_the_nominal_grip():
    """``line``: the gait layer behind reach's observer, which NominalGrip tells of each grip with the nominal robot."""
    from brachio.controllers.observer import StateObserver

    controller = get_task("line").controller(ROBOT, LINE_PRESET)
    assert isinstance(controller, NominalGrip) and isinstance(controller.inner, StateObserver)
    assert isinstance(controller.inner.inner, Brachiate) and controller.inner.gains.speed == 0.0
    heavy = LinkScale(1, "mass", 1.25).plant(ROBOT)
    controller.on_grip(Grip(heavy, 1, 3, np.zeros(2), get_task("line").line))
    assert controller.inner.robot.params == ROBOT.params != heavy.params


@pytest.mark.parametrize(
    "field, kwargs",
    [("catches", dict(catches=0)), ("catches", dict(catches=30)), ("catches", dict(catches=True)), ("observer", dict(observer=0.5))],
)
def test_bad_settings_are_refused_by_name(field, kwargs):
    """Zero catches, more than the line holds or a non-integer raise a ParamsError naming the field."""
    with pytest.raises(ParamsError, match=field):
        LineTask(**kwargs)


def test_the_line_task_has_one_controller():
    """Asking the line task for an NMPC preset raises, naming the preset."""
    with pytest.raises(ParamsError, match="preset"):
        get_task("line").controller(ROBOT, "reach")
    assert get_task("line").preset == LINE_PRESET
