r"""Compiled per-knot kernels of the Euler rollouts (numba), between Pinocchio's calls.

A rollout of eq. (19) alternates a Pinocchio call (ABA, or its analytic derivatives)
with a few products on 3-vectors and 6×6 matrices. Done with NumPy, each of those is
a call of about 1 µs whatever its size, and a knot needed about a dozen; here the whole
per-knot work is one compiled call (about 1 µs with its arguments), so that the
rollout costs little more than Pinocchio itself. Pinocchio still computes every
dynamic quantity: these kernels only integrate, copy and multiply its outputs.

Profiled on the paper's N = 5: the NumPy rollout with derivatives took 85 µs, of which
Pinocchio's calls were 18 µs (``brachio bench`` for the end-to-end effect).

The functions are compiled on first use and cached on disk (numba's ``cache=True``).
"""

from __future__ import annotations

import numba
import numpy as np

_jit = numba.njit(cache=True, nogil=True)


@_jit
def euler_advance(k, dt, ddq, damping, tau_u, xs, q, v, tau):  # pragma: no cover - compiled
    r"""Euler step of eq. (19) from ``(q, v)`` with acceleration ``ddq``; prepare the next torque.

    Writes :math:`x_{k+1} = (q + T\dot\theta,\ \dot\theta + T\ddot\theta)` into ``xs[k+1]``
    and into the work vectors ``q``, ``v``, and, when a step follows, the joint torque
    :math:`\tau = Bu_{k+1} - D\dot\theta_{k+1}` into ``tau`` (``tau_u`` holds :math:`Bu`).
    """
    nq = q.shape[0]
    for i in range(nq):
        q[i] += dt * v[i]
        v[i] += dt * ddq[i]
        xs[k + 1, i] = q[i]
        xs[k + 1, nq + i] = v[i]
    if k + 1 < tau_u.shape[0]:
        for i in range(nq):
            tau[i] = tau_u[k + 1, i] - damping[i] * v[i]


@_jit
def continuous_jacobians(ddq_dq, ddq_dv, minv, damping, actuated, F, G):  # pragma: no cover - compiled
    r"""Jacobians of :math:`\dot x = (\dot\theta, \ddot\theta)` from Pinocchio's ABA derivatives, into F, G.

    .. math::

        F = \begin{bmatrix} 0 & I \\ \partial\ddot\theta/\partial\theta &
        \partial\ddot\theta/\partial\dot\theta - M^{-1}D \end{bmatrix}, \qquad
        G = \begin{bmatrix} 0 \\ M^{-1}_{:,a} \end{bmatrix},

    with the damping torque :math:`-D\dot\theta` and the actuated columns a (as
    ``Robot.continuous_derivatives``). Only the upper triangle of Pinocchio's
    :math:`M^{-1}` is read (the lower one is not filled, ``DESIGN.md``).
    """
    nq = ddq_dq.shape[0]
    for i in range(nq):
        for j in range(nq):
            m_ij = minv[i, j] if i <= j else minv[j, i]
            F[i, j] = 0.0
            F[i, nq + j] = 1.0 if i == j else 0.0
            F[nq + i, j] = ddq_dq[i, j]
            F[nq + i, nq + j] = ddq_dv[i, j] - m_ij * damping[j]
    for c in range(actuated.shape[0]):
        a = actuated[c]
        for i in range(nq):
            G[i, c] = 0.0
            G[nq + i, c] = minv[i, a] if i <= a else minv[a, i]


@_jit
def euler_step_jacobians(k, dt, ddq_dq, ddq_dv, minv, damping, actuated, A, B):  # pragma: no cover
    r"""Jacobians of the Euler step at knot k, :math:`A_k = I + TF`, :math:`B_k = TG` (:func:`continuous_jacobians`)."""
    continuous_jacobians(ddq_dq, ddq_dv, minv, damping, actuated, A[k], B[k])
    nx = A.shape[1]
    for i in range(nx):
        for j in range(nx):
            A[k, i, j] *= dt
        A[k, i, i] += 1.0
        for c in range(B.shape[2]):
            B[k, i, c] *= dt


@_jit
def _offsets(N, nq, nu):  # pragma: no cover - compiled
    """The offsets of :func:`euler_layout` as a tuple (no allocation, for the per-knot kernels)."""
    nx = 2 * nq
    o1 = (N + 1) * nx
    o2 = o1 + N * nx * nx
    o3 = o2 + N * nx * nu
    o4 = o3 + N * 2
    o5 = o4 + N * 2
    o6 = o5 + N * 2 * nq
    o7 = o6 + N * 2 * nq
    o8 = o7 + N * nq
    return (0, o1, o2, o3, o4, o5, o6, o7, o8, o8 + nq, o8 + 2 * nq, o8 + 3 * nq)


@_jit
def euler_layout(N, nq, nu):  # pragma: no cover - compiled
    """Offsets into the work buffer of :func:`euler_knot`, in the order of :data:`EULER_FIELDS`, and its size."""
    o = _offsets(N, nq, nu)
    offsets = np.empty(len(o), dtype=np.int64)
    for i in range(len(o)):
        offsets[i] = o[i]
    return offsets


# The arrays of an Euler rollout with derivatives, packed in one work buffer (flat).
EULER_FIELDS = ("xs", "A", "B", "X", "Xdot", "J", "dXdot_dq", "tau_u", "q", "v", "tau")


