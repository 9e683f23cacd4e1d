r"""Multiple-shooting linearisation points: the knot states as free nodes, kept and shifted between calls.

A point of the horizon in multiple shooting is the nodes :math:`\bar x_0..\bar x_N` and
the controls :math:`\bar u_0..\bar u_{N-1}`, with :math:`\bar x_0` the measured state.
Each step starts from its own node, :math:`\phi(\bar x_j, \bar u_j)` (Euler or RK4), so
the point need not be a rollout: the **defects**
:math:`d_j = \phi(\bar x_j, \bar u_j) - \bar x_{j+1}` are the right-hand side of the
QP's dynamics, :math:`\Delta x_{j+1} = A_j\Delta x_j + B_j\Delta u_j + d_j`
(:class:`~controllers.stage_qp.StageQP`), and a step of that QP moves the nodes and the
controls together. The cost, the constraints and their Jacobians are evaluated at the
nodes (the hand's kinematics at :math:`\bar x_1..\bar x_N`). A rollout is the point
without defects, whose QP is the single-shooting one.

Why: over a long horizon (N ≥ 200, 2–4 s) the rollout of a plan from the measured state
drifts far from the plan's own states (tens of radians on paper-1, ``docs/sparse.md``),
so a QP linearised about it is infeasible and badly scaled; the nodes of the last plan,
shifted by one control interval, stay where that plan put them. This is the lifting that
the real-time iteration of acados with HPIPM does (``docs/design.md``, the decisions on long
horizons).

Between real-time iterations the point is carried whole (:func:`shifted`): the nodes,
controls and every derivative advanced by s knots, the last s knots integrated with
derivatives from the last node under the last control; the next call only restarts the
first step at the measured state (:func:`restarted`, one step with derivatives). A
call thus integrates N + s + 1 steps with derivatives.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Optional

import numpy as np

from .knots import HorizonData
from .plan import shift_controls

if TYPE_CHECKING:  # pragma: no cover
    from .horizon import HorizonProblem


@dataclass
class ShootingData(HorizonData):
    """A :class:`HorizonData` whose states ``xs`` are free nodes (module docstring), with their defects.

    Attributes:
        defects: :math:`d_j = \\phi(\\bar x_j, \\bar u_j) - \\bar x_{j+1}`, j = 0..N−1, (N, nx).
    """

    defects: Optional[np.ndarray] = None


def defects_of(data: HorizonData) -> np.ndarray | None:
    """The defects of ``data``, None for a rollout (which has none)."""
    return data.defects if isinstance(data, ShootingData) else None


def at_nodes(problem: "HorizonProblem", nodes: np.ndarray, us: np.ndarray) -> ShootingData:
    """The point of the nodes (N+1, nx) and controls (N, nu), with every derivative (one pass with derivatives)."""
    robot = problem.robot
    run = robot.euler_rollout_derivatives if problem.integrator == "euler" else robot.rk4_rollout_derivatives
    nodes = np.ascontiguousarray(nodes, dtype=float)
    ends, A, B, X, Xdot, J, D = run(nodes[0], us, problem.dt, nodes=nodes)
    return ShootingData(x0=nodes[0].copy(), us=us, xs=nodes, X=X, Xdot=Xdot, J=J, dXdot_dq=D, A=A, B=B, defects=ends[1:] - nodes[1:])


def restarted(problem: "HorizonProblem", point: HorizonData, x0: np.ndarray) -> ShootingData:
    r"""``point`` (with derivatives) with its first node at the measured state ``x0``.

    Only the first step changes: :math:`\phi(x_0, \bar u_0)`, :math:`A_0`, :math:`B_0`
    (one step with derivatives) and :math:`d_0`; the rest is shared with ``point``.
    Exact, where the condensed path's initial value embedding is first order.
    """
    robot, dt = problem.robot, problem.dt
    x0 = np.asarray(x0, dtype=float).reshape(-1)
    step = robot.euler_step_derivatives if problem.integrator == "euler" else robot.rk4_step_derivatives
    x1, A0, B0 = step(x0, point.us[0], dt)
    nodes, A, B = point.xs.copy(), point.A.copy(), point.B.copy()
    nodes[0], A[0], B[0] = x0, A0, B0
    old = defects_of(point)
    defects = np.zeros((point.horizon, nodes.shape[1])) if old is None else old.copy()
    defects[0] = x1 - nodes[1]
    return ShootingData(
        x0=x0.copy(), us=point.us, xs=nodes, X=point.X, Xdot=point.Xdot, J=point.J, dXdot_dq=point.dXdot_dq, A=A, B=B, defects=defects
    )


def stepped(problem: "HorizonProblem", point: HorizonData, dX: np.ndarray, alpha: float, us: np.ndarray) -> ShootingData:
    r"""The point of the nodes :math:`\bar x_j + \alpha\Delta x_j` (j ≥ 1; ``dX`` (N, nx) the QP's state steps) and the controls ``us``."""
    nodes = point.xs.copy()
    nodes[1:] += alpha * dX
    return at_nodes(problem, nodes, us)


def shifted(problem: "HorizonProblem", point: HorizonData, s: int) -> ShootingData | None:
    """``point`` (with derivatives) advanced by ``s`` knots for the next call (module docstring); None when s ≥ N."""
    N = point.horizon
    if s >= N:
        return None
    us = shift_controls(point.us, s)
    tail = problem.rollout(point.xs[N], us[N - s :], derivatives=True)  # s steps, no defects
    old = defects_of(point)
    defects = np.zeros((N, point.xs.shape[1]))
    if old is not None:
        defects[: N - s] = old[s:]
    join = np.concatenate
    return ShootingData(
        x0=point.xs[s].copy(), us=us, xs=join([point.xs[s:], tail.xs[1:]]), X=join([point.X[s:], tail.X]),
        Xdot=join([point.Xdot[s:], tail.Xdot]), J=join([point.J[s:], tail.J]), dXdot_dq=join([point.dXdot_dq[s:], tail.dXdot_dq]),
        A=join([point.A[s:], tail.A]), B=join([point.B[s:], tail.B]), defects=defects,
    )  # fmt: skip


__all__ = ["ShootingData", "at_nodes", "defects_of", "restarted", "shifted", "stepped"]
