r"""Cost terms of the horizon problem, eq. (20), in least-squares form.

Every term is a weighted sum of squared residuals over the knots it covers,

.. math::

    \Phi_{term} = \sum_{j} r_j^T W r_j, \qquad W = W^T \succeq 0,

where a *running* term covers the knots :math:`j = 1..N` (its residual may depend on
:math:`x_j` and on :math:`u_{j-1}`, the pairing of eq. 20) and a *terminal* term only
:math:`j = N`. A subclass states its residual and Jacobians per knot once, in
:meth:`~controllers.terms.Term.fill` (the built-in terms are compiled kinds of
:mod:`controllers.rows`); the compiled condensing (:mod:`controllers.condensing`) turns the blocks
of every term into the Gauss–Newton pair :math:`(H, c)` of the condensed QP, as pink's
``Task`` does: with :math:`W = L^TL` and :math:`E = L\,\partial r/\partial z`,

.. math::

    \Phi(z + \Delta) \approx \Phi(z) + c^T\Delta + \tfrac12\Delta^T H\Delta, \qquad
    H = 2E^TE, \quad c = 2E^T L r .

:math:`c` is the exact gradient of the term; only the residuals' curvature is dropped
from :math:`H`. The terms read a :class:`~brachio.controllers.horizon.HorizonData`
(the rollout and its derivatives) and keep nothing from one call to the next, so their
targets and weights can be changed between control steps.
"""

from __future__ import annotations

import copy
from typing import TYPE_CHECKING

import numpy as np

from brachio.exceptions import ParamsError

from .rows import CONTROLS, FRAME_POSITION, FRAME_VELOCITY, NO_COLUMNS
from .terms import CompiledTerm, Term

if TYPE_CHECKING:  # pragma: no cover
    from .knots import HorizonData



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


class CostTerm(Term):
    r"""One least-squares term :math:`\sum_j r_j^TWr_j` of the horizon cost.

    Attributes:
        weight: :math:`W`, shape (m, m), symmetric PSD.
        sqrt: :math:`L` with :math:`W = L^TL`, shape (m, m).
        terminal: True for a term on the last knot only.
        name: Short name, used in cost breakdowns.
    """

    name: str = "cost"
    size: int = 2

    def __init__(self, weight, terminal: bool = False) -> None:
        self._terminal = bool(terminal)
        self._set_weight(weight)

    @property
    def terminal(self) -> bool:  # type: ignore[override]
        """True for a term on the last knot only (fixed at construction)."""
        return self._terminal

    @property
    def weight(self) -> np.ndarray:
        """:math:`W`, read-only: a term is immutable, :meth:`replaced` makes a changed copy."""
        return self._weight

    @property
    def sqrt(self) -> np.ndarray:
        """:math:`L` with :math:`W = L^TL`, read-only."""
        return self._sqrt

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
            array.setflags(write=False)

    def value(self, data: "HorizonData") -> float:
        r"""The term's cost :math:`\sum_j r_j^TWr_j` [cost]."""
        e = self.blocks(data)[0] @ self._sqrt.T
        return float(np.vdot(e, e))

    def __repr__(self) -> str:
        kind = "terminal" if self.terminal else "running"
        return f"{type(self).__name__}({kind}, weight={self._weight.tolist()})"


class HandPositionCost(CostTerm, CompiledTerm):
    r"""Hand position error :math:`X(\theta_j) - X_{ref}`, the Q term of eq. (20) [cost/m²].

    Args:
        weight: Q, shape (2, 2) (or its diagonal, or a scalar).
        target: :math:`X_{ref}` (x, y) [m]; eq. (20) writes X itself, i.e. the origin.
        terminal: Cost the last knot only.
    """

    name = "Q"
    kind = FRAME_POSITION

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

    def parameters(self) -> tuple[np.ndarray, np.ndarray]:
        return self._target, NO_COLUMNS


class HandVelocityCost(CostTerm, CompiledTerm):
    r"""Hand velocity :math:`\dot X(\theta_j, \dot\theta_j)`, the R term of eq. (20) [cost/(m/s)²]."""

    name = "R"
    kind = FRAME_VELOCITY


class TorqueCost(CostTerm, CompiledTerm):
    r"""Torque effort :math:`u_{j-1}`, the S term of eq. (20) [cost/(N·m)²].

    Args:
        weight: S, (nu, nu) (or its diagonal, or a scalar).
        nu: Number of actuated joints.
    """

    name = "S"
    kind = CONTROLS

    def __init__(self, weight, nu: int = 2) -> None:
        self.size = int(nu)
        super().__init__(weight, terminal=False)


__all__ = ["CostTerm", "HandPositionCost", "HandVelocityCost", "TorqueCost", "weight_matrix"]
