"""Tests of the Riccati active-set solver: the condensed QP's exact solution, from the stage blocks."""

import numpy as np
import pytest

from brachio import ParamsError, Robot
from brachio.controllers import NMPCSettings, build_problem
from brachio.controllers.solvers import ChainSolver
from brachio.controllers.riccati import RiccatiSolver, StageQPResult

ROBOT = Robot()


def _qps(horizon: int, seed: int):
    problem = build_problem(ROBOT, NMPCSettings(horizon=horizon))
    rng = np.random.default_rng(seed)
    x0 = np.concatenate([rng.uniform(-2.5, 2.5, 3), rng.normal(0.0, 4.0, 3)])
    us = rng.uniform(-29.0, 29.0, (horizon, 2))
    qp = problem.linearize(problem.rollout(x0, us, derivatives=True))
    return qp, problem.linearize_stages(problem.rollout(x0, us, derivatives=True))


@pytest.mark.parametrize("horizon, seed", [(5, 0), (25, 1), (50, 2), (50, 5)])
def test_the_solution_is_the_condensed_qps_exact_one(horizon, seed):
    """z, w and w_box equal those of the dense active-set method on the condensed QP to 1e-8."""
    qp, stages = _qps(horizon, seed)
    exact = ChainSolver(active_set_max=200).solve(qp)
    result = RiccatiSolver().solve(stages)
    assert exact.extras["method"] in ("active_set", "unconstrained") and result.extras["method"] == "riccati_active_set"
    assert result.extras["active"] == exact.extras.get("active", 0)
    np.testing.assert_allclose(result.z, exact.z, rtol=0, atol=1e-8, err_msg="Wrong z.")
    np.testing.assert_allclose(result.w, exact.w, rtol=0, atol=1e-8, err_msg="Wrong w.")
    np.testing.assert_allclose(result.w_box, exact.w_box, rtol=0, atol=1e-8, err_msg="Wrong w_box.")


def test_the_result_checks_its_residuals_on_the_stage_form():
    """A StageQPResult's primal and dual residuals are below 1e-9 and those of its z on the condensed QP agree."""
    qp, stages = _qps(50, 2)
    result = RiccatiSolver().solve(stages)
    assert isinstance(result, StageQPResult) and result.extras["active"] >= 1
    assert result.is_optimal(1e-9)
    assert np.max(np.abs(qp.H @ result.z + qp.g + qp.C.T @ result.w + result.w_box)) <= 1e-9


def test_a_small_qp_it_gives_up_goes_to_the_dense_fallback():
    """With max_active = 0 a QP with an active constraint is solved by the condensed fallback, which says why."""
    qp, stages = _qps(50, 2)
    result = RiccatiSolver(max_active=0).solve(stages)
    assert result.found and result.extras["gave_up"] == "too_many_active"
    np.testing.assert_allclose(result.z, RiccatiSolver().solve(stages).z, atol=1e-6)


def test_a_large_qp_it_gives_up_is_reported_not_found():
    """Beyond fallback_max_n decisions a QP given up is not found, with the reason in its status."""
    _, stages = _qps(50, 2)
    result = RiccatiSolver(max_active=0, fallback_max_n=10).solve(stages)
    assert not result.found and result.status == "gave_up: too_many_active"
    assert result.primal_residual() == np.inf


def test_bad_settings_are_refused_by_name():
    """A negative max_active raises ParamsError naming it."""
    with pytest.raises(ParamsError, match="max_active"):
        RiccatiSolver(max_active=-1)


@pytest.mark.parametrize("horizon, seed", [(25, 7), (50, 1)])
def test_a_qp_with_defects_gets_the_exact_solution_of_its_condensed_form(horizon, seed):
    """A multiple-shooting QP with defects and active rows: z, w, w_box those of the dense active set on its
    (folded) condensed form to 1e-8, and the states those of the dynamics with the defects."""
    from qp_problems import lifted_stage_qp

    stages = lifted_stage_qp(horizon, seed)
    exact = ChainSolver(active_set_max=200).solve(stages.to_condensed())
    result = RiccatiSolver(max_active=200).solve(stages)
    assert stages.defect > 1e-2 and result.extras["method"] == "riccati_active_set" and exact.extras["active"] >= 1
    np.testing.assert_allclose(result.z, exact.z, rtol=0, atol=1e-8, err_msg="Wrong z.")
    np.testing.assert_allclose(result.w, exact.w, rtol=0, atol=1e-8, err_msg="Wrong w.")
    np.testing.assert_allclose(result.w_box, exact.w_box, rtol=0, atol=1e-8, err_msg="Wrong w_box.")
    np.testing.assert_allclose(result.states, stages.trajectory(result.z)[0], rtol=0, atol=1e-8, err_msg="Wrong states.")


