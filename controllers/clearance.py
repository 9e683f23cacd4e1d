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
    r"""Every link at least ``margin`` from every sphere, at every knot (and, with ``half_step``, between knots).

    The knots are 20 ms apart in a swing, and a link moving at 5 m/s covers 10 cm between
    two: it can pass nearer a sphere between knots than at either (line-spheres seed 1:
    0.81 cm over the plant's steps where the knots kept 1.25 cm, ``docs/obstacles.md``).
    With ``half_step`` h > 0 (half the knot interval) each knot j also bounds the
    clearance at the angles half a step back, :math:`\theta_j - h\dot\theta_j`, a
    first-order estimate of the angles midway from knot j − 1, with
    :math:`\partial d/\partial\dot\theta_j = -h\,\partial d/\partial\theta`: a row of knot
    j alone, like the others. The rows are then knot-major: the r knot rows, then the r
    half-step rows.

    Args:
        robot: The robot of the horizon (its collision capsules are read once).
        spheres: Obstacles in the robot model's frame.
        margin: :math:`d_{min}` [m], ≥ 0.
        half_step: h [s], ≥ 0; 0 bounds the knots alone.
    """

    name = "clearance"

    def __init__(self, robot: Robot, spheres: Sequence[Sphere], margin: float = 0.02, half_step: float = 0.0) -> None:
        if isinstance(margin, bool) or not isinstance(margin, (int, float)) or not math.isfinite(margin) or margin < 0:
            raise ParamsError("clearance.margin", margin, "must be a finite number >= 0 [m]")
        if isinstance(half_step, bool) or not isinstance(half_step, (int, float)) or not math.isfinite(half_step) or half_step < 0:
            raise ParamsError("clearance.half_step", half_step, "must be a finite number >= 0 [s]")
        self.clearance = Clearance(robot, spheres)
        self.margin = float(margin)
        self.half_step = float(half_step)
        size = self.clearance.size * (2 if self.half_step > 0 else 1)
        self._lower = np.full(size, self.margin)
        self._upper = np.full(size, np.inf)
        for bound in (self._lower, self._upper):
            bound.setflags(write=False)

    def fill(self, data: "HorizonData", out: np.ndarray, start: int, jacobians: bool) -> None:
        """The clearances of the knots 1..N (and half a step back) and, with ``jacobians``, their gradients
        in θ (and θ̇ for the half-step rows; zero in u)."""
        N, r, nq = data.horizon, self.clearance.size, data.nq
        rows = out[start : start + N * self.size].reshape(N, self.size, -1)
        Q = data.xs[1:, :nq]
        if self.half_step > 0:
            Q = np.concatenate([Q, Q - self.half_step * data.xs[1:, nq : 2 * nq]])
        value, gradient = self.clearance.batch(Q)
        rows[:, :r, 0] = value[:N]
        if self.half_step > 0:
            rows[:, r:, 0] = value[N:]
        if not jacobians:
            return
        rows[:, :, 1:] = 0.0
        rows[:, :r, 1 : 1 + nq] = gradient[:N]
        if self.half_step > 0:
            rows[:, r:, 1 : 1 + nq] = gradient[N:]
            rows[:, r:, 1 + nq : 1 + 2 * nq] = -self.half_step * gradient[N:]


SLACK_CURVATURE = 1.0
"""ε of the slack's objective [cost per m²] (module docstring): any ε > 0 keeps the penalty exact."""


