r"""A primal-dual interior-point method on the Riccati factors of a multiple-shooting QP (numba).

The QP is :class:`controllers.stage_qp.StageQP`'s (stage j holds :math:`u_j` and
:math:`x_{j+1}`, :math:`x_0 = 0`), optionally with its rows made *soft*: row
:math:`c = a^Tv` of stage j (:math:`v = (x_{j+1}, u_j)`, :math:`a = (C_{x,j,i}, C_{u,j,i})`)
gets one slack :math:`s \ge 0` of cost :math:`\rho s` and the inequalities

.. math::

    g_L = c + s - l \ge 0, \qquad g_U = u + s - c \ge 0, \qquad s \ge 0

(without softness s ≡ 0; a side whose bound is infinite is dropped; the torque box
:math:`l_b \le u_j \le u_b` is always hard). Each inequality k has a slack
:math:`t_k` and a multiplier :math:`\lambda_k \ge 0`; the states follow the controls
through the dynamics exactly, so the iterate is the controls (and the row slacks s).

**Newton step.** With :math:`D = \lambda/t` and :math:`e = \kappa/t - \lambda`
(:math:`\kappa` the complementarity target: 0 for Mehrotra's predictor,
:math:`\sigma\mu - \Delta\lambda^{aff}\Delta t^{aff}` for his corrector) and the primal
residuals :math:`r_p = g - t`, the step of s and the multipliers are eliminated row by
row: :math:`\Delta\lambda_U - \Delta\lambda_L = \gamma + \omega\,a^T\Delta v` with

.. math::

    D_{ss} = D_L + D_U + D_S,\quad
    \beta = -r_s + e_L + e_U + e_S - D_Lr_{pL} - D_Ur_{pU},\quad
    \omega = D_L + D_U - \frac{(D_L - D_U)^2}{D_{ss}} = \frac{4D_LD_U + D_S(D_L + D_U)}{D_{ss}},

    \gamma = e_U - e_L - D_Ur_{pU} + D_Lr_{pL} + \frac{(D_L - D_U)\beta}{D_{ss}},
    \qquad \Delta s = \frac{\beta - (D_L - D_U)a^T\Delta v}{D_{ss}}

(:math:`r_s = \rho - \lambda_L - \lambda_U - \lambda_S`; a hard row has
:math:`\omega = D_L + D_U` and :math:`\gamma = e_U - e_L - D_Ur_{pU} + D_Lr_{pL}`;
:math:`\omega \ge 0`, computed in the second form, free of cancellation when one weight is huge). The step of the controls is then the
LQ problem whose stage weights are the QP's plus :math:`\omega aa^T` (folded into
:math:`Q_j, M_j, R_j`, the box's into the diagonal of :math:`R_j`) and whose linear
terms are the Lagrangian's stage gradients plus :math:`a\gamma`: one Riccati
factorisation (:func:`controllers.riccati_kernels.factorize`) and two LQ solves
(predictor and corrector, :func:`controllers.riccati_kernels.lq_solve`) per
iteration, O(N) whatever the number of active constraints, as HPIPM does. The step
length is 0.995 of the largest that keeps t, s, λ positive, one length for all.

**Stop.** When the stationarity of the condensed variables (the reduced gradient of the
Lagrangian, by the adjoint pass), the primal residuals, the slacks' stationarity and
the largest relative complementarity :math:`\lambda t/(\max(1, \lambda)\max(1, t))` are
all at most ``tol``. Close to the solution the weights λ/t of the active inequalities
grow past 1e15 and rounding in the recursion can make a pivot indefinite; a tiny
regularisation of the controls' pivots is tried first; then (likewise at ``max_iter``)
the iterate of least complementarity among those whose stationarity and primal
residuals were at most ``accept`` is returned, as ``ACCEPTED``: a point within the
limits, optimal but for the complementarity it had reached (a point of the central path).
"""

from __future__ import annotations

import numba
import numpy as np

from .riccati_kernels import affine_rollout, factorize, lq_solve, reduced_gradient, row_values, stage_gradients
from .stage_ipm_steps import ACCEPTED, best_point, fold, keep_central, max_step

_jit = numba.njit(cache=True, nogil=True)

SOLVED, NOT_POSITIVE_DEFINITE, MAX_ITER, NOT_FINITE = 0, 1, 2, 3  # and ACCEPTED (4)
STEP_FRACTION = 0.995
REGULARIZATION = 1e-9  # cap of λ/t in the Newton matrix: the Riccati recursion stays positive definite


