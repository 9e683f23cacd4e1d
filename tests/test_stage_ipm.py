"""Specification of controllers.stage_ipm: the interior point on Riccati factors solves the condensed QP, soft or hard."""

from dataclasses import replace

import numpy as np
import pytest

from brachio import ParamsError, Robot
from brachio.controllers import NMPC, NMPCSettings, build_problem
from brachio.controllers.riccati import StageQPResult
from brachio.controllers.soft import ElasticSolver
from brachio.controllers.solvers import ChainSolver
from brachio.controllers.stage_ipm import StageIPMSolver
from brachio.line import Sphere
from brachio.scenarios import SCENARIOS

ROBOT = Robot()
PAPER_2 = SCENARIOS["paper-2"].initial_state
SPHERE = Sphere(-0.7, 0.0, 0.25)  # on the line, between the two hands of paper-2


def _qps(horizon: int, seed: int, settings: NMPCSettings | None = None):
    """The condensed and the stage form of one QP, linearised at a random rollout."""
    problem = build_problem(ROBOT, settings or NMPCSettings(horizon=horizon))
    rng = np.random.default_rng(seed)
    x0 = np.concatenate([rng.uniform(-2.5, 2.5, 3), rng.normal(0.0, 4.0, 3)])
    us = rng.uniform(-29.0, 29.0, (horizon, 2))
    qp = problem.linearize(problem.rollout(x0, us, derivatives=True))
    return qp, problem.linearize_stages(problem.rollout(x0, us, derivatives=True))


def _exact(qp):
    """The condensed QP's exact solution: the dense dual active set with room for every constraint."""
    result = ChainSolver(active_set_max=400).solve(qp)
    assert result.extras["method"] in ("active_set", "unconstrained")
    return result


def _assert_same(result, exact, atol=1e-8):
    assert result.found and result.extras["method"] == "interior_point"
    np.testing.assert_allclose(result.z, exact.z, rtol=0, atol=atol, err_msg="Wrong z.")
    np.testing.assert_allclose(result.w, exact.w, rtol=0, atol=atol, err_msg="Wrong w.")
    np.testing.assert_allclose(result.w_box, exact.w_box, rtol=0, atol=atol, err_msg="Wrong w_box.")


@pytest.mark.parametrize("soft", [False, True])
@pytest.mark.parametrize("horizon, seed", [(5, 0), (25, 1), (50, 2), (50, 5), (100, 3)])
def test_the_solution_is_the_condensed_qps_exact_one(horizon, seed, soft):
    """z, w and w_box equal the dense active set's on the condensed QP to 1e-8, hard or soft (a feasible QP: no slack)."""
    qp, stages = _qps(horizon, seed)
    result = StageIPMSolver(soft=soft).solve(stages)
    _assert_same(result, _exact(qp))
    assert not result.extras["soft"] and np.max(result.extras["slack"], initial=0.0) <= 1e-9


def test_the_closed_loop_qps_of_n50_are_solved_as_the_condensed_ones():
    """The QPs an N = 50 RTI loop of paper-1 poses: the same solutions as the condensed exact ones, to 1e-8."""
    settings = replace(NMPCSettings.paper(), horizon=50, mode="rti", qp_structure="sparse", time_budget=float("inf"))
    controller = NMPC(ROBOT, settings)
    recorded = []
    solve = controller.stage_solver.solve
    controller.stage_solver.solve = lambda qp, *args: (recorded.append(qp), solve(qp, *args))[1]
    x = SCENARIOS["paper-1"].initial_state
    for k in range(6):
        x = ROBOT.rk4_step(x, controller(0.02 * k, x), 0.02)
    assert len(recorded) == 6
    for stages in recorded:
        _assert_same(StageIPMSolver(soft=True).solve(stages), _exact(stages.to_condensed()))


def test_the_result_meets_its_kkt_residuals_on_the_stage_form():
    """A StageQPResult of the method has primal and dual residuals below 1e-9, on the condensed QP too."""
    qp, stages = _qps(50, 5)
    result = StageIPMSolver().solve(stages)
    assert isinstance(result, StageQPResult) and result.is_optimal(1e-9)
    assert np.max(np.abs(qp.H @ result.z + qp.g + qp.C.T @ result.w + result.w_box)) <= 1e-9
    assert result.iterations <= 25


