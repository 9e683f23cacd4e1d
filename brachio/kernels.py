r"""Compiled per-knot kernels of the rollouts (numba), between Pinocchio's calls, and their buffer's layout.

A rollout of eq. (19) alternates a Pinocchio call (ABA, or its analytic derivatives)
with a few products on 3-vectors and 6×6 matrices. Done with NumPy, each of those is
a call of about 1 µs whatever its size, and a knot needed about a dozen; here the whole
per-knot work is one compiled call (about 1 µs with its arguments), so that the
rollout costs little more than Pinocchio itself. Pinocchio still computes every
dynamic quantity: these kernels only integrate, copy and multiply its outputs.

The functions are compiled on first use and cached on disk (numba's ``cache=True``); a
run compiles only those it calls: the paper's Euler prediction with the hand needs
:func:`euler_start`, :func:`euler_knot` and, for the plant, :func:`rk4_stage`
(``docs/first-run.md``). The rollouts themselves are :mod:`brachio.rollout`.
"""

from __future__ import annotations

import numba
import numpy as np

_jit = numba.njit(cache=True, nogil=True, error_model="numpy")  # no zero-division checks: less code to compile (docs/first-run.md)


@_jit
def euler_advance(k, N, nu, dt, ddq, consts, work):  # pragma: no cover - compiled
    r"""Euler step of eq. (19) from the work state ``(q, v)`` with acceleration ``ddq``; prepare the next torque.

    On the work buffer of :func:`layout` (N knots, nu controls): writes
    :math:`x_{k+1} = (q + T\dot\theta,\ \dot\theta + T\ddot\theta)` into ``xs[k+1]``
    and into the work vectors ``q``, ``v``, and, when a step follows, the joint torque
    :math:`\tau = Bu_{k+1} - D\dot\theta_{k+1}` into ``tau`` (``tau_u`` holds :math:`Bu`;
    ``consts`` starts with the damping D).
    """
    nq = ddq.shape[0]
    nx = 2 * nq
    o = _offsets(N, nq, nu, 0)
    tau_u, q, v, tau = o[3], o[4], o[5], o[6]
    for i in range(nq):
        work[q + i] += dt * work[v + i]
        work[v + i] += dt * ddq[i]
        work[(k + 1) * nx + i] = work[q + i]
        work[(k + 1) * nx + nq + i] = work[v + i]
    if k + 1 < N:
        for i in range(nq):
            work[tau + i] = work[tau_u + (k + 1) * nq + i] - consts[i] * work[v + i]


@_jit
def euler_restart(k, N, nu, x, consts, work):  # pragma: no cover - compiled
    r"""Restart the work state of a rollout at the node ``x`` before step k (multiple shooting).

    On the work buffer of :func:`layout`: the work vectors ``q``, ``v`` become
    :math:`x = (\theta, \dot\theta)` and, for k < N, the torque
    :math:`\tau = Bu_k - D\dot\theta`; ``xs`` is left as the steps wrote it.
    """
    nq = x.shape[0] // 2
    o = _offsets(N, nq, nu, 0)
    for i in range(nq):
        work[o[4] + i] = x[i]
        work[o[5] + i] = x[nq + i]
    if k < N:
        for i in range(nq):
            work[o[6] + i] = work[o[3] + k * nq + i] - consts[i] * x[nq + i]


@_jit
def _jacobians_into(scale, identity, ddq_dq, ddq_dv, minv, damping, actuated, F, f_at, G, g_at):  # pragma: no cover
    r"""``identity``·I + ``scale``·F and ``scale``·G of :func:`continuous_jacobians`, row-major
    into the flat arrays F from ``f_at`` and G from ``g_at``: F and G themselves with
    (scale, identity) = (1, 0), the Euler step's :math:`A = I + TF`, :math:`B = TG` with (T, 1)."""
    nq = ddq_dq.shape[0]
    nx = 2 * nq
    nu = actuated.shape[0]
    for i in range(nq):
        top = f_at + i * nx
        bottom = f_at + (nq + i) * nx
        for j in range(nq):
            m_ij = minv[i, j] if i <= j else minv[j, i]
            one = identity if i == j else 0.0
            F[top + j] = one
            F[top + nq + j] = scale if i == j else 0.0
            F[bottom + j] = scale * ddq_dq[i, j]
            F[bottom + nq + j] = scale * (ddq_dv[i, j] - m_ij * damping[j]) + one
    for c in range(nu):
        a = actuated[c]
        for i in range(nq):
            G[g_at + i * nu + c] = 0.0
            G[g_at + (nq + i) * nu + c] = scale * (minv[i, a] if i <= a else minv[a, i])


