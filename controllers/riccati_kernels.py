r"""Compiled kernels (numba) of the multiple-shooting QP: Riccati factorisation, LQ solves, gradients, active set.

The arrays are those of :class:`controllers.stage_qp.StageQP` (see there for the
problem): stage j = 0..N−1 holds the control :math:`u_j` and the state
:math:`x_{j+1}` it leads to, :math:`x_0 = 0` (the QP is in the step from a rollout).
A trajectory is a pair ``X`` (N, nx), the states :math:`x_1..x_N`, and ``U`` (N, nu).

The Riccati recursion of the LQ problem, backward from :math:`P_N = 0`:

.. math::

    \bar P = Q_j + P_{j+1}, \quad
    H_{uu} = B_j^T\bar PB_j + M_jB_j + B_j^TM_j^T + R_j, \quad
    H_{ux} = (\bar PB_j + M_j^T)^TA_j,

    K_j = -H_{uu}^{-1}H_{ux}, \qquad P_j = A_j^T\bar PA_j + H_{ux}^TK_j .

Every :math:`H_{uu}` is positive definite exactly when the condensed Hessian is (they
are its block pivots), so a failed Cholesky factor of one is the condensed
method's "not positive definite". With the factors kept, the LQ problem with any
linear terms :math:`(\tilde q_j, \tilde r_j)` is solved by two vector passes
(:func:`lq_solve`, about 130 flops a stage at nx = 6, nu = 2), which is what the
dual active-set method of :func:`controllers.stage_active_set.stage_active_set` needs
for each constraint it adds.
"""

from __future__ import annotations

import numba
import numpy as np

from .kernels import transposed_product
from .solvers.active_set import backward, cholesky, forward

_jit = numba.njit(cache=True, nogil=True)


@_jit
def factorize(A, B, Q, M, R, K, Lu, Pbar):  # pragma: no cover - compiled
    r"""The Riccati recursion of the module docstring: feedbacks K (N, nu, nx), Cholesky factors of :math:`H_{uu}` in Lu (N, nu, nu).

    With ``Pbar`` of N rows, :math:`\bar P_j` is kept there (N, nx, nx), for the
    defects of :func:`lq_solve`; with none, not.

    Returns:
        True, or False when an :math:`H_{uu}` is not positive definite (or not finite).
    """
    N, nx, nu = B.shape
    P = np.zeros((nx, nx))
    Pb = np.empty((nx, nx))
    F = np.empty((nx, nu))
    Huu = np.empty((nu, nu))
    Hux = np.empty((nu, nx))
    AP = np.empty((nx, nx))
    col = np.empty(nu)
    keep = Pbar.shape[0] == N
    for j in range(N - 1, -1, -1):
        for a in range(nx):
            for b in range(nx):
                Pb[a, b] = Q[j, a, b] + P[a, b]
                if keep:
                    Pbar[j, a, b] = Pb[a, b]
        for a in range(nx):  # F = P̄B + Mᵀ
            for c in range(nu):
                s = M[j, c, a]
                for b in range(nx):
                    s += Pb[a, b] * B[j, b, c]
                F[a, c] = s
        for c in range(nu):
            for d in range(nu):  # Huu = BᵀF + R + (MB)ᵀ, with BᵀF = BᵀP̄B + BᵀMᵀ
                s = R[j, c, d]
                for a in range(nx):
                    s += B[j, a, c] * F[a, d] + B[j, a, d] * M[j, c, a]
                Huu[c, d] = s
            for b in range(nx):  # Hux = FᵀA
                s = 0.0
                for a in range(nx):
                    s += F[a, c] * A[j, a, b]
                Hux[c, b] = s
        for c in range(nu):  # symmetric up to rounding: take its mean
            for d in range(c):
                Huu[c, d] = Huu[d, c] = 0.5 * (Huu[c, d] + Huu[d, c])
        if not cholesky(Huu, Lu[j]):
            return False
        for b in range(nx):  # K = −Huu⁻¹Hux, column by column
            for c in range(nu):
                col[c] = -Hux[c, b]
            forward(Lu[j], col, col)
            backward(Lu[j], col, col)
            for c in range(nu):
                K[j, c, b] = col[c]
        if j:
            transposed_product(A[j], Pb, AP)  # P = AᵀP̄A + HuxᵀK
            for a in range(nx):
                for b in range(a + 1):
                    s = 0.0
                    for d in range(nx):
                        s += AP[a, d] * A[j, d, b]
                    for c in range(nu):
                        s += Hux[c, a] * K[j, c, b]
                    t = 0.0
                    for d in range(nx):
                        t += AP[b, d] * A[j, d, a]
                    for c in range(nu):
                        t += Hux[c, b] * K[j, c, a]
                    P[a, b] = P[b, a] = 0.5 * (s + t)
    return True


