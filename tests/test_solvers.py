"""Tests of the QP backends' common interface: the same QPs met by each, the registry, and the limits."""

import numpy as np
import pytest
from qp_problems import assert_kkt, equality_qp, inactive_qp, random_qp

from brachio import ParamsError
from brachio.controllers import NMPCSettings, solvers
from brachio.controllers.qp import QP
from brachio.controllers.solvers import ProxSuiteSolver, QPSolver, make_solver

BACKENDS = solvers.available()
PROBLEMS = {
    "rows-and-bounds": random_qp(9),
    "rows-and-bounds-2": random_qp(14, n=10, m=12),
    "inactive": inactive_qp(10),
    "equality-rows": equality_qp(3),
    "one-sided": QP(H=np.diag([1.0, 2.0]), g=np.array([1.0, 1.0]), lb=np.array([0.0, -np.inf])),
}


@pytest.mark.parametrize("name", BACKENDS)
@pytest.mark.parametrize("problem", PROBLEMS)
def test_every_backend_meets_the_kkt_conditions_with_proxsuites_solution(name, problem):
    """Each registered backend solves each named QP to KKT residuals of 1e-8, at ProxSuite's z to 1e-7."""
    qp = PROBLEMS[problem]
    result = make_solver(name, eps_abs=1e-10).solve(qp)
    assert_kkt(result, 1e-8)
    np.testing.assert_allclose(result.z, ProxSuiteSolver(eps_abs=1e-11).solve(qp).z, atol=1e-7)


def test_an_unknown_backend_is_refused_with_the_name_and_those_available():
    """make_solver('nope') raises ParamsError quoting 'nope' and listing every registered backend."""
    with pytest.raises(ParamsError) as info:
        make_solver("nope")
    assert info.value.field == "qp_solver" and "'nope'" in str(info.value)
    for name in ("chain", "proxsuite", "active_set"):
        assert name in str(info.value)


def test_a_new_backend_takes_one_registration(monkeypatch):
    """A QPSolver subclass registered under a name is built by make_solver and accepted by NMPCSettings."""

    class Mine(QPSolver):
        name = "mine"

        def solve(self, qp, warm=None):
            return ProxSuiteSolver(self.eps_abs).solve(qp, warm)

    monkeypatch.setitem(solvers._BACKENDS, "mine", Mine)
    assert "mine" in solvers.available()
    assert isinstance(make_solver("mine", eps_abs=1e-8), Mine)
    assert NMPCSettings(qp_solver="mine").qp_solver == "mine"


@pytest.mark.parametrize("name", BACKENDS)
def test_an_iteration_limit_hit_is_a_failed_result_named_max_iter(name):
    """max_iter = 1 on a QP that needs more: found is False and the status is 'max_iter'."""
    result = make_solver(name, eps_abs=1e-12, max_iter=1).solve(random_qp(14, n=10, m=12))
    assert not result.found and result.status == "max_iter"


@pytest.mark.parametrize("name", BACKENDS)
def test_a_time_limit_hit_is_a_failed_result_named_time_limit(name):
    """A 1 ns time limit: found is False and the status is 'time_limit'."""
    result = make_solver(name, time_limit=1e-9).solve(random_qp(9))
    assert not result.found and result.status == "time_limit"


@pytest.mark.parametrize(
    "field,value", [("eps_abs", 0.0), ("max_iter", 0), ("max_iter", 2.5), ("time_limit", -1.0), ("time_limit", 0)]
)
def test_bad_limits_are_refused_with_the_field_named(field, value):
    """A non-positive tolerance, iteration or time limit raises ParamsError naming it, for every backend."""
    for name in BACKENDS:
        with pytest.raises(ParamsError) as info:
            make_solver(name, **{field: value})
        assert info.value.field == field


def test_an_optional_backend_not_installed_says_what_to_install(monkeypatch):
    """Without the daqp package, asking for 'daqp' raises ParamsError that names the pip install."""
    monkeypatch.delitem(solvers._BACKENDS, "daqp", raising=False)
    with pytest.raises(ParamsError, match="pip install daqp"):
        make_solver("daqp")
