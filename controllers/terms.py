r"""The one form of a horizon term: its residual and Jacobians per knot, written into shared blocks.

Every cost term and every constraint of the horizon is a :class:`Term`. At each knot
:math:`j` it covers (all of 1..N, or the last alone for a terminal term) it states, once,

.. math::

    r_j \in \mathbb R^m, \qquad
    \frac{\partial r_j}{\partial x_j} \in \mathbb R^{m\times n_x}, \qquad
    \frac{\partial r_j}{\partial u_{j-1}} \in \mathbb R^{m\times n_u},

from the knot data (:class:`~controllers.knots.HorizonData`: the state, the control and
the kinematics of the frames it names). :meth:`Term.fill` writes them as rows of one
block array ``out`` of shape (rows, 1 + nx + nu): column 0 the residual, columns
1..nx its state Jacobian, the last nu its control Jacobian, knot-major from row
``start``. The horizon lays every term's rows out in one such array
(:class:`Layout`), evaluates them once per rollout (:func:`evaluate`), and one compiled
condensing (:mod:`controllers.condensing`) turns the blocks of every term, built-in or
new, into the QP: a cost term's weight :math:`W = L^TL` scales its rows there, a
constraint's bounds :math:`l \le r_j \le u` bound them.

A new term is a subclass in one file with ``size``, ``terminal`` and :meth:`Term.fill`
(the built-in terms call one compiled function there, vectorised over the knots);
:mod:`controllers.clearance` is one. Terms are immutable: the problem replaces them
(:meth:`HorizonProblem.set_target`, :meth:`HorizonProblem.replace_term`).
"""

from __future__ import annotations

import abc
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from . import rows
from .knots import HAND

if TYPE_CHECKING:  # pragma: no cover
    from .knots import HorizonData


class Term(abc.ABC):
    """A residual of ``size`` rows per knot with its Jacobians, at every knot or the last.

    Attributes:
        name: Short name, used in reports and error messages.
        size: m, rows per knot.
        terminal: True for a term on the last knot only.
    """

    name: str = "term"
    size: int = 1
    terminal: bool = False

    def knots(self, horizon: int) -> int:
        """K, the number of knots covered."""
        return 1 if self.terminal else horizon

    @abc.abstractmethod
    def fill(self, data: "HorizonData", out: np.ndarray, start: int, jacobians: bool) -> None:
        r"""Write the rows of the K knots covered into ``out[start : start + K·m]``, knot-major.

        Row ``start + k·m + a`` is row a of the k-th knot covered: column 0
        :math:`r_{j,a}`, columns 1..nx :math:`\partial r_{j,a}/\partial x_j`, the last nu
        :math:`\partial r_{j,a}/\partial u_{j-1}`. Every column is written when
        ``jacobians`` (zeros included); only column 0 otherwise (``data`` may then have
        no derivatives).
        """

    def blocks(self, data: "HorizonData") -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
        r"""``(r, ∂r/∂x, ∂r/∂u)`` of shapes (K, m), (K, m, nx), (K, m, nu); the Jacobians None without derivatives."""
        K, m, nx, nu = self.knots(data.horizon), self.size, data.nx, data.us.shape[1]
        out = np.empty((K * m, 1 + nx + nu))
        jacobians = data.derivatives
        self.fill(data, out, 0, jacobians)
        out = out.reshape(K, m, -1)
        if not jacobians:
            return out[:, :, 0], None, None
        return out[:, :, 0], out[:, :, 1 : 1 + nx], out[:, :, 1 + nx :]


class CompiledTerm(Term):
    """A term whose rows are one of the compiled kinds of :mod:`controllers.rows`, filled by :func:`~controllers.rows.fill_rows`.

    Subclasses set ``kind`` (a kind of :mod:`controllers.rows`) and, where the kind has
    them, override :meth:`parameters`. A :class:`Layout` fills every such term of a
    horizon in one call.
    """

    kind: int = rows.CONTROLS
    frame: str = HAND

    def parameters(self) -> tuple[np.ndarray, np.ndarray]:
        """``(target, columns)``: the frame target (2,) [m] and the state columns (int, (m,)) of the rows."""
        return rows.NO_TARGET, rows.NO_COLUMNS

    def fill(self, data: "HorizonData", out: np.ndarray, start: int, jacobians: bool) -> None:
        first = data.us.shape[0] - 1 if self.terminal else 0
        rows.Group.of([self], [start], [first]).fill(data, out, jacobians)


