r"""Cost terms of the horizon problem, eq. (20), in least-squares form.

Every term is a weighted sum of squared residuals over the knots it covers,

.. math::

    \Phi_{term} = \sum_{j} r_j^T W r_j, \qquad W = W^T \succeq 0,

where a *running* term covers the knots :math:`j = 1..N` (its residual may depend on
:math:`x_j` and on :math:`u_{j-1}`, the pairing of eq. 20) and a *terminal* term only
:math:`j = N`. A subclass gives :meth:`CostTerm.residual` and
:meth:`CostTerm.jacobians`; the base class turns them into the Gauss–Newton pair
:math:`(H, c)` of the condensed QP once, for every term, as pink's ``Task`` does:
with :math:`W = L^TL` and :math:`E = L\,\partial r/\partial z`,

.. math::

    \Phi(z + \Delta) \approx \Phi(z) + c^T\Delta + \tfrac12\Delta^T H\Delta, \qquad
    H = 2E^TE, \quad c = 2E^T L r .

:math:`c` is the exact gradient of the term; only the residuals' curvature is dropped
from :math:`H`. The terms read a :class:`~brachio.controllers.horizon.HorizonData`
(the rollout and its derivatives) and keep nothing from one call to the next, so their
targets and weights can be changed between control steps.
"""

from __future__ import annotations

import abc
import copy
from typing import TYPE_CHECKING, Optional

import numpy as np

from brachio.exceptions import ParamsError

from . import kernels

if TYPE_CHECKING:  # pragma: no cover
    from .horizon import HorizonData


def weight_matrix(name: str, value, size: int) -> np.ndarray:
    """A symmetric PSD weight of shape (size, size) from a scalar, a diagonal or a matrix.

    Raises:
        ParamsError: The value has the wrong shape, is not finite, not symmetric, or
            has a negative eigenvalue.
    """
    array = np.asarray(value, dtype=float)
    if array.ndim == 0:
        array = float(array) * np.eye(size)
    elif array.shape == (size,):
        array = np.diag(array)
    if array.shape != (size, size):
        raise ParamsError(name, np.asarray(value).tolist(), f"must be a scalar, {size} diagonal entries or a {size}x{size} matrix")
    if not np.all(np.isfinite(array)):
        raise ParamsError(name, array.tolist(), "must be finite")
    if not np.allclose(array, array.T, rtol=0.0, atol=1e-12):
        raise ParamsError(name, array.tolist(), "must be symmetric")
    if np.linalg.eigvalsh(array).min() < -1e-12:
        raise ParamsError(name, array.tolist(), "must be positive semidefinite")
    return array


