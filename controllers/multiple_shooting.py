r"""The horizon problem's QP in multiple-shooting form (:class:`~controllers.stage_qp.StageQP`), at a rollout or at free nodes.

The same blocks as the condensed linearisation (:meth:`HorizonProblem.linearize`),
before condensing: the step Jacobians :math:`A_j, B_j`, each cost term's Gauss–Newton
blocks per knot (:func:`controllers.condensing.knot_objective`, from every term's
blocks), each constraint's rows per knot, and the torque box. Nothing is condensed, so a build is O(N).

**Free rows.** The condensed QP leaves free the rows that no decision moves
(:math:`\max_z|\partial c/\partial z| \le` ``FREE_ROW``, e.g. the angles at knot 1
under Euler). Without the sensitivities, a row is free here when a bound on the ℓ1
norm of its condensed row is at most ``FREE_ROW``: with
:math:`\rho_1 = |B_0|\mathbf 1`, :math:`\rho_{j+1} = |A_j|\rho_j + |B_j|\mathbf 1`
(entrywise absolute values, :math:`\rho_j \ge \|S_j[c, :]\|_1` row by row), the bound of
row :math:`C_x x_j + C_u u_{j-1}` is :math:`|C_x|\rho_j + |C_u|\mathbf 1`. Both tests
flag the rows whose condensed rows are exactly zero and keep those clearly not; they
could differ only on a row of entries all within a few ``FREE_ROW``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from brachio.exceptions import ParamsError

from . import condensing, kernels, riccati_kernels
from .shooting import defects_of
from .stage_qp import StageQP
from .terms import evaluate

if TYPE_CHECKING:  # pragma: no cover
    from .horizon import HorizonData, HorizonProblem

# ``NMPCSettings(qp_structure="auto")`` (the default) poses the QPs of horizons of at least
# this many knots in this form: the crossover of the multiple-shooting RTI measured in
# docs/sparse.md (sparse/condensed 1.03 at N = 50, 0.96 at 60, 0.67 at 100).
SPARSE_FROM_HORIZON = 60


def stage_qp(problem: "HorizonProblem", data: "HorizonData") -> StageQP:
    """The multiple-shooting QP of ``problem`` at ``data`` (derivatives filled on the way): a rollout, or
    free nodes (:class:`~controllers.shooting.ShootingData`), whose defects are the QP's ``d``.

    Also fills ``data.free_rows`` and ``data.violation`` (condensed row order), as
    :meth:`HorizonProblem.linearize` does; ``data.sensitivity`` stays unset.

    Raises:
        ParamsError: A constraint covers the last knot only (its rows have no stage form).
    """
    if not data.derivatives:
        problem._derivatives(data)
    A, B = data.A, data.B
    N, nx, nu = B.shape
    layout = problem.layout()
    Y = evaluate(layout, data)
    Q, q, M = np.empty((N, nx, nx)), np.empty((N, nx)), np.empty((N, nu, nx))
    R, r = np.empty((N, nu, nu)), np.empty((N, nu))
    condensing.knot_objective(layout.index, layout.n_costs, layout.L, Y, Q, q, M, R, r)
    Cx, Cu, l, u, order = _rows(layout, Y, N, nx)
    free = _free_rows(A, B, Cx, Cu)
    l[free] = -np.inf
    u[free] = np.inf
    free_rows = np.empty(order.size, dtype=np.bool_)
    free_rows[order] = free.reshape(-1)
    data.free_rows = free_rows
    data.violation = problem.violation(data, free_rows)
    lo, hi = problem.control_bounds()
    lb, ub = np.empty(N * nu), np.empty(N * nu)
    kernels.step_bounds(lo, hi, data.us, lb, ub)
    return StageQP(
        A=A, B=B, Q=Q, M=M, R=R, q=q, r=r, Cx=Cx, Cu=Cu, l=l, u=u, lb=lb.reshape(N, nu), ub=ub.reshape(N, nu), order=order,
        d=defects_of(data),
    )  # fmt: skip


def _order(widths: tuple[int, ...], N: int) -> np.ndarray:
    """Condensed index of stage row (j, i) at j·m + i, for constraints of ``widths`` rows per knot."""
    parts, start = [], 0
    for width in widths:
        parts.append(start + np.arange(N * width).reshape(N, width))
        start += N * width
    return np.concatenate(parts, axis=1).reshape(-1) if parts else np.zeros(0, dtype=np.int64)


def _rows(layout, Y: np.ndarray, N: int, nx: int):
    """The constraints' rows per knot from their blocks: ``(Cx, Cu, l − c, u − c, order)``, stage-major."""
    t0 = layout.n_costs
    widths = []
    for t, constraint in enumerate(layout.constraints):
        if layout.index[1, t0 + t] != 0:
            raise ParamsError("constraint", constraint.name, "covers the last knot only: the sparse QP has no rows for it")
        widths.append(int(layout.index[2, t0 + t]))
    start = layout.index[0, t0]
    rows = Y[start:].reshape(-1, Y.shape[1])
    order = _order(tuple(widths), N)
    per_knot = rows[order].reshape(N, sum(widths), Y.shape[1]) if widths else np.zeros((N, 0, Y.shape[1]))
    value = per_knot[:, :, 0]
    lower, upper = layout.lower[order].reshape(N, -1), layout.upper[order].reshape(N, -1)
    Cx = np.ascontiguousarray(per_knot[:, :, 1 : 1 + nx])
    Cu = np.ascontiguousarray(per_knot[:, :, 1 + nx :])
    return Cx, Cu, lower - value, upper - value, order


def _free_rows(A: np.ndarray, B: np.ndarray, Cx: np.ndarray, Cu: np.ndarray) -> np.ndarray:
    """The rows that no decision moves, by the ℓ1 bound of the module docstring, (N, m) bool."""
    bound = np.empty(Cx.shape[:2])
    riccati_kernels.row_reach(A, B, Cx, Cu, bound)
    return bound <= kernels.FREE_ROW


__all__ = ["SPARSE_FROM_HORIZON", "stage_qp"]
