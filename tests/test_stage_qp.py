"""Tests of the multiple-shooting QP as data: it is the condensed QP with the states kept."""

import numpy as np
import pytest

from brachio import ParamsError, Robot
from brachio.controllers import NMPCSettings, build_problem
from brachio.controllers.kkt import qp_kkt

ROBOT = Robot()


def _pair(integrator: str, seed: int = 0, horizon: int = 8):
    problem = build_problem(ROBOT, NMPCSettings(horizon=horizon, integrator=integrator, Q_terminal=(3.0, 1.0), R_terminal=0.5))
    rng = np.random.default_rng(seed)
    x0 = np.concatenate([rng.uniform(-2.5, 2.5, 3), rng.normal(0.0, 3.0, 3)])
    us = rng.uniform(-25.0, 25.0, (horizon, 2))
    condensed = problem.linearize(problem.rollout(x0, us, derivatives=True))
    stages = problem.linearize_stages(problem.rollout(x0, us, derivatives=True))
    return problem, condensed, stages


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_condensing_the_stage_qp_gives_the_horizons_condensed_qp(integrator):
    """StageQP.to_condensed() has the H, g, C, bounds of HorizonProblem.linearize to rounding."""
    _, qp, stages = _pair(integrator)
    dense = stages.to_condensed()
    np.testing.assert_allclose(dense.H, qp.H, rtol=0, atol=1e-12 * np.abs(qp.H).max(), err_msg="Wrong H.")
    np.testing.assert_allclose(dense.g, qp.g, rtol=0, atol=1e-12, err_msg="Wrong g.")
    np.testing.assert_array_equal(dense.C, qp.C, err_msg="Wrong C.")
    for name in ("l", "u", "lb", "ub"):
        np.testing.assert_array_equal(getattr(dense, name), getattr(qp, name), err_msg=f"Wrong {name}.")


def test_kkt_residuals_match_the_condensed_ones():
    """StageQP.kkt_residuals (adjoint pass) equals qp_kkt of the condensed QP at Δ = 0 for the same multipliers."""
    problem, qp, stages = _pair("euler", seed=3)
    rng = np.random.default_rng(1)
    w = rng.normal(size=qp.n_in) * (rng.uniform(size=qp.n_in) < 0.2)
    w_box = rng.normal(size=qp.n) * (rng.uniform(size=qp.n) < 0.2)
    violation = rng.uniform(size=qp.n_in)
    expected = qp_kkt(qp, None, w, w_box)
    np.testing.assert_allclose(stages.kkt_residuals(violation, w, w_box), expected, rtol=1e-12, atol=1e-12)


def test_a_block_of_the_wrong_shape_is_refused_by_name():
    """A StageQP whose R has the wrong shape raises ParamsError naming StageQP.R."""
    _, _, stages = _pair("euler")
    blocks = {name: getattr(stages, name) for name in ("A", "B", "Q", "M", "R", "q", "r", "Cx", "Cu", "l", "u", "lb", "ub", "order")}
    blocks["R"] = blocks["R"][:, :1]
    with pytest.raises(ParamsError, match="StageQP.R"):
        type(stages)(**blocks)
