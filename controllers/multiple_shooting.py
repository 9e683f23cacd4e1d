r"""The horizon problem's QP in multiple-shooting form (:class:`~controllers.stage_qp.StageQP`), from a rollout.

The same blocks as the condensed linearisation (:meth:`HorizonProblem.linearize`),
before condensing: the step Jacobians :math:`A_j, B_j`, each cost term's Gauss–Newton
blocks per knot (:func:`controllers.kernels.knot_objective` for the compiled terms,
the terms' own residuals and Jacobians otherwise), each constraint's rows per knot,
and the torque box. Nothing is condensed, so a build is O(N).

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

import functools
from typing import TYPE_CHECKING

import numpy as np

from . import kernels, riccati_kernels
from .stage_qp import StageQP

if TYPE_CHECKING:  # pragma: no cover
    from .horizon import HorizonData, HorizonProblem

# ``NMPCSettings(qp_structure="auto")`` poses the QPs of horizons of at least this many
# knots in this form: the crossover measured in docs/sparse.md.
SPARSE_FROM_HORIZON = 40


def stage_qp(problem: "HorizonProblem", data: "HorizonData") -> StageQP:
    """The multiple-shooting QP of ``problem`` at the rollout ``data`` (derivatives filled on the way).

    Also fills ``data.free_rows`` and ``data.violation`` (condensed row order), as
    :meth:`HorizonProblem.linearize` does; ``data.sensitivity`` stays unset.
    """
    if data.A is None or data.J is None:
        problem._derivatives(data)
    A, B = data.A, data.B
    N, nx, nu = B.shape
    packed = problem.compiled()
    Q, q = np.empty((N, nx, nx)), np.empty((N, nx))
    R, r = np.empty((N, nu, nu)), np.empty((N, nu))
    if packed is not None:
        kernels.knot_objective(
            packed.kind, packed.first, packed.size, packed.L, packed.target,
            data.X, data.Xdot, data.J, data.dXdot_dq, data.us, Q, q, R, r,
        )  # fmt: skip
        Cx, Cu, M, l, u, order = _packed_rows(packed, data.xs, nx, nu)
        extras = problem.extra_constraints()
        if extras:  # rows without a compiled form (clearance) follow the compiled ones, as in the condensed QP
            Cx_e, Cu_e, l_e, u_e, order_e = _term_rows(extras, data, nx, nu)
            Cx, Cu, l, u = (np.concatenate(pair, axis=1) for pair in ((Cx, Cx_e), (Cu, Cu_e), (l, l_e), (u, u_e)))
            order = np.concatenate([order.reshape(N, -1), order.size + order_e.reshape(N, -1)], axis=1).reshape(-1)
    else:
        M = np.zeros((N, nu, nx))
        _term_objective(problem, data, Q, M, R, q, r)
        Cx, Cu, l, u, order = _term_rows([c for c in problem.constraints if not c.box], data, nx, nu)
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
    return StageQP(A=A, B=B, Q=Q, M=M, R=R, q=q, r=r, Cx=Cx, Cu=Cu, l=l, u=u, lb=lb.reshape(N, nu), ub=ub.reshape(N, nu), order=order)


def _order(widths: tuple[int, ...], N: int) -> np.ndarray:
    """Condensed index of stage row (j, i) at j·m + i, for constraints of ``widths`` rows per knot."""
    parts, start = [], 0
    for width in widths:
        parts.append(start + np.arange(N * width).reshape(N, width))
        start += N * width
    return np.concatenate(parts, axis=1).reshape(-1) if parts else np.zeros(0, dtype=np.int64)


@functools.lru_cache(maxsize=16)
def _bound_structure(N: int, cols: tuple[int, ...], widths: tuple[int, ...], nx: int, nu: int):
    """``(Cx, Cu, M, order)`` of state bounds on the columns ``cols``: constant for a horizon, built once (read-only)."""
    m = len(cols)
    Cx = np.zeros((N, m, nx))
    Cx[:, np.arange(m), list(cols)] = 1.0
    arrays = (Cx, np.zeros((N, m, nu)), np.zeros((N, nu, nx)), _order(widths, N))
    for array in arrays:
        array.setflags(write=False)
    return arrays


def _packed_rows(packed, xs: np.ndarray, nx: int, nu: int):
    """Rows of the compiled state bounds, :math:`x_{j+1}[c]` within the bounds less its value at the rollout: ``(Cx, Cu, M, l, u, order)``."""
    N = xs.shape[0] - 1
    key = packed.__dict__.get("_stage_key")
    if key is None:  # the packed terms are immutable: their key is kept on them
        key = (tuple(packed.cols.tolist()), tuple(np.diff(packed.starts).tolist()))
        object.__setattr__(packed, "_stage_key", key)
    Cx, Cu, M, order = _bound_structure(N, key[0], key[1], nx, nu)
    values = np.ascontiguousarray(xs[1:, packed.cols])
    return Cx, Cu, M, packed.lower - values, packed.upper - values, order


def _per_knot(jacobian, K: int, rows: int, width: int) -> np.ndarray:
    """A Jacobian given per knot (K, rows, k ≤ width) or once (rows, k), as (K, rows, width) zero-padded."""
    out = np.zeros((K, rows, width))
    if jacobian is not None:
        jacobian = np.broadcast_to(jacobian, (K, rows, jacobian.shape[-1]))
        out[:, :, : jacobian.shape[-1]] = jacobian
    return out


def _term_objective(problem, data, Q, M, R, q, r) -> None:
    r"""The per-knot Gauss–Newton blocks of the terms, by their own residuals and Jacobians.

    With :math:`E_x = L\,\partial r/\partial x_j`, :math:`E_u = L\,\partial r/\partial u_{j-1}`
    and :math:`e = Lr`: :math:`Q = 2E_x^TE_x`, :math:`M = 2E_u^TE_x`,
    :math:`R = 2E_u^TE_u`, :math:`q = 2E_x^Te`, :math:`r = 2E_u^Te`, summed over the terms.
    """
    N, nx = q.shape
    nu = r.shape[1]
    for blocks in (Q, R, q, r):
        blocks[:] = 0.0
    for term in problem.costs:
        L = term._sqrt
        e = term.residual(data) @ L.T
        K = e.shape[0]
        jx, ju = term.jacobians(data)
        Ex = L @ _per_knot(jx, K, L.shape[1], nx)
        Eu = L @ _per_knot(ju, K, L.shape[1], nu)
        knots = slice(N - K, N)
        Q[knots] += 2.0 * np.einsum("kia,kib->kab", Ex, Ex)
        M[knots] += 2.0 * np.einsum("kic,kib->kcb", Eu, Ex)
        R[knots] += 2.0 * np.einsum("kic,kid->kcd", Eu, Eu)
        q[knots] += 2.0 * np.einsum("kia,ki->ka", Ex, e)
        r[knots] += 2.0 * np.einsum("kic,ki->kc", Eu, e)


def _term_rows(constraints, data, nx: int, nu: int):
    """Rows of the (non-box) ``constraints`` by their own values and Jacobians: ``(Cx, Cu, l − c, u − c, order)``."""
    N = data.horizon
    parts = []
    for constraint in constraints:
        c = constraint.value(data)
        jx, ju = constraint.jacobians(data)
        size = c.shape[1]
        parts.append((_per_knot(jx, N, size, nx), _per_knot(ju, N, size, nu), constraint.lower - c, constraint.upper - c))
    if not parts:
        return np.zeros((N, 0, nx)), np.zeros((N, 0, nu)), np.zeros((N, 0)), np.zeros((N, 0)), np.zeros(0, dtype=np.int64)
    Cx, Cu, l, u = (np.concatenate(blocks, axis=1) for blocks in zip(*parts))
    return Cx, Cu, l, u, _order(tuple(p[2].shape[1] for p in parts), N)


def _free_rows(A: np.ndarray, B: np.ndarray, Cx: np.ndarray, Cu: np.ndarray) -> np.ndarray:
    """The rows that no decision moves, by the ℓ1 bound of the module docstring, (N, m) bool."""
    bound = np.empty(Cx.shape[:2])
    riccati_kernels.row_reach(A, B, Cx, Cu, bound)
    return bound <= kernels.FREE_ROW


__all__ = ["SPARSE_FROM_HORIZON", "stage_qp"]
