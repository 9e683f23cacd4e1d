r"""Clearance of every link from spheres on the line, as constraint rows of the horizon.

At each knot j = 1..N the rows are the signed clearances of :class:`brachio.collision.Clearance`,
capsule-major, bounded below by a margin:

.. math::

    d_{ks}(\theta_j) \ge d_{min} \quad \text{for every capsule } k \text{ and sphere } s,

with :math:`\partial d/\partial x_j = [\partial d/\partial\theta, 0]` from the model's joint
Jacobians. It is an ordinary :class:`~brachio.controllers.constraints.Constraint` subclass
in this one file: its :meth:`ClearanceLimit.fill` writes the rows and their Jacobians,
and the horizon's compiled condensing linearises them into the QP like every other
term's. Only the spheres given enter the rows: the caller passes those near the robot.

**Softened rows.** A linearisation whose clearance rows no step can meet (a link of the
iterate deep in a sphere, which the torques cannot move out within the horizon) makes
the QP infeasible, and ProxSuite spent minutes on such QPs (``docs/obstacles.md``). The
NMPC therefore gives each clearance row that the linearisation point violates (the set
V; only those can make the QP infeasible, Δ = 0 meeting the others) a slack with an
exact ℓ1 penalty (:class:`ClearanceSlack`), the other rows staying hard:

.. math::

    \min_{\Delta, s}\ \tfrac12\Delta^TH\Delta + g^T\Delta + \sum_{i\in V}(\rho s_i + \tfrac12\epsilon s_i^2)
    \quad\text{s.t.}\quad l_i - s_i \le C_i\Delta \ \ (i \in V),
    \quad \text{the other rows and the box as they were},\quad s \ge 0 .

It is feasible whenever the other rows are at Δ = 0, and exact: the objective's slope in
each s_i at 0 is ρ, so whenever the hard QP is feasible with multipliers
:math:`|w_i| < \rho`, its solution is this one's with s = 0 (ε > 0 only makes the
Hessian definite, for the dual active-set method). One slack shared by all the rows (an
ℓ∞ penalty) was tried first: once it is positive every row may fall short by as much
for nothing, and plans went through spheres by up to 0.48 m (``docs/obstacles.md``).
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import TYPE_CHECKING, Sequence

import numpy as np

from brachio.collision import Clearance, Sphere
from brachio.controllers.qp import QP, QPResult
from brachio.controllers.solvers import WarmStart
from brachio.exceptions import ParamsError
from brachio.robot import Robot

from .constraints import FixedBounds

if TYPE_CHECKING:  # pragma: no cover
    from .knots import HorizonData


class ClearanceLimit(FixedBounds):
    r"""Every link at least ``margin`` from every sphere, at every knot.

    Args:
        robot: The robot of the horizon (its collision capsules are read once).
        spheres: Obstacles in the robot model's frame.
        margin: :math:`d_{min}` [m], ≥ 0.
    """

    name = "clearance"

    def __init__(self, robot: Robot, spheres: Sequence[Sphere], margin: float = 0.02) -> None:
        if isinstance(margin, bool) or not isinstance(margin, (int, float)) or not math.isfinite(margin) or margin < 0:
            raise ParamsError("clearance.margin", margin, "must be a finite number >= 0 [m]")
        self.clearance = Clearance(robot, spheres)
        self.margin = float(margin)
        self._lower = np.full(self.clearance.size, self.margin)
        self._upper = np.full(self.clearance.size, np.inf)
        for bound in (self._lower, self._upper):
            bound.setflags(write=False)

    def fill(self, data: "HorizonData", out: np.ndarray, start: int, jacobians: bool) -> None:
        """The clearances of the knots 1..N and, with ``jacobians``, their gradients in θ (zero in θ̇ and u)."""
        N, r, nq = data.horizon, self.size, data.nq
        rows = out[start : start + N * r]
        if not jacobians:
            rows[:, 0] = self.clearance.batch(data.xs[1:, :nq])[0].reshape(-1)
            return
        value, gradient = self.clearance.batch(data.xs[1:, :nq])
        rows[:, 0] = value.reshape(-1)
        rows[:, 1:] = 0.0
        rows[:, 1 : 1 + nq] = gradient.reshape(N * r, nq)


SLACK_CURVATURE = 1.0
"""ε of the slack's objective [cost per m²] (module docstring): any ε > 0 keeps the penalty exact."""