@_jit
def continuous_jacobians(ddq_dq, ddq_dv, minv, damping, actuated, F, G):  # pragma: no cover - compiled
    r"""Jacobians of :math:`\dot x = (\dot\theta, \ddot\theta)` from Pinocchio's ABA derivatives, into F, G.

    .. math::

        F = \begin{bmatrix} 0 & I \\ \partial\ddot\theta/\partial\theta &
        \partial\ddot\theta/\partial\dot\theta - M^{-1}D \end{bmatrix}, \qquad
        G = \begin{bmatrix} 0 \\ M^{-1}_{:,a} \end{bmatrix},

    with the damping torque :math:`-D\dot\theta` and the actuated columns a (as
    ``Robot.continuous_derivatives``). Only the upper triangle of Pinocchio's
    :math:`M^{-1}` is read (the lower one is not filled, ``docs/design.md``).
    """
    _jacobians_into(1.0, 0.0, ddq_dq, ddq_dv, minv, damping, actuated, F.reshape(-1), 0, G.reshape(-1), 0)


@_jit
def _offsets(N, nq, nu, F):  # pragma: no cover - compiled
    """The offsets of the fields of :data:`FIELDS` in a rollout's work buffer, and its size, as a tuple.

    N knots, nu controls, F frames. The frames' fields come last, so that the kernels
    that do not touch them (:func:`euler_advance`, :func:`euler_start`) pass F = 0.
    Called compiled by the kernels (a tuple: no allocation) and as Python by
    :func:`layout`.
    """
    nx = 2 * nq
    o1 = (N + 1) * nx  # A
    o2 = o1 + N * nx * nx  # B
    o3 = o2 + N * nx * nu  # tau_u
    o4 = o3 + N * nq  # q
    o7 = o4 + 3 * nq  # X (after q, v, tau)
    o8 = o7 + N * F * 2  # Xdot
    o9 = o8 + N * F * 2  # J
    o10 = o9 + N * F * 2 * nq  # dXdot_dq
    return (0, o1, o2, o3, o4, o4 + nq, o4 + 2 * nq, o7, o8, o9, o10, o10 + N * F * 2 * nq)


def layout(N: int, nq: int, nu: int, F: int) -> tuple[int, ...]:
    """Offsets into a rollout's work buffer, in the order of :data:`FIELDS`, then its size (plain Python: nothing to compile)."""
    return _offsets.py_func(N, nq, nu, F)


# The arrays of a rollout, packed in one work buffer (flat, each row-major): xs (N+1, nx),
# A (N, nx, nx), B (N, nx, nu), tau_u (N, nq), the work state q, v and torque tau (nq),
# and for F frames at knots 1..N: X and Xdot (N, F, 2), J and dXdot_dq (N, F, 2, nq).
FIELDS = ("xs", "A", "B", "tau_u", "q", "v", "tau", "X", "Xdot", "J", "dXdot_dq")


@_jit
def euler_knot(k, N, F, dt, ddq_dq, ddq_dv, minv, ddq, placement, dvel_dq, dvel_dv, consts, actuated, work):  # pragma: no cover
    r"""A knot of the Euler rollout with derivatives, on the work buffer of :func:`layout`.

    The first frame's derivatives at :math:`x_k` (k ≥ 1, :func:`frame_knot`), then, for
    k < N, the step Jacobians :math:`A_k = I + TF`, :math:`B_k = TG`
    (:func:`continuous_jacobians`) and the step itself (:func:`euler_advance`), from
    Pinocchio's outputs at :math:`x_k`; k = N writes the last knot's frame only.
    ``consts`` holds the damping (nv) and the plane's basis (2×3, row-major). One call
    with one buffer instead of three with a dozen arrays: numba's dispatch costs about
    60 ns an array. The buffer is indexed, not viewed: a reshaped view costs about
    20 ns to build here.
    """
    nq = ddq.shape[0]
    nx = 2 * nq
    nu = actuated.shape[0]
    o = _offsets(N, nq, nu, F)
    if k and F:
        v, plane = work[o[5] : o[6]], consts[nq : nq + 6]
        row, rows = 2 * (k - 1) * F, 2 * (k - 1) * F * nq
        _frame_into(placement, dvel_dq, dvel_dv, v, plane, work, o[7] + row, work, o[8] + row, work, o[9] + rows, work, o[10] + rows)
    if k < N:
        _jacobians_into(dt, 1.0, ddq_dq, ddq_dv, minv, consts, actuated, work, o[1] + k * nx * nx, work, o[2] + k * nx * nu)
        euler_advance(k, N, nu, dt, ddq, consts, work)