@_jit
def euler_knot(k, N, dt, ddq_dq, ddq_dv, minv, ddq, placement, dvel_dq, dvel_dv, consts, actuated, work):  # pragma: no cover
    r"""A knot of the Euler rollout with derivatives, on the work buffer of :func:`euler_layout`.

    The hand's derivatives at :math:`x_k` (k ≥ 1, :func:`hand_derivatives`), the step
    Jacobians :math:`A_k, B_k` (:func:`euler_step_jacobians`) and the step itself
    (:func:`euler_advance`), from Pinocchio's outputs at :math:`x_k`. ``consts`` holds
    the damping (nv) and the plane's basis (2×3, row-major). One call with one buffer
    instead of three with a dozen arrays: numba's dispatch costs about 60 ns an array.
    """
    nq = ddq.shape[0]
    nx = 2 * nq
    nu = actuated.shape[0]
    o = _offsets(N, nq, nu)
    xs = work[o[0] : o[1]].reshape((N + 1, nx))
    A = work[o[1] : o[2]].reshape((N, nx, nx))
    B = work[o[2] : o[3]].reshape((N, nx, nu))
    X = work[o[3] : o[4]].reshape((N, 2))
    Xdot = work[o[4] : o[5]].reshape((N, 2))
    J = work[o[5] : o[6]].reshape((N, 2, nq))
    dXdot_dq = work[o[6] : o[7]].reshape((N, 2, nq))
    tau_u = work[o[7] : o[8]].reshape((N, nq))
    q = work[o[8] : o[9]]
    v = work[o[9] : o[10]]
    tau = work[o[10] : o[11]]
    damping = consts[:nq]
    plane = consts[nq : nq + 6].reshape((2, 3))
    if k:
        hand_derivatives(k, placement, dvel_dq, dvel_dv, v, plane, X, Xdot, J, dXdot_dq)
    euler_step_jacobians(k, dt, ddq_dq, ddq_dv, minv, damping, actuated, A, B)
    euler_advance(k, dt, ddq, damping, tau_u, xs, q, v, tau)


@_jit
def euler_start(x0, us, actuated, consts, work):  # pragma: no cover - compiled
    r"""Start a rollout on the work buffer: :math:`x_0`, the work state, :math:`Bu` and the first torque :math:`Bu_0 - D\dot\theta_0`."""
    N, nu = us.shape
    nq = x0.shape[0] // 2
    nx = 2 * nq
    o = _offsets(N, nq, nu)
    for i in range(nx):
        work[o[0] + i] = x0[i]
    for i in range(nq):
        work[o[8] + i] = x0[i]
        work[o[9] + i] = x0[nq + i]
    tau_u = work[o[7] : o[8]].reshape((N, nq))
    for j in range(N):
        for i in range(nq):
            tau_u[j, i] = 0.0
        for c in range(nu):
            tau_u[j, actuated[c]] = us[j, c]
    for i in range(nq):
        work[o[10] + i] = tau_u[0, i] - consts[i] * x0[nq + i]


@_jit
def hand_position_velocity(j, placement, velocity, plane, X, Xdot):  # pragma: no cover - compiled
    """Planar hand position and velocity of knot j (row j − 1) from its placement (4×4) and LWA linear velocity."""
    for r in range(2):
        p = 0.0
        w = 0.0
        for c in range(3):
            p += plane[r, c] * placement[c, 3]
            w += plane[r, c] * velocity[c]
        X[j - 1, r] = p
        Xdot[j - 1, r] = w


@_jit
def hand_derivatives(j, placement, dvel_dq, dvel_dv, v, plane, X, Xdot, J, dXdot_dq):  # pragma: no cover
    r"""The hand's planar position, velocity and their derivatives at knot j (row j − 1).

    From the frame's placement :math:`(R, p)` and the LOCAL velocity derivatives of
    Pinocchio (linear rows first): the LOCAL velocity :math:`\nu = J_v\dot\theta`, and
    with the planar basis P,

    .. math::

        X = Pp, \quad \dot X = PR\nu, \quad \partial X/\partial\theta = PRJ_v, \quad
        \partial\dot X/\partial\theta = PR(\partial\nu/\partial\theta - [\nu]_\times J_\omega),

    the LOCAL derivatives rotated (``DESIGN.md``: LOCAL_WORLD_ALIGNED's miss the
    frame's rotation).
    """
    nq = v.shape[0]
    # ν = J_v θ̇ (LOCAL), PR = P·R and R·ν, as scalars: no allocation in a per-knot kernel.
    nu0 = nu1 = nu2 = 0.0
    for c in range(nq):
        nu0 += dvel_dv[0, c] * v[c]
        nu1 += dvel_dv[1, c] * v[c]
        nu2 += dvel_dv[2, c] * v[c]
    i = j - 1
    for r in range(2):
        pr0 = plane[r, 0] * placement[0, 0] + plane[r, 1] * placement[1, 0] + plane[r, 2] * placement[2, 0]
        pr1 = plane[r, 0] * placement[0, 1] + plane[r, 1] * placement[1, 1] + plane[r, 2] * placement[2, 1]
        pr2 = plane[r, 0] * placement[0, 2] + plane[r, 1] * placement[1, 2] + plane[r, 2] * placement[2, 2]
        X[i, r] = plane[r, 0] * placement[0, 3] + plane[r, 1] * placement[1, 3] + plane[r, 2] * placement[2, 3]
        Xdot[i, r] = pr0 * nu0 + pr1 * nu1 + pr2 * nu2  # P R ν
        for c in range(nq):
            # ([ν]× J_ω)_mc = (ν × J_ω[:, c])_m
            w0 = dvel_dv[3, c]
            w1 = dvel_dv[4, c]
            w2 = dvel_dv[5, c]
            J[i, r, c] = pr0 * dvel_dv[0, c] + pr1 * dvel_dv[1, c] + pr2 * dvel_dv[2, c]
            dXdot_dq[i, r, c] = (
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
    "continuous_jacobians",
    "euler_advance",
    "euler_step_jacobians",
    "hand_derivatives",
    "hand_position_velocity",
    "rk4_stage",
    "rk4_stage_derivatives",
]
