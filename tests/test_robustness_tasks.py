"""Tasks and their success tests (brachio.robustness.tasks)."""

import numpy as np
import pytest

from brachio import ParamsError, Robot, Trajectory
from brachio.robustness.tasks import TASKS, ReachTask, get_task, register_task

ROBOT = Robot()


def _trajectory(final_ee, final_speed=0.0, v_max=1.0, duration=5.0):
    t = np.linspace(0.0, duration, 11)
    ee = np.zeros((11, 2))
    ee[-1] = final_ee
    ee_vel = np.zeros((11, 2))
    ee_vel[-1, 0] = final_speed
    v = np.zeros((11, 3))
    v[5, 1] = v_max
    return Trajectory(t=t, q=np.zeros((11, 3)), v=v, u=np.zeros((10, 2)), ee=ee, ee_vel=ee_vel)


def test_reach_is_registered_with_the_paper_starts():
    """``reach`` is registered, runs 5 s from paper-1 and paper-2 with the reach preset."""
    task = get_task("reach")
    assert task.duration == 5.0 and task.preset == "reach" and sorted(task.starts()) == ["paper-1", "paper-2"]


def test_reach_succeeds_within_one_centimetre_and_five_centimetres_per_second():
    """The hand 9 mm from the grip at 0.04 m/s succeeds; 11 mm or 0.06 m/s fails and says why."""
    task = ReachTask()
    assert task.evaluate(_trajectory([0.009, 0.0], 0.04), ROBOT).success
    far = task.evaluate(_trajectory([0.011, 0.0]), ROBOT)
    assert not far.success and "0.0110 m" in far.reason
    fast = task.evaluate(_trajectory([0.0, 0.0], 0.06), ROBOT)
    assert not fast.success and "m/s" in fast.reason


def test_reach_fails_when_a_limit_is_broken_or_the_run_ends_early():
    """A joint speed over 20 rad/s, or a run shorter than 5 s, fails the reach task."""
    task = ReachTask()
    over = task.evaluate(_trajectory([0.0, 0.0], v_max=20.5), ROBOT)
    assert not over.success and "speed limit" in over.reason
    short = task.evaluate(_trajectory([0.0, 0.0], duration=3.0), ROBOT)
    assert not short.success and "early" in short.reason


def test_the_nominal_reach_run_succeeds():
    """The reach preset brings the hand to the grip from paper-2 on the nominal robot."""
    task = get_task("reach")
    controller = task.controller(ROBOT, task.preset)
    trajectory = task.run(ROBOT.copy(), controller, task.starts()["paper-2"], None)
    outcome = task.evaluate(trajectory, ROBOT)
    assert outcome.success, outcome.reason
    assert outcome.figures["final_error"] < 0.01


def test_tasks_register_and_unknown_names_are_refused():
    """A registered task is found by name; an unknown name raises a ParamsError listing the tasks."""
    task = register_task(ReachTask(duration=1.0, name="reach-short-test"))
    try:
        assert get_task("reach-short-test") is task and get_task(task) is task
    finally:
        TASKS.pop("reach-short-test")
    with pytest.raises(ParamsError, match="reach"):
        get_task("line-nonexistent")


def test_every_registered_task_warms_itself_up():
    """A worker's warm-up runs each task's own short loop: the reach NMPC's and the line's gait layer's
    (which needs a grip, so it travels), and reports the time it took."""
    from brachio.robustness.engine import warm_up

    assert warm_up(["reach", "line"]) > 0.0