@dataclass(frozen=True, eq=False)
class Layout:
    r"""Where each term's rows lie in the block array of a horizon, costs first, then constraints.

    Attributes:
        costs: The cost terms, in the problem's order.
        constraints: The non-box constraints, in the problem's order (the QP's row order).
        index: (3, T + 1) integers: row 0 each term's first row (and the total at T),
            row 1 its first knot (0, or N − 1 for a terminal term), row 2 its size m.
        L: The cost terms' weight roots :math:`W = L^TL`, zero-padded, (T_c, m, m).
        lower, upper: Each constraint row's bounds, in the QP's row order, (rows_c,).
        n_costs: T_c.
        n_rows: The QP's rows of C (the constraints' rows).
        width: 1 + nx + nu.
        compiled: The compiled terms (:class:`CompiledTerm`), costs first, as one
            :class:`~controllers.rows.Group`: filled in one call.
        compiled_costs: How many of them are costs.
        fills: ``(term.fill, first row)`` of every other term, costs first.
        other_costs: How many of those are costs.
        shape: The block array's shape (rows, width).
    """

    costs: tuple
    constraints: tuple
    index: np.ndarray
    L: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    n_costs: int
    n_rows: int
    width: int
    compiled: rows.Group
    compiled_costs: int
    fills: tuple
    other_costs: int
    shape: tuple

    @classmethod
    def of(cls, costs, constraints, horizon: int, nx: int, nu: int) -> "Layout":
        """The layout of ``costs`` and ``constraints`` over ``horizon`` knots."""
        terms = list(costs) + list(constraints)
        index = np.zeros((3, len(terms) + 1), dtype=np.int64)
        for t, term in enumerate(terms):
            K = term.knots(horizon)
            index[1, t], index[2, t] = horizon - K, term.size
            index[0, t + 1] = index[0, t] + K * term.size
        m = max([1] + [term.size for term in costs])
        L = np.zeros((len(costs), m, m))
        for t, term in enumerate(costs):
            L[t, : term.size, : term.size] = term.sqrt
        bounds = [
            (np.tile(c.lower, c.knots(horizon)), np.tile(c.upper, c.knots(horizon))) for c in constraints
        ]
        lower = np.concatenate([b[0] for b in bounds]) if bounds else np.zeros(0)
        upper = np.concatenate([b[1] for b in bounds]) if bounds else np.zeros(0)
        n_costs = len(costs)
        compiled = [t for t, term in enumerate(terms) if isinstance(term, CompiledTerm)]
        others = [t for t, term in enumerate(terms) if not isinstance(term, CompiledTerm)]
        return cls(
            costs=tuple(costs),
            constraints=tuple(constraints),
            index=index,
            L=L,
            lower=lower.astype(float),
            upper=upper.astype(float),
            n_costs=n_costs,
            n_rows=int(index[0, -1] - index[0, n_costs]),
            width=1 + nx + nu,
            compiled=rows.Group.of([terms[t] for t in compiled], index[0, compiled], index[1, compiled]),
            compiled_costs=sum(t < n_costs for t in compiled),
            fills=tuple((terms[t].fill, int(index[0, t])) for t in others),
            other_costs=sum(t < n_costs for t in others),
            shape=(int(index[0, -1]), 1 + nx + nu),
        )


def evaluate(layout: Layout, data: "HorizonData", costs_only: bool = False) -> np.ndarray:
    """The block array of every term at ``data`` (with Jacobians when ``data`` has derivatives), kept on ``data``.

    Evaluated once per layout and point: the cost, the KKT test and the QP of one
    rollout share it. With ``costs_only``, the constraints' rows may be left unwritten
    (for :func:`controllers.condensing.cost_value` alone).
    """
    jacobians = data.derivatives
    kept = data.blocks
    if kept is not None and kept[0] is layout and (kept[1] or not jacobians) and (kept[2] or costs_only):
        return kept[3]
    out = np.empty(layout.shape)
    layout.compiled.fill(data, out, jacobians, layout.compiled_costs if costs_only else None)
    fills = layout.fills[: layout.other_costs] if costs_only else layout.fills
    for fill, start in fills:
        fill(data, out, start, jacobians)
    data.blocks = (layout, jacobians, not costs_only, out)
    return out


__all__ = ["CompiledTerm", "Layout", "Term", "evaluate"]
