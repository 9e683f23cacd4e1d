"""Specification of brachio.controllers.budget: a control call keeps to its time budget."""

import math
import time
from dataclasses import replace

import numpy as np
import pytest

from brachio import ParamsError, Robot
from brachio.controllers import NMPC, NMPCSettings
from brachio.controllers.budget import Deadline, QPTimes
from brachio.scenarios import SCENARIOS

ROBOT = Robot()
X1 = SCENARIOS["paper-1"].initial_state
X3 = np.array([-2.0, 1.0, 0.5, 2.0, 3.0, -3.0])  # the paper's SQP takes three QPs from here


def test_qp_times_learn_the_fastest_solve_of_each_size():
    """An unseen size costs its prior (n²(n + m) scaled); a seen one fits only when its fastest solve is shorter than the time left."""
    times = QPTimes()
    assert times.fits(10, 30, 1e-5) and not times.fits(400, 1200, 0.02)
    times.record(10, 30, 2e-3)
    times.record(10, 30, 1e-3)
    times.record(10, 30, 5e-3)
    assert times.fastest(10, 30) == 1e-3 and times.fastest(20, 60) == QPTimes.prior(20, 60)
    assert times.fits(10, 30, 1.5e-3) and not times.fits(10, 30, 0.5e-3)


def test_a_deadline_counts_down_and_an_infinite_one_never_expires():
    """Deadline.remaining decreases to below zero; an infinite budget stays infinite."""
    deadline = Deadline(1e-3, "wall")
    assert 0 < deadline.remaining() <= 1e-3
    time.sleep(2e-3)
    assert deadline.expired() and deadline.remaining() < 0
    assert Deadline(math.inf).remaining() == math.inf and not Deadline(math.inf).expired()


def test_a_cpu_deadline_counts_this_threads_work_not_waiting():
    """On the CPU clock, sleeping spends (almost) nothing of the budget and computing spends it."""
    deadline = Deadline(5e-3, "cpu")
    time.sleep(10e-3)
    assert not deadline.expired()
    end = time.perf_counter() + 20e-3
    while time.perf_counter() < end:
        sum(range(1000))
    assert deadline.expired()


def test_the_default_budget_is_the_control_interval():
    """time_budget None means the control interval; an explicit one, or inf, is kept."""
    assert NMPCSettings.paper().budget == 0.02
    assert NMPCSettings(time_budget=0.005).budget == 0.005
    assert NMPCSettings(time_budget=math.inf).budget == math.inf


@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, "fast", True])
def test_a_bad_time_budget_is_refused_naming_it(value):
    """A budget that is not a positive number of seconds is a ParamsError naming time_budget."""
    with pytest.raises(ParamsError) as caught:
        NMPCSettings(time_budget=value)
    assert caught.value.field == "time_budget"


def test_an_sqp_out_of_time_returns_the_plan_it_has():
    """With QPs of 20 ms and a 30 ms budget, a call that needs three QPs stops after two with status time_budget."""
    nmpc = NMPC(ROBOT, replace(NMPCSettings.paper(), time_budget=0.03, budget_clock="wall"))
    nmpc.warm_up()
    real = nmpc.solver.solve

    def slow(qp, *args, **kwargs):
        time.sleep(0.02)
        return real(qp, *args, **kwargs)

    nmpc.solver.solve = slow
    unhindered = NMPC(ROBOT)
    unhindered(0.0, X3)
    assert unhindered.step_info()["sqp_iterations"] == 3
    u = nmpc(0.0, X3)
    info = nmpc.step_info()
    assert info["status"] == "time_budget" and not info["fallback"]
    assert info["sqp_iterations"] == 2 and np.all(np.abs(u) <= 30.0)
    assert info["solve_time"] < 2 * 0.03


