"""A joint angle margin that changes with time (brachio.robustness.margin_schedule)."""

import math

import numpy as np
import pytest

from brachio import ParamsError, Robot
from brachio.controllers import NMPC, NMPCSettings
from brachio.controllers.constraints import JointPositionLimit
from brachio.robustness.margin_schedule import MarginSchedule, ScheduledMargin

ROBOT = Robot()
SCHEDULE = MarginSchedule(hold=0.1, end=0.004, release=1.0, fold=1.5)


def _bound(controller: ScheduledMargin) -> JointPositionLimit:
    terms = [term for term in controller.inner.problem.constraints if isinstance(term, JointPositionLimit)]
    assert len(terms) == 1  # replaced, never added
    return terms[0]


def test_the_margin_holds_then_narrows_linearly_then_stays():
    """m(t) is ``hold`` up to the release, a straight line to ``end`` at the fold, ``end`` after."""
    assert SCHEDULE.margin(0.0) == SCHEDULE.margin(1.0) == 0.1
    assert SCHEDULE.margin(1.25) == pytest.approx(0.052)
    assert SCHEDULE.margin(1.5) == SCHEDULE.margin(9.0) == 0.004
    assert MarginSchedule(0.1, 0.004, 2.0, 2.0).margin(2.0 + 1e-9) == 0.004  # a step when fold = release


def test_each_call_meets_the_bounds_of_its_time_and_never_below_the_floor():
    """Before a call the NMPC's joint angle bounds are tightened by max(floor, m(t)), in every joint."""
    nmpc = NMPC(ROBOT, NMPCSettings.reach())
    controller = ScheduledMargin(nmpc, SCHEDULE, floor=0.01)
    x = ROBOT.neutral_state()
    for t, margin in ((0.0, 0.1), (1.25, 0.052), (2.0, 0.01)):
        controller(t, x)
        bound = _bound(controller)
        np.testing.assert_allclose(bound.lower, ROBOT.q_lower + margin)
        np.testing.assert_allclose(bound.upper, ROBOT.q_upper - margin)
        assert controller.margin == pytest.approx(margin)


def test_the_plan_keeps_the_held_margin():
    """The NMPC's plan at a call before the release keeps every angle ``hold`` inside its limits."""
    nmpc = NMPC(ROBOT, NMPCSettings.reach())
    controller = ScheduledMargin(nmpc, SCHEDULE)
    x = np.concatenate([[0.3, -math.pi + 0.2, 0.1], np.zeros(3)])
    controller(0.0, x)
    assert np.all(nmpc.plan.xs[1:, 1] >= -math.pi + 0.1 - 1e-6)


@pytest.mark.parametrize(
    "field, kwargs",
    [("hold", dict(hold=-0.1)), ("end", dict(end=math.nan)), ("release", dict(release=True)), ("fold", dict(fold=0.5))],
)
def test_a_bad_schedule_is_refused_by_name(field, kwargs):
    """Negative or non-finite margins and times, and a fold before the release, raise a ParamsError naming the field."""
    values = dict(hold=0.1, end=0.002, release=1.0, fold=1.5) | kwargs
    with pytest.raises(ParamsError, match=field):
        MarginSchedule(**values)


def test_a_controller_without_angle_bounds_or_a_bad_schedule_is_refused():
    """The wrapper needs an NMPC with joint angle bounds, and a MarginSchedule."""
    nmpc = NMPC(ROBOT, NMPCSettings.reach())
    with pytest.raises(ParamsError, match="schedule"):
        ScheduledMargin(nmpc, 0.1)
    nmpc.problem.constraints = [term for term in nmpc.problem.constraints if not isinstance(term, JointPositionLimit)]
    with pytest.raises(ParamsError, match="inner"):
        ScheduledMargin(nmpc, SCHEDULE)


def test_a_schedule_may_hold_some_joints_only():
    """With ``joints`` only those joints' bounds follow m(t); the others keep the floor."""
    nmpc = NMPC(ROBOT, NMPCSettings.reach())
    controller = ScheduledMargin(nmpc, MarginSchedule(0.2, 0.0, 1.0, 1.2, joints=(1,)), floor=0.002)
    controller(0.0, ROBOT.neutral_state())
    np.testing.assert_allclose(_bound(controller).lower, ROBOT.q_lower + np.array([0.002, 0.2, 0.002]))
    with pytest.raises(ParamsError, match="joints"):
        MarginSchedule(0.2, 0.0, 1.0, 1.2, joints=(1.5,))
    with pytest.raises(ParamsError, match="joints"):
        ScheduledMargin(nmpc, MarginSchedule(0.2, 0.0, 1.0, 1.2, joints=(3,)))