@lru_cache(maxsize=16)  # asked at every solve; a layout is immutable (and hashed by identity)
@lru_cache(maxsize=8)
def clearance_rows(layout) -> np.ndarray:
    """Indices of the QP rows of every :class:`ClearanceLimit` of a horizon's :class:`~controllers.terms.Layout` (read-only).

    Kept per layout (immutable, hashed by identity): the SQP asks at every call.
    """
    first = layout.index[0, layout.n_costs]
    rows = [
        np.arange(layout.index[0, layout.n_costs + c], layout.index[0, layout.n_costs + c + 1]) - first
        for c, term in enumerate(layout.constraints)
        if isinstance(term, ClearanceLimit)
    ]
    out = np.concatenate(rows) if rows else np.zeros(0, dtype=np.int64)
    out.setflags(write=False)
    return out


class ClearanceSlack:
    r"""The violated clearance rows of a QP softened, each by a slack with an exact penalty ρ (module docstring).

    Args:
        rows: The QP rows of the clearances (:func:`clearance_rows`); they have lower bounds only.
        penalty: ρ [cost per m of violation], > 0.
    """

    def __init__(self, rows: np.ndarray, penalty: float) -> None:
        if isinstance(penalty, bool) or not isinstance(penalty, (int, float)) or not math.isfinite(penalty) or penalty <= 0:
            raise ParamsError("soft_penalty", penalty, "must be a positive, finite number")
        self.rows = np.asarray(rows, dtype=np.int64)
        self.penalty = float(penalty)

    def violated(self, violation: np.ndarray) -> np.ndarray:
        """The clearance rows that the linearisation point violates (``violation``: every QP row's, [m] on these).

        Only these can make the QP infeasible (Δ = 0 meets the others), so only these are
        softened; none at a point outside every margin, where the hard QP is solved
        (numbers unchanged, and faster: a slack's penalty slows ProxSuite down, 90–280
        iterations where the hard QP of the reach preset with a sphere takes 44).
        """
        return self.rows[violation[self.rows] > 0.0]

    def soften(self, qp: QP, rows: np.ndarray) -> QP:
        """The QP in (Δ, s): ``qp`` with a slack s_k ≥ 0 added to each row of ``rows``, ρ·s_k + ½ε·s_k² in the objective."""
        n, k = qp.n, rows.size
        H = np.zeros((n + k, n + k))
        H[:n, :n] = qp.H
        H[n:, n:] = SLACK_CURVATURE * np.eye(k)
        C = np.zeros((qp.n_in, n + k))
        C[:, :n] = qp.C
        C[rows, n + np.arange(k)] = 1.0
        lb = np.concatenate([np.full(n, -np.inf) if qp.lb is None else qp.lb, np.zeros(k)])
        ub = np.concatenate([np.full(n, np.inf) if qp.ub is None else qp.ub, np.full(k, np.inf)])
        return QP(H, np.concatenate([qp.g, np.full(k, self.penalty)]), C, qp.l, qp.u, lb, ub)

    @staticmethod
    def warm(warm: WarmStart, k: int) -> WarmStart:
        """A warm start of a QP for its form with ``k`` slacks (their bounds' multipliers 0)."""
        w_box = None if warm.w_box is None else np.concatenate([warm.w_box, np.zeros(k)])
        z = None if warm.z is None else np.concatenate([warm.z, np.zeros(k)])
        return WarmStart(z=z, y=warm.y, w=warm.w, w_box=w_box)

    @staticmethod
    def harden(result: QPResult, qp: QP) -> QPResult:
        """The softened QP's ``result`` in ``qp``'s terms: z = Δ, the same row multipliers;
        ``extras["clearance_slack"]`` is the largest s_k [m], the most a softened row of the step is short of its margin."""
        n = qp.n
        if result.z is None:
            return QPResult(qp, False, status=result.status, iterations=result.iterations, extras=dict(result.extras))
        return QPResult(
            qp=qp,
            found=result.found,
            z=result.z[:n].copy(),
            y=result.y,
            w=result.w,
            w_box=None if result.w_box is None else result.w_box[:n].copy(),
            iterations=result.iterations,
            status=result.status,
            extras={**result.extras, "clearance_slack": max(float(np.max(result.z[n:], initial=0.0)), 0.0)},
        )


__all__ = ["SLACK_CURVATURE", "ClearanceLimit", "ClearanceSlack", "clearance_rows"]
