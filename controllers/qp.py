r"""Quadratic programs as plain data, and their results.

A :class:`QP` is

.. math::

    \min_z \tfrac12 z^T H z + g^T z \quad \text{s.t.} \quad
    A z = b, \quad l \le C z \le u, \quad l_b \le z \le u_b,

every constraint block optional. A :class:`QPResult` holds a solution and the
multipliers of each block, with the sign convention of ProxSuite: the Lagrangian is
:math:`\tfrac12 z^THz + g^Tz + y^T(Az - b) + w^TCz + w_b^Tz`, so a multiplier is
positive on an active upper bound and negative on an active lower bound.

The backends that solve them, behind one interface, are in :mod:`controllers.solvers`.
This module knows nothing of robots, horizons or solvers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Optional

import numpy as np

from brachio.exceptions import ParamsError

from .kernels import all_finite
from .kkt import qp_kkt


@dataclass
class QP:
    """A convex QP in the form of the module docstring.

    Attributes:
        H: Hessian, symmetric positive semidefinite, shape (n, n).
        g: Linear term, shape (n,).
        C: Inequality matrix, shape (m, n), or None.
        l, u: Inequality bounds, shape (m,); ±inf where absent.
        lb, ub: Bounds on z, shape (n,), or None; ±inf where absent.
        A, b: Equality constraints, shapes (p, n) and (p,), or None.
    """

    H: np.ndarray
    g: np.ndarray
    C: Optional[np.ndarray] = None
    l: Optional[np.ndarray] = None
    u: Optional[np.ndarray] = None
    lb: Optional[np.ndarray] = None
    ub: Optional[np.ndarray] = None
    A: Optional[np.ndarray] = None
    b: Optional[np.ndarray] = None

    def __post_init__(self) -> None:
        n = self.g.shape[0]
        if self.H.shape != (n, n):
            raise ParamsError("QP.H", self.H.shape, f"must be ({n}, {n}) to match g")
        for name, matrix, lo, hi in (("C", self.C, self.l, self.u), ("A", self.A, self.b, self.b)):
            if matrix is None:
                continue
            if matrix.ndim != 2 or matrix.shape[1] != n:
                raise ParamsError(f"QP.{name}", matrix.shape, f"must have {n} columns")
            for vector in (lo, hi):
                if vector is None or vector.shape != (matrix.shape[0],):
                    raise ParamsError(f"QP.{name}", matrix.shape, "needs bounds with one entry per row")
        for name in ("lb", "ub"):
            vector = getattr(self, name)
            if vector is not None and vector.shape != (n,):
                raise ParamsError(f"QP.{name}", vector.shape, f"must have shape ({n},)")

    @classmethod
    def _of_shapes_known(cls, H, g, C, l, u, lb, ub, finite: bool) -> "QP":
        """A QP whose shapes its builder guarantees (:meth:`HorizonProblem.linearize`), without the checks (1 µs),
        and whether H, g and C are finite (:meth:`finite`), as the builder found."""
        qp = object.__new__(cls)
        qp.__dict__.update(H=H, g=g, C=C, l=l, u=u, lb=lb, ub=ub, A=None, b=None, _finite=finite)
        return qp

    def finite(self) -> bool:
        """True when H, g and C (if any) are finite (no NaN, no ±inf)."""
        known = self.__dict__.get("_finite")
        if known is not None:
            return known
        return all_finite(self.H, self.g) and (self.C is None or all_finite(self.C, self.g))

    @property
    def n(self) -> int:
        """Number of variables."""
        return self.g.shape[0]

    @property
    def n_in(self) -> int:
        """Number of inequality rows of C."""
        return 0 if self.C is None else self.C.shape[0]

    @property
    def n_eq(self) -> int:
        """Number of equality rows."""
        return 0 if self.A is None else self.A.shape[0]

    def objective(self, z: np.ndarray) -> float:
        r""":math:`\tfrac12 z^THz + g^Tz`."""
        return float(0.5 * z @ self.H @ z + self.g @ z)

    def save(self, path) -> None:
        """Write the QP to a ``.npz`` file (atomically, :func:`brachio.io.save_npz`), to replay a failing solve."""
        from brachio.io import save_npz

        save_npz(path, {k: v for k, v in self.__dict__.items() if v is not None and not k.startswith("_")})

    @classmethod
    def load(cls, path) -> "QP":
        """Read a QP written by :meth:`save` (a damaged file is a :class:`~brachio.exceptions.FileFormatError`)."""
        from brachio.io import load_npz

        return cls(**load_npz(path)[0])


@dataclass
class QPResult:
    """A QP's solution and multipliers, as qpsolvers' ``Solution``.

    Attributes:
        qp: The problem solved.
        found: True when the solver reports a solution (solved, or the closest
            primal-feasible solution of an infeasible QP, see ``status``).
        z: Primal solution, shape (n,), or None.
        y: Equality multipliers, shape (p,).
        w: Inequality multipliers of the rows of C, shape (m,).
        w_box: Multipliers of the bounds on z, shape (n,).
        iterations: Solver iterations.
        status: The solver's status, e.g. ``"solved"``, ``"closest_feasible"``,
            ``"max_iter"``, ``"primal_infeasible"``, ``"not_run"``.
        extras: Solver-specific figures (run time [s], residuals, ...).
    """

    qp: QP
    found: bool
    z: Optional[np.ndarray] = None
    y: Optional[np.ndarray] = None
    w: Optional[np.ndarray] = None
    w_box: Optional[np.ndarray] = None
    iterations: int = 0
    status: str = "not_run"
    extras: dict[str, Any] = field(default_factory=dict)

    def residuals(self) -> tuple[float, float, float]:
        r"""``(stationarity, primal, complementarity)`` at z (:func:`controllers.kkt.qp_kkt`, the one KKT residual); all ``inf`` without a solution.

        Stationarity :math:`\|Hz + g + A^Ty + C^Tw + w_b\|_\infty`; the largest violation
        :math:`\max(|Az-b|, [Cz-u]_+, [l-Cz]_+, ...)`; the largest :math:`|w_i|` times the
        distance of its row to the bound its sign selects (a positive multiplier belongs
        on the upper bound, a negative one on the lower, module docstring), so a
        multiplier of the wrong sign, or on a row off its bound, shows there.
        """
        if not self.found or self.z is None or not np.all(np.isfinite(self.z)):
            return math.inf, math.inf, math.inf
        return qp_kkt(self.qp, np.asarray(self.z, dtype=float), self.w, self.w_box, self.y)

    def primal_residual(self) -> float:
        """Largest constraint violation (:meth:`residuals`); ``inf`` without a solution."""
        return self.residuals()[1]

    def dual_residual(self) -> float:
        """Stationarity (:meth:`residuals`); ``inf`` without a solution."""
        return self.residuals()[0]

    def complementarity(self) -> float:
        """Complementarity (:meth:`residuals`); ``inf`` without a solution."""
        return self.residuals()[2]

    def is_optimal(self, eps_abs: float) -> bool:
        """True when both residuals are below ``eps_abs``."""
        return self.primal_residual() <= eps_abs and self.dual_residual() <= eps_abs