@_jit
def lq_solve(A, B, K, Lu, qt, rt, last, kff, X, U, M, Pbar, d):  # pragma: no cover - compiled
    r"""The LQ problem with the factored quadratic part and linear terms :math:`(\tilde q_j, \tilde r_j)`, into X, U.

    Backward, from :math:`p_{last+1} = 0` (the linear terms of the later stages must be
    zero): :math:`\bar p = \tilde q_j + p_{j+1}`, :math:`h_u = B_j^T\bar p + \tilde r_j`,
    :math:`k_j = -H_{uu}^{-1}h_u`, :math:`p_j = A_j^T\bar p + K_j^Th_u`; forward from
    :math:`x_0 = 0`: :math:`u_j = K_jx_j + k_j`, :math:`x_{j+1} = A_jx_j + B_ju_j`. In
    the condensed variables this is :math:`z = -H^{-1}\tilde g` with
    :math:`\tilde g = \sum_j S_{j+1}^T\tilde q_j + \tilde r_j`. ``kff`` (N, nu) is work.

    With defects ``d`` of N rows (``last`` = N − 1, ``Pbar`` from :func:`factorize`, M
    the cross blocks), the dynamics are :math:`x_{j+1} = A_jx_j + B_ju_j + d_j`: the
    affine term enters once, :math:`\bar p \mathrel{+}= \bar P_jd_j`,
    :math:`h_u \mathrel{+}= M_jd_j`, and the forward pass adds :math:`d_j`; the pass stays
    closed-loop (:math:`u_j = K_jx_j + k_j`), so no open-loop response of the defects is
    formed. With none (no rows), the arrays M, Pbar are not read.
    """
    N, nx, nu = B.shape
    affine = d.shape[0] == N
    p = np.zeros(nx)
    pb = np.empty(nx)
    hu = np.empty(nu)
    for j in range(N - 1, last, -1):
        for c in range(nu):
            kff[j, c] = 0.0
    for j in range(last, -1, -1):
        for a in range(nx):
            s = qt[j, a] + p[a]
            if affine:
                for b in range(nx):
                    s += Pbar[j, a, b] * d[j, b]
            pb[a] = s
        for c in range(nu):
            s = rt[j, c]
            for a in range(nx):
                s += B[j, a, c] * pb[a]
            if affine:
                for a in range(nx):
                    s += M[j, c, a] * d[j, a]
            hu[c] = s
            kff[j, c] = -s
        forward(Lu[j], kff[j], kff[j])
        backward(Lu[j], kff[j], kff[j])
        if j:
            costate(A, K, j, pb, hu, p)
    closed_loop(A, B, K, kff, True, d, X, U)


@numba.njit(cache=True, nogil=True, inline="always")
def costate(A, K, j, pb, hu, p):  # pragma: no cover - compiled
    r"""The backward pass's costate :math:`p_j = A_j^T\bar p + K_j^Th_u`, into p (inlined where it is called)."""
    for b in range(A.shape[2]):
        s = 0.0
        for a in range(A.shape[1]):
            s += A[j, a, b] * pb[a]
        for c in range(K.shape[1]):
            s += K[j, c, b] * hu[c]
        p[b] = s


@_jit
def closed_loop(A, B, K, kff, feedback, d, X, U):  # pragma: no cover - compiled
    r"""From :math:`x_0 = 0`: :math:`u_j = k_j + K_jx_j` (without ``feedback``, :math:`u_j = k_j`), :math:`x_{j+1} = A_jx_j + B_ju_j + d_j`, into X, U.

    ``kff`` may be U itself. ``d`` (N, nx) is the dynamics' affine term (the defects of
    a multiple-shooting QP); with no rows it is zero.
    """
    N, nx, nu = B.shape
    affine = d.shape[0] == N
    x = np.zeros(nx)
    for j in range(N):
        for c in range(nu):
            s = kff[j, c]
            if feedback:
                for b in range(nx):
                    s += K[j, c, b] * x[b]
            U[j, c] = s
        for a in range(nx):
            s = 0.0
            for b in range(nx):
                s += A[j, a, b] * x[b]
            for c in range(nu):
                s += B[j, a, c] * U[j, c]
            if affine:
                s += d[j, a]
            X[j, a] = s
        for a in range(nx):
            x[a] = X[j, a]


@_jit
def linear_rollout(A, B, U, X):  # pragma: no cover - compiled
    r"""The states of the controls U under :math:`x_0 = 0`, :math:`x_{j+1} = A_jx_j + B_ju_j`, into X: :math:`X = Sz`."""
    closed_loop(A, B, np.zeros((0, 0, 0)), U, False, np.zeros((0, 0)), X, U)


@_jit
def affine_rollout(A, B, U, d, X):  # pragma: no cover - compiled
    r"""The states of the controls U under :math:`x_0 = 0`, :math:`x_{j+1} = A_jx_j + B_ju_j + d_j`, into X: :math:`X = Sz + s`."""
    closed_loop(A, B, np.zeros((0, 0, 0)), U, False, d, X, U)


