"""Specification of brachio.controllers.soft: elastic (ℓ1 exact-penalty) state limits and the start check."""

import numpy as np
import pytest

from brachio import ParamsError, Robot, simulate
from brachio.controllers import NMPC, NMPCSettings
from brachio.controllers.qp import QP
from brachio.controllers.solvers import ProxSuiteSolver
from brachio.controllers.soft import ElasticSolver, check_start, elastic_qp

ROBOT = Robot()
OUTSIDE = np.array([-np.pi, 4.0, np.pi / 2, 0.0, 0.0, 0.0])  # θ2 = 4 rad > π


def _random_feasible_qp(seed):
    rng = np.random.default_rng(seed)
    n, m = 6, 8
    L = rng.normal(size=(n, n))
    C = rng.normal(size=(m, n))
    return QP(H=L @ L.T + np.eye(n), g=rng.normal(size=n), C=C, l=np.full(m, -0.5), u=np.full(m, 0.5),
              lb=np.full(n, -1.0), ub=np.full(n, 1.0))


@pytest.mark.parametrize("seed", range(5))
def test_on_a_feasible_qp_the_elastic_form_is_exact(seed):
    """With multipliers below ρ, the elastic QP has the hard QP's solution and multipliers, with zero slack."""
    qp = _random_feasible_qp(seed)
    hard = ProxSuiteSolver().solve(qp)
    soft = ElasticSolver(penalty=1e4).solve(qp)
    assert hard.found and soft.found and np.max(np.abs(hard.w)) < 1e4
    np.testing.assert_allclose(soft.z, hard.z, atol=1e-6)
    np.testing.assert_allclose(soft.w, hard.w, atol=1e-5)
    assert np.max(soft.extras["slack"]) < 1e-7


def test_an_infeasible_qp_gets_the_least_violation_and_the_box_stays_hard():
    """z ≥ 1 and z ≤ −1 together: the elastic QP splits the violation (z = 0, s = 1, 1) and keeps |z| ≤ 0.5 hard."""
    qp = QP(H=np.eye(1), g=np.array([0.3]), C=np.array([[1.0], [1.0]]), l=np.array([1.0, -np.inf]),
            u=np.array([np.inf, -1.0]), lb=np.array([-0.5]), ub=np.array([0.5]))
    assert not ProxSuiteSolver(infeasibility_solving=False).solve(qp).found
    result = ElasticSolver(penalty=100.0).solve(qp)
    assert result.found
    np.testing.assert_allclose(result.z, [-0.3], atol=1e-7)  # the cost's own minimiser: ρΣs = 2ρ for any |z| ≤ 0.5
    np.testing.assert_allclose(result.extras["slack"], [1.3, 0.7], atol=1e-7)


def test_the_elastic_qp_has_one_slack_per_row_and_only_finite_sides():
    """A row bounded on one side gives one elastic row; the slacks are bounded below by 0 only."""
    qp = QP(H=np.eye(2), g=np.zeros(2), C=np.eye(2), l=np.array([-1.0, -np.inf]), u=np.array([1.0, 2.0]))
    soft, lower, upper = elastic_qp(qp, 5.0)
    assert soft.n == 4 and soft.n_in == 3
    np.testing.assert_array_equal(lower, [0])
    np.testing.assert_array_equal(upper, [0, 1])
    np.testing.assert_array_equal(soft.g[2:], [5.0, 5.0])
    np.testing.assert_array_equal(soft.lb[2:], [0.0, 0.0])


def test_a_start_outside_its_limits_is_steered_back_with_the_violation_recorded():
    """From θ2 = 4 rad (0.86 over π) the NMPC plans with elastic QPs, records the slack, and brings θ2 inside π."""
    nmpc = NMPC(ROBOT, NMPCSettings.paper())
    nmpc.warm_up()
    trajectory = simulate(ROBOT, OUTSIDE, nmpc, 0.3)
    stats = trajectory.stats
    assert not stats["fallback"][0] and stats["soft_qps"][0] >= 1 and stats["slack"][0] > 0.5
    assert trajectory.q[-1, 1] <= np.pi and stats["soft_qps"][-1] == 0
    assert not trajectory.success  # it started outside a limit: that is recorded, not hidden


def test_a_start_outside_by_more_than_a_turn_is_refused_at_once():
    """θ2 = 100 rad is refused by the controller's reset (so by simulate before the run), naming x0[1]."""
    with pytest.raises(ParamsError, match=r"x0\[1\] = 100.0: θ2 is outside its limits .* full turn"):
        simulate(ROBOT, np.array([-np.pi, 100.0, np.pi / 2, 0, 0, 0]), NMPC(ROBOT), 0.1)
    check_start(OUTSIDE, ROBOT.q_lower, ROBOT.q_upper)  # 4 rad is accepted