def _infeasible(horizon: int):
    """A QP of paper-1's start at which θ̇1 at knot 1 must reach 1000 rad/s: infeasible for any torque in the box."""
    qp, stages = _qps(horizon, 1)
    row = 3  # stage 0's rows: θ1..θ3, θ̇1..θ̇3
    stages.l[0, row] = 1e3
    stages.u[0, row] = 2e3
    index = stages.order[row]
    qp.l[index], qp.u[index] = 1e3, 2e3
    return qp, stages, index


def test_an_infeasible_qp_is_not_found_hard_and_solved_soft_as_its_elastic_form():
    """Hard: not found. Soft: the elastic QP's solution (ProxSuite on the condensed elastic form, to 1e-6),
    the slack on the impossible row only, its multiplier the penalty, the torque box kept."""
    qp, stages, index = _infeasible(25)
    assert not StageIPMSolver(max_iter=30).solve(stages).found
    result = StageIPMSolver(soft=True).solve(stages)
    assert result.found and result.extras["soft"]
    slack = result.extras["slack"]
    reached = stages.rows(result.z)[index]
    assert slack[index] == pytest.approx(1e3 - reached, rel=1e-9)
    assert np.max(np.delete(slack, index)) <= 1e-9
    assert result.w[index] == pytest.approx(-1e4, rel=1e-9)  # the lower bound pushes with the full penalty
    assert np.all(result.z >= stages.lb.reshape(-1) - 1e-12) and np.all(result.z <= stages.ub.reshape(-1) + 1e-12)
    elastic = ElasticSolver().solve(qp)
    np.testing.assert_allclose(result.z, elastic.z, rtol=0, atol=1e-6)


def test_clearance_rows_are_solved_as_the_condensed_qps_exact_one():
    """The rows of a sphere's clearance (no compiled form: their own Jacobians) are honoured as the condensed QP's."""
    settings = replace(NMPCSettings.reach(), obstacles=(SPHERE,))
    problem = build_problem(ROBOT, settings)
    us = np.random.default_rng(4).uniform(-5.0, 5.0, (settings.horizon, 2))
    data = problem.rollout(PAPER_2, us, derivatives=True)
    qp = problem.linearize(data)
    stages = problem.linearize_stages(problem.rollout(PAPER_2, us, derivatives=True))
    assert stages.l.shape[1] == 9  # per knot: 3 angle rows, 3 speed rows, a clearance row per link
    exact = _exact(qp)
    assert exact.extras["active"] >= 20
    result = StageIPMSolver(soft=True).solve(stages)
    assert result.found and result.dual_residual() <= 1e-8 and result.primal_residual() <= 1e-9
    np.testing.assert_allclose(result.z, exact.z, rtol=0, atol=1e-5)  # H's least eigenvalue is 0.002
    assert qp.objective(result.z) - qp.objective(exact.z) <= 1e-9 * abs(qp.objective(exact.z))


def test_bad_settings_are_refused_by_name():
    for kwargs, name in (({"eps_abs": 0.0}, "eps_abs"), ({"penalty": -1.0}, "penalty"), ({"max_iter": 0}, "max_iter"), ({"soft": 1}, "soft")):
        with pytest.raises(ParamsError, match=name):
            StageIPMSolver(**kwargs)


@pytest.mark.parametrize("soft", [False, True])
def test_a_qp_with_defects_gets_the_exact_solution_of_its_condensed_form(soft):
    """A multiple-shooting QP with defects: the interior point's z, w, w_box are the dense active set's on the
    (folded) condensed form to 1e-8, hard or soft, and its states those of the dynamics with the defects."""
    from qp_problems import lifted_stage_qp

    stages = lifted_stage_qp(50, 1)
    result = StageIPMSolver(soft=soft).solve(stages)
    _assert_same(result, _exact(stages.to_condensed()))
    np.testing.assert_allclose(result.states, stages.trajectory(result.z)[0], rtol=0, atol=1e-8, err_msg="Wrong states.")
