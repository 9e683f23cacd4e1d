r"""Soft state limits: the ℓ1 exact-penalty (elastic) form of a horizon QP, and the start check.

The horizon's QP (:meth:`HorizonProblem.linearize`) bounds the joint angles and speeds
at every knot by rows :math:`l \le C\Delta \le u` and the torques by the box
:math:`l_b \le \Delta \le u_b`. When the state is outside its limits, or moving so
fast that the torque cannot keep it inside within the horizon, no Δ satisfies the
rows: the QP is infeasible. ProxSuite's closest-feasible search on such a QP ran for
minutes, and the call still failed.

**The elastic QP.** As the standard NMPC tools do (acados' slacks, SNOPT's elastic
mode), each row i of C gets one slack :math:`s_i \ge 0` and an exact ℓ1 penalty:

.. math::

    \min_{\Delta, s}\ \tfrac12\Delta^TH\Delta + g^T\Delta + \rho\,\mathbf 1^Ts
    \quad\text{s.t.}\quad l - s \le C\Delta \le u + s,\quad s \ge 0,\quad
    l_b \le \Delta \le u_b .

It is always feasible (Δ in the box, s large enough), the torque box stays hard, and
it is *exact*: whenever the hard QP is feasible and its multipliers satisfy
:math:`\|w\|_\infty < \rho`, both have the same solution with s = 0. Its multipliers
of the rows are bounded by ρ, so the SQP's ℓ1 merit penalty
(:mod:`brachio.controllers.nmpc`, :math:`\mu \ge 1.1\|w\|_\infty`) stays finite.

**When.** The NMPC solves the hard QP first and this one only when the hard QP is not
solved (*elastic mode*): a feasible horizon gives the paper's numbers bit for bit, at
its speed, and the hard QP's solver is told not to search for a closest-feasible point
(it then reports infeasibility in a few iterations). ``docs/hostile-inputs.md`` argues
the choice.

**A start that cannot be meaningful** — an angle outside its limits by more than a
full turn (2π), which no swing can bring back within a horizon and which is almost
surely a unit error — is refused by :func:`check_start` with a clear error; any other
start outside the limits is steered back, its violation recorded.
"""

from __future__ import annotations

import math

import numpy as np

from brachio.exceptions import ParamsError

from .qp import QP, QPResult
from .solvers import ProxSuiteSolver

QP_ITERATION_LIMITS = (100, 50)
"""ProxSuite's outer and inner iteration limits (``max_iter``, ``max_iter_in``; its own
defaults are 1000 and 1500) for the hard and the elastic QP under soft limits. The
hard QPs of the paper and reach runs take at most 165 inner iterations in all; an
infeasible or degenerate one had run the defaults out, for up to 29 s."""

DEFAULT_PENALTY = 1e4
"""ρ [cost per rad or rad/s of violation]: far above the paper's multipliers (below 10)."""


def elastic_qp(qp: QP, penalty: float) -> tuple[QP, np.ndarray, np.ndarray]:
    r"""The elastic form of ``qp`` (module docstring), in the variables :math:`(\Delta, s)`.

    Returns:
        ``(soft, lower_rows, upper_rows)``: the QP of n + m variables, and the indices
        of the rows of ``qp.C`` with a finite lower and a finite upper bound, which
        are its rows in that order.
    """
    n, m = qp.n, qp.n_in
    C = qp.C if qp.C is not None else np.zeros((0, n))
    lower_rows = np.flatnonzero(np.isfinite(qp.l)) if m else np.zeros(0, dtype=int)
    upper_rows = np.flatnonzero(np.isfinite(qp.u)) if m else np.zeros(0, dtype=int)
    H = np.zeros((n + m, n + m))
    H[:n, :n] = qp.H
    g = np.concatenate([qp.g, np.full(m, float(penalty))])
    identity = np.eye(m)
    rows = np.vstack(
        [
            np.hstack([C[lower_rows], identity[lower_rows]]),  # C Δ + s ≥ l
            np.hstack([C[upper_rows], -identity[upper_rows]]),  # C Δ − s ≤ u
        ]
    )
    low = np.concatenate([qp.l[lower_rows], np.full(upper_rows.size, -np.inf)]) if m else np.zeros(0)
    up = np.concatenate([np.full(lower_rows.size, np.inf), qp.u[upper_rows]]) if m else np.zeros(0)
    lb = np.concatenate([np.full(n, -np.inf) if qp.lb is None else qp.lb, np.zeros(m)])
    ub = np.concatenate([np.full(n, np.inf) if qp.ub is None else qp.ub, np.full(m, np.inf)])
    return QP(H, g, rows, low, up, lb, ub), lower_rows, upper_rows