@_jit
def frame_knot(i, f, N, F, nu, placement, dvel_dq, dvel_dv, v, consts, work):  # pragma: no cover - compiled
    r"""Frame f's planar position, velocity and their derivatives at knot i + 1, into the work buffer of :func:`layout`.

    From the frame's placement (4×4) and Pinocchio's LOCAL velocity derivatives at the
    state whose rates are ``v`` (:func:`_frame_into`); ``consts`` as in :func:`euler_knot`.
    """
    nq = v.shape[0]
    o = _offsets(N, nq, nu, F)
    row, rows = 2 * (i * F + f), 2 * (i * F + f) * nq
    plane = consts[nq : nq + 6]
    _frame_into(placement, dvel_dq, dvel_dv, v, plane, work, o[7] + row, work, o[8] + row, work, o[9] + rows, work, o[10] + rows)


@_jit
def euler_start(x0, us, actuated, consts, work):  # pragma: no cover - compiled
    r"""Start a rollout on the work buffer: :math:`x_0`, the work state, :math:`Bu` and the first torque :math:`Bu_0 - D\dot\theta_0`."""
    N, nu = us.shape
    nq = x0.shape[0] // 2
    nx = 2 * nq
    o = _offsets(N, nq, nu, 0)
    for i in range(nx):
        work[o[0] + i] = x0[i]
    for i in range(nq):
        work[o[4] + i] = x0[i]
        work[o[5] + i] = x0[nq + i]
    tau_u = o[3]
    for j in range(N):
        for i in range(nq):
            work[tau_u + j * nq + i] = 0.0
        for c in range(nu):
            work[tau_u + j * nq + actuated[c]] = us[j, c]
    for i in range(nq):
        work[o[6] + i] = work[tau_u + i] - consts[i] * x0[nq + i]


@_jit
def frame_position_velocity(row, placement, velocity, plane, X, Xdot):  # pragma: no cover - compiled
    """Planar position and velocity of a frame into ``row`` of X, Xdot (rows, 2), from its placement (4×4) and LWA linear velocity."""
    for r in range(2):
        p = 0.0
        w = 0.0
        for c in range(3):
            p += plane[r, c] * placement[c, 3]
            w += plane[r, c] * velocity[c]
        X[row, r] = p
        Xdot[row, r] = w


@_jit
def _frame_into(placement, dvel_dq, dvel_dv, v, plane, X, x_at, Xdot, xdot_at, J, j_at, D, d_at):  # pragma: no cover
    r"""A frame's planar position, velocity and their derivatives, on flat arrays.

    X, Ẋ (2,) from ``x_at``, ``xdot_at``; J and ∂Ẋ/∂θ (2, nq) row-major from ``j_at``,
    ``d_at``; ``plane`` flat (6,). From the frame's placement :math:`(R, p)` and the
    LOCAL velocity derivatives of Pinocchio (linear rows first): the LOCAL velocity
    :math:`\nu = J_v\dot\theta`, and with the planar basis P,

    .. math::

        X = Pp, \quad \dot X = PR\nu, \quad \partial X/\partial\theta = PRJ_v, \quad
        \partial\dot X/\partial\theta = PR(\partial\nu/\partial\theta - [\nu]_\times J_\omega),

    the LOCAL derivatives rotated (``docs/design.md``: LOCAL_WORLD_ALIGNED's miss the
    frame's rotation).
    """
    nq = v.shape[0]
    # ν = J_v θ̇ (LOCAL), PR = P·R and R·ν, as scalars: no allocation in a per-knot kernel.
    nu0 = nu1 = nu2 = 0.0
    for c in range(nq):
        nu0 += dvel_dv[0, c] * v[c]
        nu1 += dvel_dv[1, c] * v[c]
        nu2 += dvel_dv[2, c] * v[c]
    for r in range(2):
        p0, p1, p2 = plane[3 * r], plane[3 * r + 1], plane[3 * r + 2]
        pr0 = p0 * placement[0, 0] + p1 * placement[1, 0] + p2 * placement[2, 0]
        pr1 = p0 * placement[0, 1] + p1 * placement[1, 1] + p2 * placement[2, 1]
        pr2 = p0 * placement[0, 2] + p1 * placement[1, 2] + p2 * placement[2, 2]
        X[x_at + r] = p0 * placement[0, 3] + p1 * placement[1, 3] + p2 * placement[2, 3]
        Xdot[xdot_at + r] = pr0 * nu0 + pr1 * nu1 + pr2 * nu2  # P R ν
        for c in range(nq):
            # ([ν]× J_ω)_mc = (ν × J_ω[:, c])_m
            w0 = dvel_dv[3, c]
            w1 = dvel_dv[4, c]
            w2 = dvel_dv[5, c]
            J[j_at + r * nq + c] = pr0 * dvel_dv[0, c] + pr1 * dvel_dv[1, c] + pr2 * dvel_dv[2, c]
            D[d_at + r * nq + c] = (
                pr0 * (dvel_dq[0, c] - (nu1 * w2 - nu2 * w1))
                + pr1 * (dvel_dq[1, c] - (nu2 * w0 - nu0 * w2))
                + pr2 * (dvel_dq[2, c] - (nu0 * w1 - nu1 * w0))
            )