@_jit
def stage_ipm(A, B, Q, M, R, q, r, Cx, Cu, l, u, lb, ub, defects, soft, rho, mu0, tol, accept, max_iter, X, U, S, w):  # pragma: no cover - compiled
    r"""Solve the QP of the module docstring by Mehrotra's predictor-corrector method.

    Rows and bounds are numbered k = (j, i) for i < m (the rows) and (j, m + c) for the
    box of :math:`u_j[c]`; side 0 is the lower, side 1 the upper.

    Args:
        defects: The defects d (N, nx), or no rows for none: in the start's LQ solve and its states
            only (each Newton step keeps the dynamics they satisfy).
        soft: Soften the rows (ρ = ``rho``); otherwise s ≡ 0.
        mu0: The start's :math:`\lambda t` of each inequality.
        tol, accept, max_iter: The stopping test of the module docstring.
        X, U, S, w: Out: states (N, nx), controls (N, nu), slacks (N, m), and the
            multipliers :math:`\lambda_U - \lambda_L` of the rows then the box (N, m + nu).

    Returns:
        ``(status, iterations, residual)``: SOLVED, ACCEPTED, NOT_POSITIVE_DEFINITE,
        MAX_ITER or NOT_FINITE, and the largest residual of the stopping test at the end.
    """
    N, nx, nu = B.shape
    m = Cx.shape[1]
    p = m + nu
    lo, hi = np.empty((N, p)), np.empty((N, p))  # bounds of the rows, then of the box
    for j in range(N):
        for i in range(m):
            lo[j, i], hi[j, i] = l[j, i], u[j, i]
        for c in range(nu):
            lo[j, m + c], hi[j, m + c] = lb[j, c], ub[j, c]
    has = np.zeros((N, p, 2), dtype=np.bool_)
    is_soft = np.zeros((N, m), dtype=np.bool_)
    n_ineq = 0
    for j in range(N):
        for k in range(p):
            has[j, k, 0] = np.isfinite(lo[j, k])
            has[j, k, 1] = np.isfinite(hi[j, k])
            n_ineq += int(has[j, k, 0]) + int(has[j, k, 1])
            if soft and k < m and (has[j, k, 0] or has[j, k, 1]):
                is_soft[j, k] = True
                n_ineq += 1
    Qt, Mt, Rt = np.empty_like(Q), np.empty_like(M), np.empty_like(R)
    K, Lu = np.empty((N, nu, nx)), np.empty((N, nu, nu))
    kff = np.empty((N, nu))
    # The start: the unconstrained minimiser clipped to the box, t = max(g, 1), λ = mu0 / t;
    # a soft row's s its violation (plus mu0 / λ_S) and λ_S = ρ − λ_L − λ_U.
    Pbar = np.empty((defects.shape[0], nx, nx))
    if not factorize(A, B, Q, M, R, K, Lu, Pbar):
        return NOT_POSITIVE_DEFINITE, 0, np.inf
    lq_solve(A, B, K, Lu, q, r, N - 1, kff, X, U, M, Pbar, defects)
    for j in range(N):
        for c in range(nu):
            U[j, c] = min(max(U[j, c], lb[j, c]), ub[j, c])
    affine_rollout(A, B, U, defects, X)  # the states of the clipped controls, defects included
    val = np.empty((N, p))  # the rows' and controls' values
    if m:
        row_values(Cx, Cu, X, U, val[:, :m])
    for j in range(N):
        for c in range(nu):
            val[j, m + c] = U[j, c]
    t = np.ones((N, p, 2))
    lam = np.ones((N, p, 2))
    lam_s = np.full((N, m), mu0)
    for j in range(N):
        for i in range(m):
            S[j, i] = 0.0
            if is_soft[j, i]:
                viol = max(lo[j, i] - val[j, i], val[j, i] - hi[j, i], 0.0)
                S[j, i] = viol
        for k in range(p):
            s = S[j, k] if k < m else 0.0
            for side in range(2):
                if not has[j, k, side]:
                    t[j, k, side] = 0.0
                    lam[j, k, side] = 0.0
                    continue
                g = val[j, k] - lo[j, k] + s if side == 0 else hi[j, k] - val[j, k] + s
                t[j, k, side] = max(g, 1.0)
                lam[j, k, side] = mu0 / t[j, k, side]
            if k < m and is_soft[j, k]:  # the slack's stationarity holds at the start
                lam_s[j, k] = max(rho - lam[j, k, 0] - lam[j, k, 1], mu0)
                S[j, k] += mu0 / lam_s[j, k]
    gx, gu = np.empty((N, nx)), np.empty((N, nu))
    rp = np.zeros((N, p, 2))
    rs = np.zeros((N, m))
    D = np.zeros((N, p, 2))
    DS = np.zeros((N, m))
    omega = np.zeros((N, p))
    gamma = np.zeros((N, p))
    wg = np.zeros((N, p))  # multipliers plus γ: the Newton step's linear terms
    beta = np.zeros((N, m))
    kappa = np.zeros((N, p, 2))
    kappa_s = np.zeros((N, m))
    dX, dU = np.empty((N, nx)), np.empty((N, nu))
    dval = np.empty((N, p))
    dS = np.zeros((N, m))
    dt, dlam = np.zeros((N, p, 2)), np.zeros((N, p, 2))
    dlam_s = np.zeros((N, m))
    aff_dt, aff_dlam = np.zeros((N, p, 2)), np.zeros((N, p, 2))
    aff_dS, aff_dlam_s = np.zeros((N, m)), np.zeros((N, m))
    stat = np.empty((N, nu))
    zeros_p = np.zeros((N, p))
    residual = feasible = best = best_residual = np.inf
    bX, bU, bS, bw = np.empty_like(X), np.empty_like(U), np.empty_like(S), np.empty_like(w)
    for iteration in range(max_iter + 1):
        # Residuals and the stopping test.
        if m:
            row_values(Cx, Cu, X, U, val[:, :m])
        for j in range(N):
            for c in range(nu):
                val[j, m + c] = U[j, c]
        prim, comp, mu = 0.0, 0.0, 0.0
        for j in range(N):
            for k in range(p):
                s = S[j, k] if k < m else 0.0
                w[j, k] = lam[j, k, 1] - lam[j, k, 0]
                for side in range(2):
                    if not has[j, k, side]:
                        continue
                    g = val[j, k] - lo[j, k] + s if side == 0 else hi[j, k] - val[j, k] + s
                    rp[j, k, side] = g - t[j, k, side]
                    prim = max(prim, abs(rp[j, k, side]))
                    c_k = lam[j, k, side] * t[j, k, side]
                    comp = max(comp, c_k / (max(1.0, lam[j, k, side]) * max(1.0, t[j, k, side])))
                    mu += c_k
            for i in range(m):
                if is_soft[j, i]:
                    rs[j, i] = rho - lam[j, i, 0] - lam[j, i, 1] - lam_s[j, i]
                    prim = max(prim, abs(rs[j, i]))
                    c_k = lam_s[j, i] * S[j, i]
                    comp = max(comp, c_k / (max(1.0, lam_s[j, i]) * max(1.0, S[j, i])))
                    mu += c_k
        mu = mu / n_ineq if n_ineq else 0.0
        reduced_gradient(A, B, Q, M, R, q, r, Cx, Cu, X, U, w[:, :m], w[:, m:], stat)
        dual = np.max(np.abs(stat)) if N * nu else 0.0
        feasible = max(dual, prim)
        residual = max(feasible, comp)
        if not np.isfinite(residual):
            return NOT_FINITE, iteration, residual
        if residual <= tol:
            return SOLVED, iteration, residual
        if feasible <= accept and comp < best:  # the best point to stop at, should the method stall
            best, best_residual = comp, residual
            bX[:] = X
            bU[:] = U
            bS[:] = S
            bw[:] = w
        if iteration == max_iter:
            break
        # The Newton matrix: D = λ/t, ω of each row and bound, one factorisation.
        for j in range(N):
            for k in range(p):
                for side in range(2):
                    D[j, k, side] = lam[j, k, side] / t[j, k, side] if has[j, k, side] else 0.0
                if k < m and is_soft[j, k]:
                    DS[j, k] = lam_s[j, k] / S[j, k]
                    dss = D[j, k, 0] + D[j, k, 1] + DS[j, k]  # ω without cancellation:
                    omega[j, k] = (4.0 * D[j, k, 0] * D[j, k, 1] + DS[j, k] * (D[j, k, 0] + D[j, k, 1])) / dss
                else:
                    omega[j, k] = D[j, k, 0] + D[j, k, 1]
        fold(Q, M, R, Cx, Cu, omega[:, :m], omega[:, m:], Qt, Mt, Rt)
        reg = 0.0
        while not factorize(A, B, Qt, Mt, Rt, K, Lu, Pbar[:0]):
            # Rounding in the recursion under large weights: regularise the controls' pivots.
            step = REGULARIZATION if reg == 0.0 else 99.0 * reg
            if reg > 1e-2:
                return best_point(best, best_residual, bX, bU, bS, bw, X, U, S, w, NOT_POSITIVE_DEFINITE, iteration, residual)
            for j in range(N):
                for c in range(nu):
                    Rt[j, c, c] += step
            reg += step
        alpha = 1.0
        for corrector in range(2):
            # κ: 0 (predictor), σμ − Δλ_aff Δt_aff (corrector).
            if corrector:
                mu_aff, count = 0.0, 0
                for j in range(N):
                    for k in range(p):
                        for side in range(2):
                            if has[j, k, side]:
                                mu_aff += (lam[j, k, side] + alpha * aff_dlam[j, k, side]) * (t[j, k, side] + alpha * aff_dt[j, k, side])
                    for i in range(m):
                        if is_soft[j, i]:
                            mu_aff += (lam_s[j, i] + alpha * aff_dlam_s[j, i]) * (S[j, i] + alpha * aff_dS[j, i])
                sigma = (mu_aff / n_ineq / mu) ** 3 if mu > 0.0 else 0.0
                sigma = min(sigma, 1.0)
                for j in range(N):
                    for k in range(p):
                        for side in range(2):
                            kappa[j, k, side] = sigma * mu - aff_dlam[j, k, side] * aff_dt[j, k, side]
                    for i in range(m):
                        kappa_s[j, i] = sigma * mu - aff_dlam_s[j, i] * aff_dS[j, i]
            # γ of each row and bound, the LQ solve, then Δs, Δt, Δλ.
            for j in range(N):
                for k in range(p):
                    eL = kappa[j, k, 0] / t[j, k, 0] - lam[j, k, 0] if has[j, k, 0] else 0.0
                    eU = kappa[j, k, 1] / t[j, k, 1] - lam[j, k, 1] if has[j, k, 1] else 0.0
                    base = eU - eL - D[j, k, 1] * rp[j, k, 1] + D[j, k, 0] * rp[j, k, 0]
                    if k < m and is_soft[j, k]:
                        eS = kappa_s[j, k] / S[j, k] - lam_s[j, k]
                        beta[j, k] = -rs[j, k] + eL + eU + eS - D[j, k, 0] * rp[j, k, 0] - D[j, k, 1] * rp[j, k, 1]
                        dss = D[j, k, 0] + D[j, k, 1] + DS[j, k]
                        base += (D[j, k, 0] - D[j, k, 1]) * beta[j, k] / dss
                    gamma[j, k] = base
            for j in range(N):
                for k in range(p):
                    wg[j, k] = w[j, k] + gamma[j, k]
            stage_gradients(Q, M, R, q, r, Cx, Cu, X, U, wg[:, :m], wg[:, m:], gx, gu)
            lq_solve(A, B, K, Lu, gx, gu, N - 1, kff, dX, dU, Mt, Pbar, defects[:0])
            if m:
                row_values(Cx, Cu, dX, dU, dval[:, :m])
            for j in range(N):
                for c in range(nu):
                    dval[j, m + c] = dU[j, c]
            alpha = 1.0 / STEP_FRACTION if corrector else 1.0
            for j in range(N):
                for k in range(p):
                    d = dval[j, k]
                    ds = 0.0
                    if k < m and is_soft[j, k]:
                        dss = D[j, k, 0] + D[j, k, 1] + DS[j, k]
                        ds = (beta[j, k] - (D[j, k, 0] - D[j, k, 1]) * d) / dss
                        dS[j, k] = ds
                        dlam_s[j, k] = kappa_s[j, k] / S[j, k] - lam_s[j, k] - DS[j, k] * ds
                        alpha = max_step(S[j, k], ds, alpha)
                        alpha = max_step(lam_s[j, k], dlam_s[j, k], alpha)
                    for side in range(2):
                        if not has[j, k, side]:
                            continue
                        step_t = (d if side == 0 else -d) + ds + rp[j, k, side]
                        dt[j, k, side] = step_t
                        dlam[j, k, side] = kappa[j, k, side] / t[j, k, side] - lam[j, k, side] - D[j, k, side] * step_t
                        alpha = max_step(t[j, k, side], step_t, alpha)
                        alpha = max_step(lam[j, k, side], dlam[j, k, side], alpha)
            if not corrector:
                aff_dt[:] = dt
                aff_dlam[:] = dlam
                aff_dS[:] = dS
                aff_dlam_s[:] = dlam_s
        for j in range(N):  # the corrector's κ back to zero for the next predictor
            for k in range(p):
                kappa[j, k, 0] = kappa[j, k, 1] = 0.0
            for i in range(m):
                kappa_s[j, i] = 0.0
        alpha *= STEP_FRACTION
        for j in range(N):
            for a in range(nx):
                X[j, a] += alpha * dX[j, a]
            for c in range(nu):
                U[j, c] += alpha * dU[j, c]
            for k in range(p):
                for side in range(2):
                    if has[j, k, side]:
                        t[j, k, side] += alpha * dt[j, k, side]
                        lam[j, k, side] += alpha * dlam[j, k, side]
            for i in range(m):
                if is_soft[j, i]:
                    S[j, i] += alpha * dS[j, i]
                    lam_s[j, i] += alpha * dlam_s[j, i]
        keep_central(has, is_soft, t, lam, S, lam_s, n_ineq)
    return best_point(best, best_residual, bX, bU, bS, bw, X, U, S, w, MAX_ITER, max_iter, residual)


__all__ = ["ACCEPTED", "MAX_ITER", "NOT_FINITE", "NOT_POSITIVE_DEFINITE", "SOLVED", "stage_ipm"]