def test_a_qp_held_up_by_other_processes_does_not_refuse_its_size():
    """A QP stretched past the whole 20 ms budget in wall time while its thread waited (a sleep: wall
    time, no CPU, as when another process has the core) is timed on the budget's CPU clock: the
    calls after it still solve their QPs, rather than refusing that size for the rest of the run
    (the held-up solve is the first timed one of its size: the run's first call is untimed)."""
    nmpc = NMPC(ROBOT, NMPCSettings.paper())
    nmpc(0.0, X1)
    real = nmpc.solver.solve
    held = [True]

    def preempted(qp, *args, **kwargs):
        if held[0]:
            held[0] = False
            time.sleep(0.03)
        return real(qp, *args, **kwargs)

    nmpc.solver.solve = preempted
    nmpc(0.0, X3)
    assert not held[0]
    for k in range(1, 4):
        nmpc(0.02 * k, X3)
        info = nmpc.step_info()
        assert not info["fallback"] and info["status"] == "converged", info


def test_a_budget_too_short_for_any_qp_is_met_by_the_fallback():
    """When not even the fastest QP seen fits, no QP starts: the call falls back at once, saying why."""
    nmpc = NMPC(ROBOT, replace(NMPCSettings.paper(), time_budget=1e-7))
    nmpc.warm_up()  # the first call, untimed, learns what a QP takes
    nmpc(0.0, X1)
    info = nmpc.step_info()
    assert info["fallback"] and "time budget" in info["error"]


def test_the_first_call_without_warm_up_is_not_held_to_the_budget():
    """The first call (which loads the compiled kernels, far longer than 0.1 ms) solves normally with a 0.1 ms budget."""
    nmpc = NMPC(ROBOT, replace(NMPCSettings.paper(), time_budget=1e-4))
    nmpc(0.0, X1)
    assert nmpc.step_info()["status"] == "converged"


def test_no_qp_starts_whose_size_could_never_fit_the_budget():
    """N = 200 condensed (a QP of 400 variables, 0.1 s an iteration) with a 20 ms budget falls back from the first call, at once."""
    nmpc = NMPC(ROBOT, replace(NMPCSettings.paper(), horizon=200, qp_structure="condensed"))
    start = time.perf_counter()
    nmpc(0.0, X1)
    info = nmpc.step_info()
    assert info["fallback"] and "time budget" in info["error"]
    assert time.perf_counter() - start < 5.0  # the rollout and its kernels, not a QP of seconds


def test_the_first_solve_of_a_size_is_charged_at_most_the_budgets_clock():
    """A first solve of 30 ms wall time inside a CPU deadline that has counted far less is recorded as at most
    the deadline's spent CPU time; later solves lower the record only when faster; without a deadline, as given."""
    deadline = Deadline(20e-3, "cpu")
    time.sleep(30e-3)
    times = QPTimes()
    times.record(10, 30, 30e-3, deadline)
    assert times.fastest(10, 30) <= deadline.spent() < 5e-3
    assert times.fits(10, 30, Deadline(20e-3, "cpu"), 20e-3)
    first = times.fastest(10, 30)
    times.record(10, 30, 25e-3, deadline)
    assert times.fastest(10, 30) == first
    times.record(10, 30, first / 2, deadline)
    assert times.fastest(10, 30) == first / 2
    times.record(4, 8, 30e-3)
    assert times.fastest(4, 8) == 30e-3 and math.isinf(Deadline(math.inf).spent())


def test_a_deadline_allows_what_fits_in_its_own_clocks_time_left():
    """allows(s) is s < remaining(): on the CPU clock, after a sleep past the wall clock's end, by the CPU clock."""
    deadline = Deadline(20e-3, "cpu")
    time.sleep(30e-3)  # the wall clock's bound is spent, the CPU budget is not
    assert deadline.allows(5e-3) and not deadline.allows(25e-3)
    times = QPTimes()
    times.record(10, 30, 5e-3)
    assert times.fits(10, 30, deadline) and not times.fits(10, 30, Deadline(1e-3, "cpu"))
    assert Deadline(math.inf).allows(1e9) and not Deadline(-1.0, "wall").allows(0.0)