class CostTerm(abc.ABC):
    r"""One least-squares term :math:`\sum_j r_j^TWr_j` of the horizon cost.

    Attributes:
        weight: :math:`W`, shape (m, m), symmetric PSD.
        terminal: True for a term on the last knot only.
        name: Short name, used in cost breakdowns.
    """

    name: str = "cost"
    size: int = 2

    def __init__(self, weight, terminal: bool = False) -> None:
        self._terminal = bool(terminal)
        self._set_weight(weight)

    @property
    def terminal(self) -> bool:
        """True for a term on the last knot only (fixed at construction)."""
        return self._terminal

    @property
    def weight(self) -> np.ndarray:
        """:math:`W`, read-only: a term is immutable, :meth:`replaced` makes a changed copy."""
        return self._weight

    def replaced(self, **changes) -> "CostTerm":
        """A copy of this term with some fields changed and validated, e.g. ``weight=5.0``
        or, for a term with a target, ``target=(0.4, 0.0)``.

        Raises:
            ParamsError: A field this term does not have, or a refused value.
        """
        term = copy.copy(self)
        for key, value in changes.items():
            setter = getattr(term, f"_set_{key}", None)
            if setter is None:
                raise ParamsError(f"{self.name}.{key}", value, f"is not a field of {type(self).__name__}")
            setter(value)
        return term

    def _set_weight(self, value) -> None:
        field = f"{self.name}{'_terminal' if self.terminal else ''}.weight"
        weight = weight_matrix(field, value, self.size)
        eigenvalues, vectors = np.linalg.eigh(weight)
        self._weight = weight
        # L with W = LᵀL; the residual scaled by L makes every term a plain sum of squares.
        self._sqrt = np.sqrt(np.clip(eigenvalues, 0.0, None))[:, None] * vectors.T
        for array in (self._weight, self._sqrt):
            array.setflags(write=False)  # never changed in place: the caches below hold
        self._compiled: tuple | None = None
        # Rows E of a term of the controls only with a constant ∂r/∂u: built once per
        # (horizon, L, ∂r/∂u), see gauss_newton.
        self._constant_rows: tuple | None = None

    kind: int | None = None  # the term's kind in controllers.kernels, None for no compiled form

    def compiled(self) -> tuple | None:
        """``(kind, terminal, L, target)`` for the compiled path (:mod:`controllers.kernels`), or None.

        A term is immutable, so its tuple never changes: :class:`HorizonProblem` repacks
        only when its lists of terms do.
        """
        if self.kind is None:
            return None
        if self._compiled is None:
            self._compiled = (self.kind, self.terminal, self._sqrt, getattr(self, "_target", None))
        return self._compiled

    def knots(self, data: "HorizonData") -> slice:
        """The knots covered, as a slice of the arrays of knots 1..N."""
        return slice(-1, None) if self.terminal else slice(None)

    @abc.abstractmethod
    def residual(self, data: "HorizonData") -> np.ndarray:
        """Residuals :math:`r_j`, shape (K, m) for the K knots covered."""

    @abc.abstractmethod
    def jacobians(self, data: "HorizonData") -> tuple[Optional[np.ndarray], Optional[np.ndarray]]:
        r"""``(∂r/∂x_j or None, ∂r/∂u_{j-1} or None)`` for the K knots covered.

        ``∂r/∂x_j`` has shape (K, m, k): the derivatives in the first k ≤ nx
        coordinates of :math:`x_j` (the others are zero; k = nq for a term of the
        angles only). ``∂r/∂u_{j-1}`` has shape (K, m, nu). Either may be given as one
        (m, k) or (m, nu) matrix when it is the same at every knot.
        """

    def value(self, data: "HorizonData") -> float:
        r"""The term's cost :math:`\sum_j r_j^TWr_j` [cost]."""
        e = self.residual(data) @ self._sqrt.T
        return float(np.vdot(e, e))

    def gauss_newton(self, data: "HorizonData") -> tuple[np.ndarray, np.ndarray]:
        r"""Scaled residuals and their Jacobian in :math:`z`: :math:`(E, e) = (L\,\partial r/\partial z, L r)`.

        Uses the state sensitivities :math:`S_j = \partial x_j/\partial z` of
        ``data.sensitivity`` (shape (N, nx, N·nu)). The horizon stacks these rows for
        all its terms and forms :math:`H = 2E^TE`, :math:`c = 2E^Te` in one product.

        Returns:
            ``(E, e)``, shapes (K·m, N·nu) and (K·m,), knot-major.
        """
        L = self._sqrt
        e = self.residual(data) @ L.T  # (K, m)
        jx, ju = self.jacobians(data)
        N = data.horizon
        n_z = data.us.size
        K = e.shape[0]
        first = N - K
        if jx is None and ju is not None and ju.ndim == 2:
            # A constant block diagonal (e.g. the torque term): the same E at every call.
            cached = self._constant_rows
            if cached is None or cached[0] != (N, K) or cached[1] is not ju or cached[2] is not L:
                E = np.zeros((K, self.size, N, ju.shape[-1]))
                idx = np.arange(K)
                E[idx, :, first + idx, :] = L @ ju
                E = E.reshape(K * self.size, n_z)
                E.setflags(write=False)
                cached = self._constant_rows = ((N, K), ju, L, E)
            return cached[3], e.reshape(-1)
        if jx is not None:
            # Sensitivities of the K knots covered, in the k state coordinates used.
            E = (L @ jx) @ data.sensitivity[first:, : jx.shape[-1]]
        else:
            E = np.zeros((K, self.size, n_z))
        if ju is not None:
            # u_{j-1} is column block j-1: the block diagonal of E in (knot, control).
            nu = ju.shape[-1]
            idx = np.arange(K)
            E.reshape(K, self.size, N, nu)[idx, :, first + idx, :] += L @ ju
        return E.reshape(K * self.size, n_z), e.reshape(-1)

    def qp_objective(self, data: "HorizonData") -> tuple[np.ndarray, np.ndarray]:
        r"""Gauss–Newton pair :math:`(H, c) = (2E^TE, 2E^Te)` of the term in the controls :math:`z`.

        Returns:
            ``(H, c)``, shapes (N·nu, N·nu) and (N·nu,).
        """
        E, e = self.gauss_newton(data)
        return 2.0 * (E.T @ E), 2.0 * (E.T @ e)

    def __repr__(self) -> str:
        kind = "terminal" if self.terminal else "running"
        return f"{type(self).__name__}({kind}, weight={self._weight.tolist()})"