@_jit
def rk4_stage(s, dt, ddq, damping, tau_u, x, y, k_sum, tau, out):  # pragma: no cover - compiled
    r"""Stage s (0..3) of a classical RK4 step, after Pinocchio's ABA at the stage point ``y``.

    With :math:`k_s = (\dot\theta_y, \ddot\theta)`: accumulates :math:`w_sk_s` into
    ``k_sum`` (w = 1, 2, 2, 1), then either sets ``y`` to the next stage point
    :math:`x + c\,k_s` (c = T/2, T/2, T) and ``tau`` to its joint torque
    :math:`\tau_u - D\dot\theta_y` (``tau_u``: Bu plus any external torque), or, after
    the last stage, writes :math:`x + \tfrac{T}{6}\sum_s w_sk_s` into ``out``.
    """
    nq = ddq.shape[0]
    w = 1.0 if s == 0 or s == 3 else 2.0
    for i in range(nq):
        k_sum[i] += w * y[nq + i]
        k_sum[nq + i] += w * ddq[i]
    if s == 3:
        for i in range(2 * nq):
            out[i] = x[i] + dt / 6.0 * k_sum[i]
        return
    c = dt if s == 2 else 0.5 * dt
    for i in range(nq):
        v_stage = y[nq + i]
        y[i] = x[i] + c * v_stage
        y[nq + i] = x[nq + i] + c * ddq[i]
        tau[i] = tau_u[i] - damping[i] * y[nq + i]


@_jit
def rk4_stage_derivatives(
    s, dt, ddq, ddq_dq, ddq_dv, minv, damping, actuated, tau_u, x, y, dy_dx, dy_du, k_sum, A_sum, B_sum, tau,
    out, A_out, B_out,
):  # pragma: no cover - compiled
    r"""Stage s of an RK4 step and its Jacobians by the chain rule, after Pinocchio's ABA derivatives at ``y``.

    With :math:`F = \begin{bmatrix}0 & I\\ \partial\ddot\theta/\partial\theta &
    \partial\ddot\theta/\partial\dot\theta - M^{-1}D\end{bmatrix}` and
    :math:`G = [0;\ M^{-1}_{:,a}]` at the stage point,
    :math:`K_x = F\,\partial y/\partial x`, :math:`K_u = F\,\partial y/\partial u + G`
    are accumulated with the weights 1, 2, 2, 1 beside :math:`k_s` (as in :func:`rk4_stage`);
    the next stage has :math:`\partial y/\partial x = I + cK_x`,
    :math:`\partial y/\partial u = cK_u`. After the last stage ``out``, ``A_out``,
    ``B_out`` get :math:`x^+`, :math:`A = I + \tfrac{T}{6}\sum w_sK_{x,s}`,
    :math:`B = \tfrac{T}{6}\sum w_sK_{u,s}`. Only the upper triangle of Pinocchio's
    :math:`M^{-1}` is read.
    """  # fmt: skip
    nq = ddq.shape[0]
    nx = 2 * nq
    nu = actuated.shape[0]
    w = 1.0 if s == 0 or s == 3 else 2.0
    F = np.empty((nx, nx))
    G = np.empty((nx, nu))
    continuous_jacobians(ddq_dq, ddq_dv, minv, damping, actuated, F, G)
    Kx = np.zeros((nx, nx))
    Ku = G.copy()
    for i in range(nx):
        for p in range(nx):
            f = F[i, p]
            if f == 0.0:
                continue
            for c in range(nx):
                Kx[i, c] += f * dy_dx[p, c]
            for c in range(nu):
                Ku[i, c] += f * dy_du[p, c]
    for i in range(nx):
        for c in range(nx):
            A_sum[i, c] += w * Kx[i, c]
        for c in range(nu):
            B_sum[i, c] += w * Ku[i, c]
    rk4_stage(s, dt, ddq, damping, tau_u, x, y, k_sum, tau, out)
    if s == 3:
        for i in range(nx):
            for c in range(nx):
                A_out[i, c] = dt / 6.0 * A_sum[i, c] + (1.0 if i == c else 0.0)
            for c in range(nu):
                B_out[i, c] = dt / 6.0 * B_sum[i, c]
        return
    h = dt if s == 2 else 0.5 * dt
    for i in range(nx):
        for c in range(nx):
            dy_dx[i, c] = h * Kx[i, c] + (1.0 if i == c else 0.0)
        for c in range(nu):
            dy_du[i, c] = h * Ku[i, c]


__all__ = [
    "FIELDS",
    "continuous_jacobians",
    "euler_advance",
    "euler_knot",
    "euler_restart",
    "euler_start",
    "frame_knot",
    "frame_position_velocity",
    "layout",
    "rk4_stage",
    "rk4_stage_derivatives",
]
