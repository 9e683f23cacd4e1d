r"""Constraints of the horizon problem: rows :math:`l \le c(x_j, u_{j-1}) \le u` per knot.

Eq. (8)–(9) of the paper write the limits as :math:`Cx \le c` and :math:`Du \le d`;
here each :class:`Constraint` gives, for the knots :math:`j = 1..N` it covers, a
value :math:`c_j` of r rows and its Jacobians in :math:`x_j` and :math:`u_{j-1}` once,
in :meth:`~controllers.terms.Term.fill`, with constant bounds :math:`l \le c_j \le u`
(±inf where absent), as pink's ``Limit`` gives its :math:`(G, h)`. The compiled
condensing (:mod:`controllers.condensing`) linearises the rows of every constraint
into the condensed QP in the step :math:`\Delta` of the controls:

.. math::

    l - c_j \le \frac{\partial c_j}{\partial z}\Delta \le u - c_j .

A constraint with ``box = True`` bounds the controls themselves (its rows are
:math:`u_{j-1}`); the horizon passes those as the QP's variable bounds. Obstacles and
grasp switches will come as new subclasses.
"""

from __future__ import annotations

import abc
from typing import TYPE_CHECKING

import numpy as np

from brachio.exceptions import ParamsError

from .rows import CONTROLS, NO_TARGET, STATES
from .terms import CompiledTerm, Term

if TYPE_CHECKING:  # pragma: no cover
    from .knots import HorizonData



def _bound(name: str, value, size: int) -> np.ndarray:
    array = np.broadcast_to(np.asarray(value, dtype=float), (size,)).copy()
    if np.any(np.isnan(array)) or np.any(array <= 0):
        raise ParamsError(name, np.asarray(value).tolist(), "must be > 0 (inf for none)")
    array.setflags(write=False)  # fixed: HorizonProblem keeps the control bounds it derives
    return array


class Constraint(Term):
    """Rows :math:`l \\le c_j \\le u` at every knot j = 1..N (the last only for a terminal one).

    Attributes:
        name: Short name, used in reports.
        box: True when the rows are the controls :math:`u_{j-1}` themselves.
    """

    name: str = "constraint"
    box: bool = False

    @property
    @abc.abstractmethod
    def lower(self) -> np.ndarray:
        """Lower bounds l, shape (r,)."""

    @property
    @abc.abstractmethod
    def upper(self) -> np.ndarray:
        """Upper bounds u, shape (r,)."""

    @property
    def size(self) -> int:  # type: ignore[override]
        """r, rows per knot."""
        return self.lower.shape[0]

    def value(self, data: "HorizonData") -> np.ndarray:
        """:math:`c_j` at the knots covered, shape (K, r)."""
        return self.blocks(data)[0]

    def violation(self, data: "HorizonData") -> np.ndarray:
        r"""Violation :math:`\max(c - u, l - c, 0)` per row, shape (K, r)."""
        c = self.value(data)
        return np.maximum(np.maximum(c - self.upper, self.lower - c), 0.0)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(lower={self.lower.tolist()}, upper={self.upper.tolist()})"


class TorqueLimit(Constraint, CompiledTerm):
    r"""Torque box :math:`|u_{j-1}| \le \tau_{max}` [N·m], eq. (9) with D = [I, −I]ᵀ.

    Args:
        tau_max: Bound per actuated joint [N·m], shape (nu,) or a scalar.
        nu: Number of actuated joints.
    """

    name = "torque"
    box = True
    kind = CONTROLS

    def __init__(self, tau_max, nu: int = 2) -> None:
        self._tau_max = _bound("tau_max", tau_max, nu)

    @property
    def tau_max(self) -> np.ndarray:
        """The bound [N·m], read-only: a new limit is a new ``TorqueLimit``."""
        return self._tau_max

    @property
    def lower(self) -> np.ndarray:
        return -self.tau_max

    @property
    def upper(self) -> np.ndarray:
        return self.tau_max


class FixedBounds(Constraint):
    """A constraint whose bounds are arrays fixed at construction, ``_lower`` and ``_upper``."""

    _lower: np.ndarray
    _upper: np.ndarray

    @property
    def lower(self) -> np.ndarray:
        return self._lower

    @property
    def upper(self) -> np.ndarray:
        return self._upper


class _StateBox(FixedBounds, CompiledTerm):
    """Bounds on some of the state's coordinates, at every knot."""

    kind = STATES

    def __init__(self, lower, upper, offset: int, size: int) -> None:
        lower = np.broadcast_to(np.asarray(lower, dtype=float), (size,))
        upper = np.broadcast_to(np.asarray(upper, dtype=float), (size,))
        if np.any(np.isnan(lower)) or np.any(np.isnan(upper)) or np.any(lower >= upper):
            raise ParamsError(f"{self.name}.lower", lower.tolist(), f"must be below upper = {upper.tolist()}")
        # Rows with no bound at all are left out of the QP.
        self.rows = np.flatnonzero(np.isfinite(lower) | np.isfinite(upper))
        self._lower, self._upper = lower[self.rows].copy(), upper[self.rows].copy()
        self.offset = offset
        self._columns = (offset + self.rows).astype(np.int64)
        for array in (self._lower, self._upper, self._columns):
            array.setflags(write=False)

    def parameters(self) -> tuple[np.ndarray, np.ndarray]:
        return NO_TARGET, self._columns


class JointPositionLimit(_StateBox):
    r"""Joint angle bounds :math:`\theta_{min} \le \theta_j \le \theta_{max}` [rad], eq. (8).

    Args:
        q_lower, q_upper: Bounds [rad], shape (nq,); ±inf where none.
    """

    name = "joint_position"

    def __init__(self, q_lower, q_upper) -> None:
        size = np.asarray(q_lower).size
        super().__init__(q_lower, q_upper, offset=0, size=size)


class JointVelocityLimit(_StateBox):
    r"""Joint speed bounds :math:`|\dot\theta_j| \le \dot\theta_{max}` [rad/s].

    Args:
        v_max: Bounds [rad/s], shape (nv,); inf where none.
    """

    name = "joint_velocity"

    def __init__(self, v_max) -> None:
        v_max = np.asarray(v_max, dtype=float)
        if np.any(np.isnan(v_max)) or np.any(v_max <= 0):
            raise ParamsError("v_max", v_max.tolist(), "must be > 0 [rad/s]")
        super().__init__(-v_max, v_max, offset=v_max.size, size=v_max.size)


__all__ = ["Constraint", "JointPositionLimit", "JointVelocityLimit", "TorqueLimit"]
