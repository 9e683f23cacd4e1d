r"""Constraints of the horizon problem: rows :math:`l \le c(x_j, u_{j-1}) \le u` per knot.

Eq. (8)–(9) of the paper write the limits as :math:`Cx \le c` and :math:`Du \le d`;
here each :class:`Constraint` gives, for the knots :math:`j = 1..N` it covers, a
value :math:`c_j` of r rows, its Jacobians in :math:`x_j` and :math:`u_{j-1}`, and
constant bounds :math:`l \le c_j \le u` (±inf where absent), as pink's ``Limit``
gives its :math:`(G, h)`. The base class linearises them into rows of the condensed
QP in the step :math:`\Delta` of the controls:

.. math::

    l - c_j \le \frac{\partial c_j}{\partial z}\Delta \le u - c_j .

A constraint with ``box = True`` bounds the controls themselves (its rows are
:math:`u_{j-1}`); the horizon passes those as the QP's variable bounds. Obstacles and
grasp switches will come as new subclasses.
"""

from __future__ import annotations

import abc
from typing import TYPE_CHECKING, Optional

import numpy as np

from brachio.exceptions import ParamsError

if TYPE_CHECKING:  # pragma: no cover
    from .horizon import HorizonData


def _bound(name: str, value, size: int) -> np.ndarray:
    array = np.broadcast_to(np.asarray(value, dtype=float), (size,)).copy()
    if np.any(np.isnan(array)) or np.any(array <= 0):
        raise ParamsError(name, np.asarray(value).tolist(), "must be > 0 (inf for none)")
    array.setflags(write=False)  # fixed: HorizonProblem keeps the control bounds it derives
    return array


class Constraint(abc.ABC):
    """Rows :math:`l \\le c_j \\le u` at every knot j = 1..N.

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

    @abc.abstractmethod
    def value(self, data: "HorizonData") -> np.ndarray:
        """:math:`c_j` for j = 1..N, shape (N, r)."""

    @abc.abstractmethod
    def jacobians(self, data: "HorizonData") -> tuple[Optional[np.ndarray], Optional[np.ndarray]]:
        """``(∂c/∂x_j or None, ∂c/∂u_{j-1} or None)`` at the knots j = 1..N.

        ``∂c/∂x_j`` has shape (N, r, k): the derivatives in the first k ≤ nx
        coordinates of :math:`x_j` (the others are zero). ``∂c/∂u_{j-1}`` has shape
        (N, r, nu). Either may be one (r, k) or (r, nu) matrix, the same at every knot.
        """

    def compiled(self) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """``(state columns, lower, upper)`` of a bound on state coordinates, for the
        compiled path (:mod:`controllers.kernels`), or None (the default) for other rows."""
        return None

    def violation(self, data: "HorizonData") -> np.ndarray:
        r"""Violation :math:`\max(c - u, l - c, 0)` per row, shape (N, r)."""
        c = self.value(data)
        return np.maximum(np.maximum(c - self.upper, self.lower - c), 0.0)

    def qp_inequalities(self, data: "HorizonData") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r"""Rows of the condensed QP in the step :math:`\Delta`, knot-major.

        Returns:
            ``(C, l, u)`` of shapes (N·r, N·nu), (N·r,), (N·r,).
        """
        c = self.value(data)
        jx, ju = self.jacobians(data)
        N, r = c.shape
        n_z = data.us.size
        if jx is not None:
            G = jx @ data.sensitivity[:, : jx.shape[-1]]
        else:
            G = np.zeros((N, r, n_z))
        if ju is not None:
            nu = ju.shape[-1]
            idx = np.arange(N)
            G.reshape(N, r, N, nu)[idx, :, idx, :] += ju
        return G.reshape(N * r, n_z), (self.lower - c).reshape(-1), (self.upper - c).reshape(-1)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(lower={self.lower.tolist()}, upper={self.upper.tolist()})"


class TorqueLimit(Constraint):
    r"""Torque box :math:`|u_{j-1}| \le \tau_{max}` [N·m], eq. (9) with D = [I, −I]ᵀ.

    Args:
        tau_max: Bound per actuated joint [N·m], shape (nu,) or a scalar.
        nu: Number of actuated joints.
    """

    name = "torque"
    box = True

    def __init__(self, tau_max, nu: int = 2) -> None:
        self._tau_max = _bound("tau_max", tau_max, nu)
        self._eye = np.eye(self._tau_max.shape[0])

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

    def value(self, data: "HorizonData") -> np.ndarray:
        return data.us

    def jacobians(self, data: "HorizonData"):
        return None, self._eye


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


class _StateBox(FixedBounds):
    """Bounds on some of the state's coordinates, at every knot."""

    def __init__(self, lower, upper, offset: int, size: int) -> None:
        lower = np.broadcast_to(np.asarray(lower, dtype=float), (size,))
        upper = np.broadcast_to(np.asarray(upper, dtype=float), (size,))
        if np.any(np.isnan(lower)) or np.any(np.isnan(upper)) or np.any(lower >= upper):
            raise ParamsError(f"{self.name}.lower", lower.tolist(), f"must be below upper = {upper.tolist()}")
        # Rows with no bound at all are left out of the QP.
        self.rows = np.flatnonzero(np.isfinite(lower) | np.isfinite(upper))
        self._lower, self._upper = lower[self.rows].copy(), upper[self.rows].copy()
        for bound in (self._lower, self._upper):
            bound.setflags(write=False)  # fixed: the compiled path keeps a packed copy
        self.offset = offset
        # ∂c/∂x_j selects the bounded coordinates: the same (r, k) matrix at every knot,
        # over the first k = offset + last row + 1 coordinates of the state.
        columns = offset + self.rows
        width = int(columns.max()) + 1 if columns.size else 0
        self._selection = np.zeros((self.rows.size, width))
        self._selection[np.arange(self.rows.size), columns] = 1.0
        contiguous = columns.size and np.all(np.diff(columns) == 1)
        self._columns = slice(int(columns[0]), int(columns[-1]) + 1) if contiguous else columns
        self._compiled = (columns.astype(np.int64), self._lower, self._upper)

    def compiled(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self._compiled

    def value(self, data: "HorizonData") -> np.ndarray:
        return data.xs[1:, self._columns]

    def jacobians(self, data: "HorizonData"):
        return self._selection, None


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