@lru_cache(maxsize=16)  # asked at every solve; a layout is immutable (and hashed by identity)
def clearance_rows(layout) -> np.ndarray:
    """Indices of the QP rows of every :class:`ClearanceLimit` of a horizon's :class:`~controllers.terms.Layout` (read-only)."""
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
    r"""The violated rows of a horizon QP with clearance rows softened, each by a slack with an exact penalty ρ.

    Every constraint row that the linearisation point violates gets a slack, the clearance
    rows and the others alike (module docstring): a step through a sphere's margin in
    the guess (the row then violated) and an angle bound or an arrival row the guess
    overshoots (line-spheres seed 2 after the catch beyond a sphere: the body's angle
    bound and the arrival's rows violated, by up to 1.6 rad, ``docs/obstacles.md``) made
    the hard QP infeasible, and the swing fell back to its old torques, which drove the
    body through the sphere. The rows the point meets, clearances included, stay hard.
    A row violated below gets :math:`C_i\Delta + s_i \ge l_i`, one violated above
    :math:`C_i\Delta - s_i \le u_i`.

    Args:
        rows: The QP rows of the clearances (:func:`clearance_rows`): their largest slack
            is reported apart (``clearance_slack``).
        penalty: ρ [cost per m or rad of violation], > 0.
    """

    def __init__(self, rows: np.ndarray, penalty: float) -> None:
        if isinstance(penalty, bool) or not isinstance(penalty, (int, float)) or not math.isfinite(penalty) or penalty <= 0:
            raise ParamsError("soft_penalty", penalty, "must be a positive, finite number")
        self.rows = np.asarray(rows, dtype=np.int64)
        self.penalty = float(penalty)

    @staticmethod
    def violated(violation: np.ndarray) -> np.ndarray:
        """The QP rows that the linearisation point violates (``violation``: every QP row's, [m] or [rad]).

        Only these can make the QP infeasible (Δ = 0 meets the others), so only these are
        softened; none at a point within every bound and outside every margin, where the
        hard QP is solved (numbers unchanged, and faster: a slack's penalty slows ProxSuite
        down, 90–280 iterations where the hard QP of the reach preset with a sphere takes 44).
        """
        return np.flatnonzero(violation > 0.0)

    @staticmethod
    def _signs(qp: QP, rows: np.ndarray) -> np.ndarray:
        """+1 for a row of ``rows`` violated below at Δ = 0 (l_i > 0), −1 for one violated above (u_i < 0)."""
        return np.where(qp.l[rows] > 0.0, 1.0, -1.0)

    def soften(self, qp: QP, rows: np.ndarray) -> QP:
        """The QP in (Δ, s): ``qp`` with a slack s_k ≥ 0 on each row of ``rows`` toward its violated bound,
        ρ·s_k + ½ε·s_k² in the objective."""
        n, k = qp.n, rows.size
        H = np.zeros((n + k, n + k))
        H[:n, :n] = qp.H
        H[n:, n:] = SLACK_CURVATURE * np.eye(k)
        C = np.zeros((qp.n_in, n + k))
        C[:, :n] = qp.C
        C[rows, n + np.arange(k)] = self._signs(qp, rows)
        lb = np.concatenate([np.full(n, -np.inf) if qp.lb is None else qp.lb, np.zeros(k)])
        ub = np.concatenate([np.full(n, np.inf) if qp.ub is None else qp.ub, np.full(k, np.inf)])
        return QP(H, np.concatenate([qp.g, np.full(k, self.penalty)]), C, qp.l, qp.u, lb, ub)

    @staticmethod
    def shortfall(qp: QP, rows: np.ndarray, delta: np.ndarray) -> float:
        """How far the step ``delta`` leaves the rows ``rows`` outside their bounds in the linearisation, summed."""
        value = qp.C[rows] @ delta
        return float(np.maximum(np.maximum(qp.l[rows] - value, value - qp.u[rows]), 0.0).sum())

    @staticmethod
    def warm(warm: WarmStart, k: int) -> WarmStart:
        """A warm start of a QP for its form with ``k`` slacks (their bounds' multipliers 0)."""
        w_box = None if warm.w_box is None else np.concatenate([warm.w_box, np.zeros(k)])
        z = None if warm.z is None else np.concatenate([warm.z, np.zeros(k)])
        return WarmStart(z=z, y=warm.y, w=warm.w, w_box=w_box)

    def harden(self, result: QPResult, qp: QP, rows: np.ndarray) -> QPResult:
        """The softened QP's ``result`` in ``qp``'s terms: z = Δ, the same row multipliers; ``extras["slack"]``
        is the largest s_k of the softened ``rows`` (in their units), ``extras["clearance_slack"]`` the largest
        of the clearance rows among them [m], the most a clearance row of the step is short of its margin."""
        n = qp.n
        if result.z is None:
            return QPResult(qp, False, status=result.status, iterations=result.iterations, extras=dict(result.extras))
        s = np.maximum(result.z[n:], 0.0)
        clearance = np.isin(rows, self.rows)
        return QPResult(
            qp=qp,
            found=result.found,
            z=result.z[:n].copy(),
            y=result.y,
            w=result.w,
            w_box=None if result.w_box is None else result.w_box[:n].copy(),
            iterations=result.iterations,
            status=result.status,
            extras={**result.extras, "slack": float(np.max(s, initial=0.0)),
                    "clearance_slack": float(np.max(s[clearance], initial=0.0))},  # fmt: skip
        )


__all__ = ["SLACK_CURVATURE", "ClearanceLimit", "ClearanceSlack", "clearance_rows"]