def _guesses(stages, exact, seed: int) -> dict:
    """Guesses of the active set as multipliers: the exact ones, with spurious constraints, half of them, the wrong sides."""
    from brachio.controllers.solvers import WarmStart

    rng = np.random.default_rng(seed)
    w, w_box = np.array(exact.w), np.array(exact.w_box)
    spurious_w, spurious_box = w.copy(), w_box.copy()
    idle = np.flatnonzero((w == 0) & np.isfinite(stages.l.reshape(-1)[np.argsort(stages.order)]))
    spurious_w[rng.choice(idle, 6, replace=False)] = rng.choice([-1.0, 1.0], 6)
    spurious_box[rng.choice(np.flatnonzero(w_box == 0), 4, replace=False)] = rng.choice([-1.0, 1.0], 4)
    half_w = np.where(rng.random(w.size) < 0.5, w, 0.0)
    return {
        "exact": WarmStart(w=w, w_box=w_box),
        "spurious": WarmStart(w=spurious_w, w_box=spurious_box),
        "half": WarmStart(w=half_w, w_box=None),
        "wrong sides": WarmStart(w=-w, w_box=-w_box),
        "another horizon": WarmStart(w=np.ones(3), w_box=np.ones(5)),
    }


@pytest.mark.parametrize("lifted", [False, True])
def test_a_warm_start_changes_the_work_not_the_solution(lifted):
    """From any guess of the active set (the exact one, with spurious constraints, half of it, the wrong sides, one of
    another size) z, w and w_box are the dense active set's to 1e-8; from the exact guess no step is left to take."""
    from qp_problems import lifted_stage_qp

    if lifted:
        stages = lifted_stage_qp(50, 1)
        qp = stages.to_condensed()
    else:
        qp, stages = _qps(50, 1)
    exact = ChainSolver(active_set_max=200).solve(qp)
    cold = RiccatiSolver(max_active=200).solve(stages)
    assert exact.extras["active"] >= 6
    for name, warm in _guesses(stages, cold, 3).items():
        result = RiccatiSolver(max_active=200).solve(stages, warm)
        assert result.extras["method"] == "riccati_active_set", name
        for field in ("z", "w", "w_box"):
            np.testing.assert_allclose(getattr(result, field), getattr(exact, field), rtol=0, atol=1e-8, err_msg=f"{field}, {name}")
        if name == "exact":
            assert result.iterations == 0 and cold.iterations >= exact.extras["active"]


def test_the_guessed_working_set_is_that_of_the_multipliers_above_the_tolerance():
    """working_set numbers the rows as the stages (j·m + i) and the bounds after them, with ProxSuite's signs as sides."""
    from brachio.controllers.riccati import working_set
    from brachio.controllers.solvers import WarmStart

    _, stages = _qps(5, 0)
    N, m = stages.l.shape
    w, w_box = np.zeros(stages.n_in), np.zeros(stages.n)
    w[stages.order[2 * m + 1]], w[stages.order[3]] = 2.0, 1e-12
    w_box[3] = -0.5
    index, side = working_set(stages, WarmStart(w=w, w_box=w_box), 1e-9)
    assert index.tolist() == [2 * m + 1, N * m + 3] and side.tolist() == [1.0, -1.0]
    assert working_set(stages, None)[0].size == 0 and working_set(stages, WarmStart(w=np.ones(2)))[0].size == 0


def test_a_guess_larger_than_the_room_gives_up_as_a_cold_start_does():
    """With room for fewer constraints than are active, a guess of all of them (more than the room) gives up as the
    cold start does, and the warm start's arrays stay within their room."""
    from brachio.controllers.solvers import WarmStart

    _, stages = _qps(50, 1)
    exact = RiccatiSolver(max_active=200).solve(stages)
    assert exact.extras["active"] == 6
    cold = RiccatiSolver(max_active=3, fallback_max_n=0).solve(stages)
    warm = RiccatiSolver(max_active=3, fallback_max_n=0).solve(stages, WarmStart(w=exact.w, w_box=exact.w_box))
    assert not cold.found and not warm.found and cold.status == warm.status == "gave_up: too_many_active"
