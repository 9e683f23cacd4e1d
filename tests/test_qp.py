"""Tests of the QP data and of its result's residuals."""

import math

import numpy as np
import pytest
from qp_problems import random_qp

from brachio import ParamsError
from brachio.controllers.qp import QP, QPResult
from brachio.controllers.solvers import ProxSuiteSolver


def test_unfound_result_has_infinite_residuals():
    """A result without a solution reports infinite residuals instead of raising."""
    result = QPResult(qp=random_qp(3), found=False)
    assert math.isinf(result.primal_residual()) and math.isinf(result.dual_residual())
    assert math.isinf(result.complementarity())
    assert not result.is_optimal(1.0)


def test_bad_shapes_are_refused_with_the_field_named():
    """A Hessian that does not match g raises ParamsError naming QP.H."""
    with pytest.raises(ParamsError, match="QP.H"):
        QP(H=np.eye(3), g=np.zeros(2))


def test_save_and_load_round_trip(tmp_path):
    """A QP written to .npz reads back equal."""
    qp = random_qp(4)
    qp.save(tmp_path / "qp.npz")
    back = QP.load(tmp_path / "qp.npz")
    for name in ("H", "g", "C", "l", "u", "lb", "ub"):
        np.testing.assert_array_equal(getattr(back, name), getattr(qp, name))


def test_complementarity_catches_a_multiplier_of_the_wrong_sign():
    """Flipping the sign of an active bound's multiplier keeps stationarity's size but breaks complementarity."""
    qp = QP(H=np.eye(1), g=np.array([-1.0]), lb=np.array([-0.5]), ub=np.array([0.5]))
    right = QPResult(qp, True, z=np.array([0.5]), w_box=np.array([0.5]))
    wrong = QPResult(qp, True, z=np.array([0.5]), w_box=np.array([-0.5]))
    assert right.complementarity() == 0.0 and right.dual_residual() == 0.0
    assert wrong.complementarity() == pytest.approx(0.5)


def test_solution_of_a_random_qp_meets_the_residual_checks():
    """A QP solved tightly has all three residuals below 1e-8, and is_optimal says so."""
    result = ProxSuiteSolver(eps_abs=1e-10).solve(random_qp(0))
    assert result.is_optimal(1e-8) and result.complementarity() < 1e-8
