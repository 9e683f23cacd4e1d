"""Specification of controllers.sparse_solver: the active set first, the interior point when it gives up, exact plans."""

from dataclasses import replace

import numpy as np
import pytest

from brachio import ParamsError, Robot
from brachio.controllers import NMPC, NMPCSettings, build_problem
from brachio.controllers.solvers import ChainSolver
from brachio.controllers.sparse_solver import SparseSolver, StageQPTimes, stage_prior
from brachio.line import Sphere
from brachio.scenarios import SCENARIOS

ROBOT = Robot()


def _stages(settings: NMPCSettings, x0: np.ndarray, seed: int, spread: float = 5.0):
    """The condensed and the stage form of the QP at the rollout of torques uniform in ±spread [N·m]."""
    problem = build_problem(ROBOT, settings)
    us = np.random.default_rng(seed).uniform(-spread, spread, (settings.horizon, 2))
    qp = problem.linearize(problem.rollout(x0, us, derivatives=True))
    return qp, problem.linearize_stages(problem.rollout(x0, us, derivatives=True))


def test_a_qp_with_more_active_constraints_than_the_active_set_may_take_goes_to_the_interior_point():
    """With active_max = 0 the interior point solves a QP with active constraints, to the exact solution within 1e-8."""
    rng = np.random.default_rng(2)
    x0 = np.concatenate([rng.uniform(-2.5, 2.5, 3), rng.normal(0.0, 4.0, 3)])
    qp, stages = _stages(NMPCSettings(horizon=50), x0, 2, spread=29.0)
    exact = ChainSolver(active_set_max=400).solve(qp)
    assert exact.extras["active"] >= 1
    result = SparseSolver(active_max=0).solve(stages)
    assert result.extras["method"] == "interior_point" and result.extras["gave_up"].startswith("gave_up")
    np.testing.assert_allclose(result.z, exact.z, rtol=0, atol=1e-8)
    assert SparseSolver().solve(stages).extras["method"] == "riccati_active_set"


def test_clearance_rows_give_the_condensed_qps_exact_solution():
    """A clearance QP of the reach preset with many active rows: the interior point, polished, gives the exact solution to 1e-8."""
    settings = replace(NMPCSettings.reach(), obstacles=(Sphere(-0.7, 0.0, 0.25),))
    qp, stages = _stages(settings, SCENARIOS["paper-2"].initial_state, 4)
    exact = ChainSolver(active_set_max=400).solve(qp)
    assert exact.extras["active"] > 10  # more than the active set is given room for: the interior point runs
    result = SparseSolver(soft=True, active_max=10).solve(stages)
    assert result.extras["gave_up"].startswith("gave_up")
    np.testing.assert_allclose(result.z, exact.z, rtol=0, atol=1e-8)
    np.testing.assert_allclose(result.w, exact.w, rtol=0, atol=1e-8)


def test_the_prior_of_a_stage_qp_is_linear_in_its_size():
    assert stage_prior(800, 2400) == pytest.approx(2 * stage_prior(400, 1200))
    assert stage_prior(400, 1200) < 1e-3


def test_a_size_refused_is_tried_again_after_its_kept_time_halves():
    """One slow solve (30 ms) does not refuse its size for good: each refusal halves the kept time until it fits."""
    times = StageQPTimes()
    assert times.fastest(800, 2400) == stage_prior(800, 2400)
    times.record(800, 2400, 0.030)
    answers = [times.fits(800, 2400, 0.012, 0.020) for _ in range(3)]
    assert answers == [False, False, True] and times.fastest(800, 2400) == pytest.approx(0.0075)
    times.record(800, 2400, 0.003)
    assert times.fits(800, 2400, 0.012, 0.020) and times.fastest(800, 2400) == 0.003


def test_a_closed_loop_at_n200_plans_every_call_without_fallback():
    """paper-1, RTI, N = 200 (a 4 s horizon), soft limits on the sparse path: a few calls, every one a plan."""
    settings = replace(NMPCSettings.paper(), horizon=200, mode="rti", qp_structure="sparse", time_budget=float("inf"))
    controller = NMPC(ROBOT, settings)
    x = SCENARIOS["paper-1"].initial_state
    methods = []
    for k in range(4):
        u = controller(0.02 * k, x)
        info = controller.step_info()
        assert not info["fallback"] and info["status"] == "rti", info
        assert np.all(np.abs(u) <= ROBOT.tau_max + 1e-12)
        methods.append(controller.plan.qp_status)
        x = ROBOT.rk4_step(x, u, 0.02)
    assert set(methods) <= {"solved", "solved_inaccurate"}


def test_soft_limits_false_gives_a_hard_interior_point():
    controller = NMPC(ROBOT, replace(NMPCSettings.paper(), horizon=50, qp_structure="sparse", soft_limits=False))
    assert not controller.stage_solver.interior_point.soft
    controller.settings = replace(controller.settings, soft_limits=True)
    assert controller.stage_solver.interior_point.soft


def test_bad_settings_are_refused_by_name():
    with pytest.raises(ParamsError, match="active_max"):
        SparseSolver(active_max=-1)
    with pytest.raises(ParamsError, match="eps_abs"):
        SparseSolver().eps_abs = 0.0