class HandPositionCost(CostTerm):
    r"""Hand position error :math:`X(\theta_j) - X_{ref}`, the Q term of eq. (20) [cost/m²].

    Args:
        weight: Q, shape (2, 2) (or its diagonal, or a scalar).
        target: :math:`X_{ref}` (x, y) [m]; eq. (20) writes X itself, i.e. the origin.
        terminal: Cost the last knot only.
    """

    name = "Q"
    kind = kernels.POSITION

    def __init__(self, weight, target=(0.0, 0.0), terminal: bool = False) -> None:
        super().__init__(weight, terminal)
        self._set_target(target)

    @property
    def target(self) -> np.ndarray:
        """:math:`X_{ref}` (x, y) [m], read-only (:meth:`replaced` or :meth:`HorizonProblem.set_target`)."""
        return self._target

    def _set_target(self, value) -> None:
        target = np.asarray(value, dtype=float).reshape(-1)
        if target.shape != (2,) or not np.all(np.isfinite(target)):
            raise ParamsError("target", np.asarray(value).tolist(), "must be two finite numbers (x, y) [m]")
        target.setflags(write=False)
        self._target = target
        self._compiled = None

    def residual(self, data: "HorizonData") -> np.ndarray:
        return data.X[self.knots(data)] - self._target

    def jacobians(self, data: "HorizonData"):
        # ∂X/∂θ_j only: the first nq state coordinates.
        return data.J[self.knots(data)], None


class HandVelocityCost(CostTerm):
    r"""Hand velocity :math:`\dot X(\theta_j, \dot\theta_j)`, the R term of eq. (20) [cost/(m/s)²]."""

    name = "R"
    kind = kernels.VELOCITY

    def residual(self, data: "HorizonData") -> np.ndarray:
        return data.Xdot[self.knots(data)]

    def jacobians(self, data: "HorizonData"):
        knots = self.knots(data)
        jx = np.concatenate([data.dXdot_dq[knots], data.J[knots]], axis=2)
        return jx, None


class TorqueCost(CostTerm):
    r"""Torque effort :math:`u_{j-1}`, the S term of eq. (20) [cost/(N·m)²].

    Args:
        weight: S, (nu, nu) (or its diagonal, or a scalar).
        nu: Number of actuated joints.
    """

    name = "S"
    kind = kernels.TORQUE

    def __init__(self, weight, nu: int = 2) -> None:
        self.size = int(nu)
        super().__init__(weight, terminal=False)
        self._eye = np.eye(self.size)

    def residual(self, data: "HorizonData") -> np.ndarray:
        return data.us

    def jacobians(self, data: "HorizonData"):
        return None, self._eye


__all__ = ["CostTerm", "HandPositionCost", "HandVelocityCost", "TorqueCost", "weight_matrix"]
