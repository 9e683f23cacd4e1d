"""The robust controller of a task (brachio.robustness.robust)."""

import math

import numpy as np
import pytest

from brachio import ParamsError, Robot
from brachio.controllers import NMPC, NMPCSettings
from brachio.controllers.observer import ObserverGains, StateObserver
from brachio.robustness import Delay, get_task
from brachio.robustness.robust import RobustSettings, robust_controller

ROBOT = Robot()


def test_the_robust_controller_is_the_presets_nmpc_behind_the_observer():
    """The NMPC of the preset, with the larger angle margin and the budget asked, behind a StateObserver."""
    robust = RobustSettings(q_margin=0.004, gains=ObserverGains(speed=0.1), time_budget=math.inf)
    controller = robust_controller(ROBOT, "reach", robust)
    assert isinstance(controller, StateObserver) and isinstance(controller.inner, NMPC)
    settings = controller.inner.settings
    assert settings.q_margin == 0.004 and settings.time_budget == math.inf
    assert settings.horizon == NMPCSettings.reach().horizon and controller.gains.speed == 0.1
    assert robust_controller(ROBOT, "reach", RobustSettings(q_margin=0.0)).inner.settings.q_margin == NMPCSettings.reach().q_margin


def test_the_presets_themselves_are_left_alone():
    """Building robust controllers changes no preset (the paper's runs keep their numbers)."""
    robust_controller(ROBOT, "paper")
    assert NMPCSettings.reach().q_margin == 0.002 and NMPCSettings.reach().time_budget is None
    assert NMPCSettings.paper().q_margin == 0.0 and NMPCSettings.paper().time_budget is None


def test_reach_uses_the_robust_controller_and_reach_nmpc_the_bare_one():
    """``reach`` scores the NMPC behind the observer; ``reach-nmpc`` the bare NMPC of the same preset."""
    assert isinstance(get_task("reach").controller(ROBOT, "reach"), StateObserver)
    assert isinstance(get_task("reach-nmpc").controller(ROBOT, "reach"), NMPC)


def test_the_delay_departure_tells_the_observer():
    """A delay departure tells a controller that can predict over it how late its measurements are."""
    controller = robust_controller(ROBOT, "reach")
    Delay(0.03).apply(ROBOT, controller, np.random.default_rng(0), 0.01)
    assert controller.delay == 0.03


@pytest.mark.parametrize("field, value", [("q_margin", -0.1), ("gains", 1.0), ("time_budget", 0.0)])
def test_bad_settings_are_refused_by_name(field, value):
    """A negative margin, gains that are not ObserverGains or a zero budget raise a ParamsError naming the field."""
    with pytest.raises(ParamsError, match=field):
        RobustSettings(**{field: value})


def test_reach_holds_the_arm_off_its_limits_until_the_pushes_are_over():
    """``reach``'s NMPC keeps its angles 0.2 rad inside the limits until 1.4 s before the end, and the
    preset's 2 mrad from 0.2 s later; ``reach-constant`` keeps the preset's margin throughout."""
    from brachio.robustness.margin_schedule import ScheduledMargin
    from brachio.robustness.robust import PUSHES_END, reach_robust

    scheduled = get_task("reach").controller(ROBOT, "reach").inner
    assert isinstance(scheduled, ScheduledMargin)
    assert scheduled.margin_at(0.0) == scheduled.margin_at(3.6) == 0.2
    assert scheduled.margin_at(3.8) == scheduled.margin_at(5.0) == NMPCSettings.reach().q_margin
    assert reach_robust(8.0).schedule.release == pytest.approx(8.0 - PUSHES_END + 0.1)
    assert isinstance(get_task("reach-constant").controller(ROBOT, "reach").inner, NMPC)


def test_a_reach_task_refuses_robust_settings_of_another_kind():
    """``robust`` is a RobustSettings, None (the bare NMPC) or "scheduled" (the default)."""
    from brachio.robustness import ReachTask

    with pytest.raises(ParamsError, match="robust"):
        ReachTask(robust="constant")


def test_reachs_observer_gives_its_nmpc_the_same_state_whatever_the_speed_noise():
    """``reach`` takes its speeds from the exact angles through the model: noise on the measured speeds changes nothing it sees."""
    seen = {}
    for sigma in (0.0, 0.5):
        observer = get_task("reach").controller(ROBOT, "reach")
        states = []
        observer.inner = lambda t, x, states=states: (states.append(np.array(x)), np.array([1.0, -0.5]))[1]
        rng = np.random.default_rng(3)
        x = np.array([-2.0, 0.5, 1.0, 0.0, 0.0, 0.0])
        observer.reset(x)
        for k in range(10):
            measured = x.copy()
            measured[3:] += sigma * rng.standard_normal(3)
            u = observer(0.02 * k, measured)
            for _ in range(8):
                x = ROBOT.rk4_step(x, u, 0.0025)
        seen[sigma] = np.array(states)
    np.testing.assert_allclose(seen[0.5], seen[0.0], rtol=0.0, atol=1e-12)
    assert np.abs(seen[0.0][-1, 3:]).max() > 0.1  # it moved
