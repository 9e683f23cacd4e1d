r"""The SQP (or RTI) iteration of one horizon: the body of :meth:`NMPC.solve` (see :mod:`controllers.nmpc`).

:class:`SQP` is the part of :class:`~controllers.nmpc.NMPC` that solves a horizon from a
measured state: QPs by the backend, the ℓ1-merit line search, the convergence tests,
the elastic retry of an infeasible QP, the clearance rows' exact-penalty slacks
(:class:`~controllers.clearance.ClearanceSlack`) and the RTI's next linearisation point. It reads
the controller's ``problem``, ``solver``, ``stage_solver``, ``elastic``, ``qp_times``,
``stage_qp_times`` and settings.
"""

from __future__ import annotations

import math
import time

import numpy as np

from brachio.exceptions import ParamsError, SolveFailed

from . import kernels, shooting
from .budget import CLOCKS, Deadline
from .clearance import ClearanceSlack, clearance_rows
from .knots import HorizonData
from .plan import KKT, Plan, kkt_at, shift_controls
from .qp import QP, QPResult
from .solvers import WarmStart

_EMPTY = np.zeros(0)
_NO_ROWS = np.zeros(0, dtype=np.int64)


class SQP:
    """The horizon solve of the NMPC (a base of :class:`~controllers.nmpc.NMPC`)."""

    def solve(
        self,
        x0: np.ndarray,
        us: np.ndarray | None = None,
        w: np.ndarray | None = None,
        w_box: np.ndarray | None = None,
        prepared: HorizonData | None = None,
        deadline: Deadline | None = None,
        final_check: bool = True,
    ) -> Plan:
        """Solve the horizon from ``x0`` by SQP (or one RTI step).

        The RTI step: linearise at ``prepared`` embedded at ``x0``
        (:meth:`HorizonProblem.embed`) or, without it, at the rollout of ``us`` from
        ``x0``; solve one QP; take the full step. Then integrate the new plan from
        ``x0`` for one control interval (s knots, the plan's first states) and, with its
        derivatives, on from the state it reaches under the plan shifted by s
        (:func:`shift_controls`): that rollout gives the plan's remaining states and is
        the next call's linearisation point (``Plan.prepared``). Both are one rollout of
        N + s knots (:meth:`_plan_and_next_point`), as many as without the preparation
        (N with derivatives, then N for the plan's cost), less N − s.

        On the sparse path (``settings.structure == "sparse"``) the linearisation point is
        multiple-shooting nodes (:mod:`controllers.shooting`): in RTI, ``prepared`` is the
        last plan's nodes shifted, restarted at ``x0`` exactly; the QP's step moves the
        nodes and the controls, and the next point is the new nodes shifted. SQP starts at
        the rollout of ``us`` and line-searches the nodes' step, then the same controls'
        rollout, on the ℓ1 merit with the defects.

        Args:
            x0: Measured state (θ, θ̇) [rad, rad/s], shape (nx,).
            us: Initial guess of the torques (N, nu) [N·m]; zeros when None.
            w, w_box: Initial guesses of the multipliers (rows of C, bounds) for the
                first QP; None (the default) solves it cold.
            prepared: RTI only: a linearisation point with derivatives over the
                horizon (the previous call's ``Plan.prepared``); its controls are the
                guess, and ``us`` is ignored.
            deadline: When to stop (:class:`~brachio.controllers.budget.Deadline`); None
                for no time limit.
            final_check: False: once ``max_iterations`` QPs are solved, the last step's
                rollout is integrated without derivatives and not linearised again for the
                convergence test, which only its status would use: the same torques (the states to
                rounding: the plain rollout's arithmetic is not the derivative one's), status
                ``max_iter`` (a 1-iteration call saves one rollout's derivatives and one
                linearisation, ``docs/line.md`` fourth session).

        Returns:
            The :class:`Plan`.

        Raises:
            SolveFailed: A QP was not solved, or a number was not finite; carries the
                QP and its result.
        """
        settings, problem = self._settings, self.problem
        sparse = settings.structure == "sparse"
        solver = self.stage_solver if sparse else self.solver
        qp_times = self.stage_qp_times if sparse else self.qp_times
        N, nu = problem.horizon, problem.nu
        x0 = np.asarray(x0, dtype=float).reshape(-1)
        if x0.shape != (self._robot.nq + self._robot.nv,):
            raise ParamsError("x0", x0.tolist(), f"must have {self._robot.nq + self._robot.nv} entries")
        if not kernels.all_finite(x0.reshape(1, -1), _EMPTY):  # 2-D: the one signature called from Python
            raise SolveFailed(f"x0 = {x0.tolist()} is not finite")
        lo, hi = problem.control_bounds()
        rti = settings.mode == "rti"
        if rti and prepared is not None and prepared.us.shape == (N, nu) and prepared.A is not None:
            # The sparse path's nodes are free: the first step restarts at x0, exactly.
            data = shooting.restarted(problem, prepared, x0) if sparse else problem.embed(prepared, x0)
            us = data.us
        else:
            us = np.zeros((N, nu)) if us is None else np.minimum(np.maximum(np.asarray(us, dtype=float).reshape(N, nu), lo), hi)
            # The first linearisation needs the derivatives: integrate with them at once.
            data = problem.rollout(x0, us, derivatives=True)
        # The condensed path's first QP brings the point's cost (HorizonProblem.linearize); the sparse one's does not.
        cost = problem.cost(data) if sparse else math.nan
        if sparse and not math.isfinite(cost):
            raise SolveFailed(f"the rollout from x0 = {x0.tolist()} is not finite")
        mu = 0.0
        status = "max_iter"
        kkt = KKT()
        result: QPResult | None = None
        next_point = None
        soft_qps, slack = 0, 0.0
        iterations = 0  # QPs solved
        rows = _NO_ROWS if sparse else clearance_rows(problem.layout())
        softener = ClearanceSlack(rows, settings.soft_penalty) if rows.size else None
        while True:
            # Convergence test before another QP: the NLP's KKT residuals at the new
            # iterate (its exact gradient and constraint Jacobian, those of the QP
            # there) with the last QP's multipliers. When they hold, that QP would only
            # confirm Δ ≈ 0. After the first QP the test mostly fails (the shifted
            # plan is off by the new state: 78 and 98 % of the calls of paper-1 and
            # paper-2 take a second QP), so it is made on the QP that is needed then
            # anyway; after later QPs it mostly holds, and is made first by one
            # compiled call (HorizonProblem.kkt_residuals, the same numbers), the QP
            # built only when it fails.
            qp = None
            if not final_check and iterations >= settings.max_iterations and iterations > 0:
                break  # status "max_iter": the test would only set the status (final_check)
            if iterations >= 2 and not rti:
                if sparse:  # the multiple-shooting QP costs O(N): the test is made on it
                    qp = problem.linearize_stages(data)
                    kkt = kkt_at(qp, data.violation, w, w_box)
                else:
                    kkt = KKT(*problem.kkt_residuals(data, w, w_box))
                if kkt.ok(settings.tolerance):
                    status = "converged"
                    break
            if qp is None:
                qp = problem.linearize_stages(data) if sparse else problem.linearize(data)
            if iterations == 0 and not sparse:
                cost = data.cost
                if not math.isfinite(cost):
                    raise SolveFailed(f"the rollout from x0 = {x0.tolist()} is not finite")
            if not qp.finite():
                raise SolveFailed("the linearised QP is not finite", qp=qp)
            violation = data.violation
            if iterations == 1 and not rti:
                kkt = kkt_at(qp, violation, w, w_box)
                if kkt.ok(settings.tolerance):
                    status = "converged"
                    break
            if iterations >= settings.max_iterations:
                break
            # Only the first QP of a call takes the given dual guess: between SQP
            # iterations the cold start (ProxSuite's box and its own initial guess) took
            # fewer iterations than the last multipliers (3.9 against 4.5 on the paper run).
            # The sparse path's exact active set takes the last multipliers as its start.
            # Even an untimed call (the first) starts no QP that could never fit in a budget.
            if deadline is not None and not qp_times.fits(qp.n, qp.n_in, deadline, settings.budget):
                if iterations == 0:
                    raise SolveFailed(f"time budget of {deadline.budget * 1e3:.3g} ms spent before the first QP", qp=qp)
                status = "time_budget"
                break
            # The condensed QPs are timed in wall time (never shorter than CPU time; the first of a size
            # is charged at most the budget's clock since the call began, QPTimes.record); the sparse
            # ones on the budget's clock: at N >= 200 one solve stretched past the budget by
            # the machine's load refused its size for the rest of a run (docs/sparse.md).
            clock = CLOCKS[settings.budget_clock] if sparse else time.perf_counter
            qp_start = clock()
            # With clearance rows, a point inside a margin or past a bound can make the QP infeasible: the
            # rows it violates get exact-penalty slacks then (controllers/clearance.py); else the QP is the hard one.
            soft_rows = _NO_ROWS if softener is None else softener.violated(violation)
            soften = soft_rows.size > 0
            solved = softener.soften(qp, soft_rows) if soften else qp
            if iterations == 0 and (w is not None or w_box is not None):
                warm = WarmStart(w=w, w_box=w_box)
                result = solver.solve(solved, softener.warm(warm, soft_rows.size) if soften else warm)
            elif sparse and w is not None:  # the last QP's active set, the Riccati active set's guess (not its solution's)
                result = solver.solve(solved, WarmStart(w=w, w_box=w_box))
            else:
                result = solver.solve(solved)
            short = 0.0  # the largest slack the step keeps on a softened row [m or rad]
            if soften:
                result = softener.harden(result, qp, soft_rows)
                short = result.extras.get("slack", 0.0)
                if short > settings.qp_eps_abs:
                    soft_qps += 1
                    slack = max(slack, short)
            if deadline is not None and math.isfinite(deadline.budget):
                qp_times.record(qp.n, qp.n_in, clock() - qp_start, deadline)
            iterations += 1
            elastic = not result.found and settings.soft_limits and qp.n_in and not sparse
            if elastic:
                result = self._soft_solve(qp, result, deadline)  # elastic mode
            if elastic or (sparse and result.extras.get("soft")):  # the sparse solver's is its own
                soft_qps += 1
                slack = max(slack, float(np.max(result.extras.get("slack", _EMPTY), initial=0.0)))
            if not result.found:
                raise SolveFailed(f"QP not solved: {result.status}", qp=qp, result=result)
            w, w_box = result.w, result.w_box
            kkt = kkt_at(qp, violation, w, w_box)
            if not rti and kkt.ok(settings.tolerance):
                status = "converged"
                break
            delta = result.z
            dX = None
            if sparse:  # the nodes' step: the solver's states, or the dynamics' rollout of z
                dX = result.states if getattr(result, "states", None) is not None else qp.trajectory(delta)[0]
            if rti:
                us = kernels.clipped_step(us, delta, 1.0, lo, hi)
                if sparse:  # the plan is the stepped nodes; the next point, those shifted
                    data = shooting.stepped(problem, data, dX, 1.0, us)
                    next_point = shooting.shifted(problem, data, settings.shift)
                else:
                    data, next_point = self._plan_and_next_point(x0, us)
                cost = problem.cost(data)
                status = "rti"
                break
            # Line search on the ℓ1 merit function (with the defects' ℓ1 norm on the sparse
            # path, their multipliers in μ). The full step, usually accepted, is integrated
            # with its derivatives, ready for the next linearisation.
            v1 = kernels.total_and_largest(violation)[0]
            largest = kernels.total_and_largest(w)[1] if w is not None else 0.0
            if sparse:
                v1 += float(np.sum(np.abs(qp.d))) if qp.d is not None else 0.0
                largest = max(largest, qp.largest_costate(dX, delta, w))
            mu = max(mu, 1.1 * largest + 1e-6)
            merit = cost + mu * v1
            # The step removes the linearised violation, but for what the clearance slack leaves.
            left = 0.0 if short <= settings.qp_eps_abs else softener.shortfall(qp, soft_rows, delta)
            slope = (qp.gradient_dot(dX, delta) if sparse else float(qp.g.dot(delta))) - mu * (v1 - left)  # .dot: half the cost of @ on a short vector
            alpha = 1.0
            out_of_time = False
            while True:
                trial_us = kernels.clipped_step(us, delta, alpha, lo, hi)
                bar = merit + settings.armijo * alpha * slope + 1e-12 * max(1.0, abs(merit))
                # The sparse path tries the nodes' step, then the same controls with the gaps
                # closed (their rollout, no defects): far from a solution a long step leaves
                # defects whose penalty rejects it (docs/sparse.md), near one it is taken.
                for closed in (False, True) if sparse else (True,):
                    if closed:
                        last = not final_check and iterations >= settings.max_iterations
                        trial = problem.rollout(x0, trial_us, derivatives=(alpha == 1.0 and not last) or sparse)
                    else:
                        trial = shooting.stepped(problem, data, dX, alpha, trial_us)
                    trial_cost, trial_violation = problem.cost_and_violation(trial, data.free_rows)
                    if not closed:
                        trial_violation += float(np.sum(np.abs(trial.defects)))
                    accepted = trial_cost + mu * trial_violation <= bar
                    if accepted:
                        break
                if accepted:
                    break
                alpha *= 0.5
                if alpha < settings.min_step:
                    break
                if deadline is not None and deadline.expired():
                    out_of_time = True
                    break
            if out_of_time:
                status = "time_budget"  # out of time in the line search: keep the last iterate
                break
            if not math.isfinite(trial_cost):
                raise SolveFailed("a line-search trial is not finite", qp=qp, result=result)
            us, data, cost = trial_us, trial, trial_cost
            if alpha < settings.min_step:
                status = "stalled"
                break
        # No copies: the rollout, the controls and the multipliers are this call's own.
        return Plan(
            xs=data.xs,
            us=us,
            X=data.X,
            cost=float(cost),
            kkt=kkt,
            status=status,
            iterations=iterations,
            qp_status=result.status if result is not None else "",
            w=w,
            w_box=w_box,
            prepared=next_point,
            soft_qps=soft_qps,
            slack=slack,
        )


    def _soft_solve(self, qp: QP, hard: QPResult, deadline: Deadline | None) -> QPResult:
        """The elastic form of ``qp`` solved (:mod:`brachio.controllers.soft`), if there is time for it."""
        n, m = qp.n + qp.n_in, 2 * qp.n_in
        if deadline is not None and not self.qp_times.fits(n, m, deadline, self._settings.budget):
            return hard
        start = time.perf_counter()
        result = self.elastic.solve(qp)
        if deadline is not None and math.isfinite(deadline.budget):
            self.qp_times.record(n, m, time.perf_counter() - start, deadline)
        return result

    def _plan_and_next_point(self, x0: np.ndarray, us: np.ndarray) -> tuple[HorizonData, HorizonData | None]:
        """The RTI plan's rollout from ``x0``, and the next call's linearisation point (see :meth:`solve`).

        Both come from one rollout with derivatives of N + s knots from ``x0``, under the
        plan followed by its last control repeated s times: its first N knots are the
        plan's, and its knots s..N+s are the rollout of the shifted plan
        (:func:`shift_controls`) from the state the plan reaches after s knots, the next
        point. Views of the one rollout, no copies.
        """
        problem = self.problem
        N = problem.horizon
        s = self._settings.shift
        if s >= N:
            return problem.rollout(x0, us), None
        full = problem.rollout(x0, np.concatenate([us, np.repeat(us[-1:], s, axis=0)]), derivatives=True)
        plan = HorizonData(x0=full.x0, us=us, xs=full.xs[: N + 1], X=full.X[:N], Xdot=full.Xdot[:N])
        next_point = HorizonData(
            x0=full.xs[s].copy(), us=full.us[s:], xs=full.xs[s:], X=full.X[s:], Xdot=full.Xdot[s:],
            J=full.J[s:], dXdot_dq=full.dXdot_dq[s:], A=full.A[s:], B=full.B[s:],
        )  # fmt: skip
        return plan, next_point


__all__ = ["SQP"]