class ElasticSolver:
    """Solves a QP's elastic form and reports the result in the original QP's terms.

    Args:
        penalty: ρ of the module docstring.
        eps_abs: The QP tolerance.

    Attributes:
        solver: Its own :class:`~controllers.solvers.proxsuite.ProxSuiteSolver` (the elastic H is only semidefinite, so
            every elastic QP goes to ProxSuite).
    """

    def __init__(self, penalty: float = DEFAULT_PENALTY, eps_abs: float = 1e-9) -> None:
        if not (isinstance(penalty, (int, float)) and math.isfinite(penalty) and penalty > 0):
            raise ParamsError("soft_penalty", penalty, "must be a positive, finite number")
        self.penalty = float(penalty)
        self.solver = ProxSuiteSolver(eps_abs=eps_abs, infeasibility_solving=False)
        self.solver.max_iter, self.solver.max_iter_in = QP_ITERATION_LIMITS

    def solve(self, qp: QP) -> QPResult:
        r"""Solve the elastic form of ``qp``; the result's z is Δ and its multipliers those of ``qp``'s rows.

        The multiplier of row i is the sum of its two elastic rows' multipliers;
        ``extras["slack"]`` holds s, ``extras["soft"]`` is True.
        """
        n, m = qp.n, qp.n_in
        soft, lower_rows, upper_rows = elastic_qp(qp, self.penalty)
        result = self.solver.solve(soft)
        if result.z is None or result.w is None:
            return QPResult(qp, False, status=result.status, extras={"soft": True})
        w = np.zeros(m)
        np.add.at(w, lower_rows, result.w[: lower_rows.size])
        np.add.at(w, upper_rows, result.w[lower_rows.size :])
        slack = np.maximum(result.z[n:], 0.0)
        return QPResult(
            qp=qp,
            found=result.found,
            z=result.z[:n].copy(),
            y=result.y,
            w=w,
            w_box=None if result.w_box is None or qp.lb is None and qp.ub is None else result.w_box[:n].copy(),
            iterations=result.iterations,
            status=result.status,
            extras={**result.extras, "soft": True, "slack": slack},
        )


def check_start(x0: np.ndarray, q_lower: np.ndarray, q_upper: np.ndarray) -> None:
    """Refuse a start whose angle is outside its limits by more than a full turn (2π).

    Raises:
        ParamsError: Naming the coordinate (``x0[i]``), its value and its limits.
    """
    nq = q_lower.shape[0]
    q = np.asarray(x0, dtype=float)[:nq]
    for i in range(nq):
        excess = max(q_lower[i] - q[i], q[i] - q_upper[i], 0.0)
        if excess > 2.0 * math.pi:
            raise ParamsError(
                f"x0[{i}]",
                float(q[i]),
                f"θ{i + 1} is outside its limits [{q_lower[i]:.6g}, {q_upper[i]:.6g}] [rad] by more than a "
                "full turn (2π): no swing brings it back; is it in degrees?",
            )


__all__ = ["DEFAULT_PENALTY", "QP_ITERATION_LIMITS", "ElasticSolver", "check_start", "elastic_qp"]
