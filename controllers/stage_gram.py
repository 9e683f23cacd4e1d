r"""Products by the inverse condensed Hessian between constraint normals, from half an LQ solve each (numba).

The dual active-set method of :func:`controllers.stage_active_set.stage_active_set` needs,
for the constraints it holds active, the Gram matrix :math:`G = N^TH^{-1}N` of their
normals and, for a constraint p it adds, :math:`N^TH^{-1}n_p` and :math:`n_p^TH^{-1}n_p`.
With the Riccati factors of :func:`controllers.riccati_kernels.factorize`, the backward pass of
the LQ solve with linear terms g (:func:`controllers.riccati_kernels.lq_solve`) gives at
each stage :math:`h_{u,j}`, and dynamic programming gives the optimal value
:math:`-\tfrac12 g^TH^{-1}g = -\tfrac12\sum_j h_{u,j}^TH_{uu,j}^{-1}h_{u,j}` (from
:math:`x_0 = 0`, the constant of the value function collects one such term a stage). With
:math:`y_j(g) = L_{u,j}^{-1}h_{u,j}` (:math:`H_{uu,j} = L_{u,j}L_{u,j}^T`), linear in g,

.. math::

    g_1^TH^{-1}g_2 = \sum_j y_j(g_1)^Ty_j(g_2).

A constraint's normal lives at one stage s (row (s, i) on :math:`x_{s+1}, u_s`, or a bound
of :math:`u_s`), so its backward pass starts there: :math:`y_j = 0` for j > s, and
:func:`half_response` is the stages s..0 of the backward pass only, no forward pass
(about 70 flops a stage at nx = 6, nu = 2 over s + 1 stages, where a whole LQ solve is
130 over N). The products then cost :math:`n_u\min(s_a, s_b)` each (:func:`gram_dot`).
"""

from __future__ import annotations

import numba
import numpy as np

from .riccati_kernels import costate
from .solvers.active_set import forward

_jit = numba.njit(cache=True, nogil=True)


@_jit
def add_normal(index, scale, Cx, Cu, qt, rt):  # pragma: no cover - compiled
    """Add ``scale`` times constraint ``index``'s normal (a row j·m + i, or N·m + j·nu + c for a bound) to the linear terms qt, rt; returns its stage."""
    N, m, nx = Cx.shape
    nu = Cu.shape[2]
    if index < N * m:
        j, i = index // m, index % m
        for a in range(nx):
            qt[j, a] += scale * Cx[j, i, a]
        for c in range(nu):
            rt[j, c] += scale * Cu[j, i, c]
        return j
    k = index - N * m
    j = k // nu
    rt[j, k % nu] += scale
    return j


@_jit
def half_response(A, B, K, Lu, index, side, Cx, Cu, Y):  # pragma: no cover - compiled
    r"""The :math:`y_j` (module docstring) of the signed normal ``side``·:math:`n` of constraint ``index``, into Y[0..s] (N, nu); returns its stage s.

    The backward pass of :func:`controllers.riccati_kernels.lq_solve` from the normal's stage s down
    to 0, :math:`\bar p = \tilde q_j + p_{j+1}`, :math:`h_u = B_j^T\bar p + \tilde r_j`,
    :math:`y_j = L_{u,j}^{-1}h_u`, :math:`p_j = A_j^T\bar p + K_j^Th_u`. Y past s is not written.
    """
    N, m, nx = Cx.shape
    nu = Cu.shape[2]
    qs, rs = np.zeros(nx), np.zeros(nu)
    if index < N * m:
        s, i = index // m, index % m
        for a in range(nx):
            qs[a] = side * Cx[s, i, a]
        for c in range(nu):
            rs[c] = side * Cu[s, i, c]
    else:
        k = index - N * m
        s = k // nu
        rs[k % nu] = side
    pb = qs
    p = np.empty(nx)
    hu = np.empty(nu)
    for j in range(s, -1, -1):
        for c in range(nu):
            t = rs[c] if j == s else 0.0
            for a in range(nx):
                t += B[j, a, c] * pb[a]
            hu[c] = t
        forward(Lu[j], hu, Y[j])
        if j:
            costate(A, K, j, pb, hu, p)
            pb, p = p, pb
    return s


@_jit
def gram_dot(Ya, sa, Yb, sb):  # pragma: no cover - compiled
    r""":math:`g_a^TH^{-1}g_b = \sum_{j \le \min(s_a, s_b)} y_j(g_a)^Ty_j(g_b)` of two :func:`half_response` s of stages sa, sb."""
    t = 0.0
    for j in range(min(sa, sb) + 1):
        for c in range(Ya.shape[1]):
            t += Ya[j, c] * Yb[j, c]
    return t


__all__ = ["add_normal", "gram_dot", "half_response"]