@_jit
def stage_gradients(Q, M, R, q, r, Cx, Cu, X, U, w, w_box, gx, gu):  # pragma: no cover - compiled
    r"""The stage gradients at the trajectory (X, U), into gx (N, nx) and gu (N, nu):
    :math:`g_{x,j} = Q_jx_{j+1} + M_j^Tu_j + q_j + C_{x,j}^Tw_j`,
    :math:`g_{u,j} = R_ju_j + M_jx_{j+1} + r_j + C_{u,j}^Tw_j + w_{b,j}`.
    ``w`` (N, m) or ``w_box`` (N, nu) with no rows count as zero.
    """
    N, nx, nu = gx.shape[0], gx.shape[1], gu.shape[1]
    m = Cx.shape[1]
    rows = w.shape[0] == N
    box = w_box.shape[0] == N
    for j in range(N):
        for a in range(nx):
            s = q[j, a]
            for b in range(nx):
                s += Q[j, a, b] * X[j, b]
            for c in range(nu):
                s += M[j, c, a] * U[j, c]
            if rows:
                for i in range(m):
                    s += Cx[j, i, a] * w[j, i]
            gx[j, a] = s
        for c in range(nu):
            s = r[j, c]
            for d in range(nu):
                s += R[j, c, d] * U[j, d]
            for b in range(nx):
                s += M[j, c, b] * X[j, b]
            if rows:
                for i in range(m):
                    s += Cu[j, i, c] * w[j, i]
            if box:
                s += w_box[j, c]
            gu[j, c] = s


@_jit
def reduced_gradient(A, B, Q, M, R, q, r, Cx, Cu, X, U, w, w_box, out):  # pragma: no cover - compiled
    r"""The gradient in the controls of :math:`\tfrac12z^THz + g^Tz + w^TCz + w_b^Tz` at the trajectory (X, U) of z, into out (N, nu).

    By the adjoint recursion on the stage gradients :math:`g_{x,j}, g_{u,j}` of
    :func:`stage_gradients`: :math:`\lambda_{N-1} = g_{x,N-1}`,
    :math:`\lambda_j = g_{x,j} + A_{j+1}^T\lambda_{j+1}` and
    :math:`\nabla_{u_j} = g_{u,j} + B_j^T\lambda_j`. At z = 0 without multipliers
    this is the condensed QP's g; with them, its stationarity residual
    :math:`Hz + g + C^Tw + w_b`, in O(N).
    """
    N, nx, nu = B.shape
    gx = np.empty((N, nx))
    stage_gradients(Q, M, R, q, r, Cx, Cu, X, U, w, w_box, gx, out)
    lam = np.zeros(nx)
    new = np.empty(nx)
    for j in range(N - 1, -1, -1):
        for a in range(nx):
            s = gx[j, a]
            if j < N - 1:
                for b in range(nx):
                    s += A[j + 1, b, a] * lam[b]
            new[a] = s
        for a in range(nx):
            lam[a] = new[a]
        for c in range(nu):
            s = out[j, c]
            for b in range(nx):
                s += B[j, b, c] * lam[b]
            out[j, c] = s


@_jit
def row_values(Cx, Cu, X, U, out):  # pragma: no cover - compiled
    r"""The rows :math:`C_{x,j}x_{j+1} + C_{u,j}u_j` at the trajectory (X, U), into out (N, m)."""
    N, m, _ = Cx.shape
    for j in range(N):
        for i in range(m):
            out[j, i] = row_value(Cx, Cu, X, U, j, i)


@numba.njit(cache=True, nogil=True, inline="always")
def row_value(Cx, Cu, X, U, j, i):  # pragma: no cover - compiled
    r"""Row (j, i) at the trajectory (X, U): :math:`C_{x,j,i}x_{j+1} + C_{u,j,i}u_j` (inlined where it is called)."""
    s = 0.0
    for a in range(Cx.shape[2]):
        s += Cx[j, i, a] * X[j, a]
    for c in range(Cu.shape[2]):
        s += Cu[j, i, c] * U[j, c]
    return s


@_jit
def row_reach(A, B, Cx, Cu, out):  # pragma: no cover - compiled
    r"""Bounds on the ℓ1 norms of the rows' condensed rows, into out (N, m).

    :math:`\rho_1 = |B_0|\mathbf 1`, :math:`\rho_{j+1} = |A_j|\rho_j + |B_j|\mathbf 1`
    (:math:`\rho_j \ge \|S_j[c, :]\|_1`), and row (j, i) gets
    :math:`|C_{x,j,i}|\rho_{j+1} + \|C_{u,j,i}\|_1` (see :mod:`controllers.multiple_shooting`).
    """
    N, nx, nu = B.shape
    m = Cx.shape[1]
    rho = np.zeros(nx)
    new = np.empty(nx)
    for j in range(N):
        for a in range(nx):
            s = 0.0
            for b in range(nx):
                s += abs(A[j, a, b]) * rho[b]
            for c in range(nu):
                s += abs(B[j, a, c])
            new[a] = s
        for a in range(nx):
            rho[a] = new[a]
        for i in range(m):
            s = 0.0
            for a in range(nx):
                s += abs(Cx[j, i, a]) * rho[a]
            for c in range(nu):
                s += abs(Cu[j, i, c])
            out[j, i] = s


__all__ = ["affine_rollout", "closed_loop", "costate", "factorize", "linear_rollout", "lq_solve", "reduced_gradient", "row_reach", "row_value", "row_values", "stage_gradients"]
