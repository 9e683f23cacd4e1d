r"""The built-in terms' rows, compiled once: a frame's position or velocity, the controls, state coordinates.

A built-in term is one of four kinds of rows per knot j,

- ``FRAME_POSITION``: :math:`r_j = X_j - t`, :math:`\partial r/\partial x_j = [J_j, 0]`;
- ``FRAME_VELOCITY``: :math:`r_j = \dot X_j`, :math:`\partial r/\partial x_j = [\partial\dot X_j/\partial\theta, J_j]`;
- ``CONTROLS``: :math:`r_j = u_{j-1}`, :math:`\partial r/\partial u_{j-1} = I`;
- ``STATES``: :math:`r_j = x_j[c]` for the state columns c, :math:`\partial r/\partial x_j = e_c^T`,

each written by one compiled function below (:func:`frame_rows`, :func:`control_rows`,
:func:`state_rows`). A term (:class:`~controllers.terms.CompiledTerm`) states its kind and its parameters
(a target, columns); :func:`fill_rows` writes the rows of any list of such terms in one compiled call, so
that a horizon's built-in terms cost one dispatch per point instead of one Python call
and one dispatch each (``docs/speed.md``). A compiled term's own :meth:`~controllers.terms.Term.fill` is the same call for that
term alone.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Sequence

import numpy as np

from .kernels import jit
from .knots import check_frame

if TYPE_CHECKING:  # pragma: no cover
    from .knots import HorizonData
    from .terms import CompiledTerm

FRAME_POSITION, FRAME_VELOCITY, CONTROLS, STATES = 0, 1, 2, 3

_NO_JACOBIAN = np.zeros((0, 2, 0))
NO_TARGET = np.zeros(2)
NO_TARGET.setflags(write=False)
NO_COLUMNS = np.zeros(0, dtype=np.int64)
NO_COLUMNS.setflags(write=False)


@jit
def frame_rows(V, target, J1, J2, first, start, jacobians, out):  # pragma: no cover - compiled
    r"""Rows :math:`r_j = V_j - t`, :math:`\partial r/\partial x_j = [J_{1,j}, J_{2,j}, 0]` of the knots ``first``..N − 1 (rows of V).

    A frame's position :math:`X - X_{ref}` (J1 = J, J2 of width 0) or velocity
    :math:`\dot X` (t = 0, J1 = ∂Ẋ/∂θ, J2 = J): the Jacobians' columns are the state's first ones.
    """
    row = start
    k1, k2 = J1.shape[2], J2.shape[2]
    for j in range(first, V.shape[0]):
        for a in range(2):
            out[row, 0] = V[j, a] - target[a]
            if jacobians:
                for c in range(1, out.shape[1]):
                    out[row, c] = 0.0
                for c in range(k1):
                    out[row, 1 + c] = J1[j, a, c]
                for c in range(k2):
                    out[row, 1 + k1 + c] = J2[j, a, c]
            row += 1


@jit
def control_rows(us, first, start, jacobians, out):  # pragma: no cover - compiled
    r"""Rows :math:`r_j = u_{j-1}`, :math:`\partial r/\partial u_{j-1} = I` of the knots ``first``..N − 1 (rows of us)."""
    nu = us.shape[1]
    control = out.shape[1] - nu
    row = start
    for j in range(first, us.shape[0]):
        for a in range(nu):
            out[row, 0] = us[j, a]
            if jacobians:
                for c in range(1, out.shape[1]):
                    out[row, c] = 0.0
                out[row, control + a] = 1.0
            row += 1


@jit
def state_rows(xs, columns, first, start, jacobians, out):  # pragma: no cover - compiled
    r"""Rows :math:`r_j = x_j[c]`, :math:`\partial r/\partial x_j = e_c^T` for the state columns c, knots ``first`` + 1..N."""
    row = start
    for j in range(first + 1, xs.shape[0]):
        for i in range(columns.shape[0]):
            out[row, 0] = xs[j, columns[i]]
            if jacobians:
                for c in range(1, out.shape[1]):
                    out[row, c] = 0.0
                out[row, 1 + columns[i]] = 1.0
            row += 1


@jit
def fill_rows(count, spec, targets, xs, us, X, Xdot, J, dXdot_dq, jacobians, out):  # pragma: no cover
    r"""The rows of terms 0..count − 1 of the kinds of the module docstring into ``out`` (one call for all).

    Term g: kind ``spec[g, 0]``, first row ``spec[g, 1]``, first knot ``spec[g, 2]``
    (0, or N − 1 for a terminal term), state columns ``spec[g, 4 : 4 + spec[g, 3]]``
    (``STATES``), target ``targets[g]`` (frame positions). The frame is the hand
    (X, Ẋ, J, ∂Ẋ/∂θ of shapes (N, 2), (N, 2), (N, 2, nq), (N, 2, nq); the Jacobians
    of shape (0, 2, 0) without ``jacobians``).
    """
    none = np.zeros((0, 2, 0))
    for g in range(count):
        kind, start, first = spec[g, 0], spec[g, 1], spec[g, 2]
        if kind == FRAME_POSITION:
            frame_rows(X, targets[g], J, none, first, start, jacobians, out)
        elif kind == FRAME_VELOCITY:  # without jacobians, J and ∂Ẋ/∂θ are the empty ones already
            frame_rows(Xdot, targets[g], dXdot_dq, J, first, start, jacobians, out)
        elif kind == CONTROLS:
            control_rows(us, first, start, jacobians, out)
        else:
            state_rows(xs, spec[g, 4 : 4 + spec[g, 3]], first, start, jacobians, out)


@dataclass(frozen=True, eq=False)
class Group:
    """The arguments of :func:`fill_rows` for a list of compiled terms (see there).

    A term is read through its ``kind``, ``frame`` and ``parameters()``
    (:class:`~controllers.terms.CompiledTerm`).
    """

    spec: np.ndarray
    targets: np.ndarray

    @classmethod
    def of(cls, terms: Sequence["CompiledTerm"], starts: Sequence[int], firsts: Sequence[int]) -> "Group":
        """The group of ``terms`` with their first rows and first knots.

        Raises:
            ParamsError: A term's frame is not one the rollouts carry (:meth:`HorizonData.frame`).
        """
        parameters = [term.parameters() for term in terms]
        for term in terms:
            if term.kind in (FRAME_POSITION, FRAME_VELOCITY):
                check_frame(term.frame)
        width = max([0] + [columns.shape[0] for _, columns in parameters])
        spec = np.zeros((len(terms), 4 + width), dtype=np.int64)
        for g, (term, (_, columns)) in enumerate(zip(terms, parameters)):
            spec[g, :4] = term.kind, starts[g], firsts[g], columns.shape[0]
            spec[g, 4 : 4 + columns.shape[0]] = columns
        targets = np.array([target for target, _ in parameters], dtype=float).reshape(len(terms), 2)
        return cls(spec=spec, targets=targets)

    def fill(self, data: "HorizonData", out: np.ndarray, jacobians: bool, count: int | None = None) -> None:
        """The rows of the group's first ``count`` terms (all when None) at ``data`` into ``out``."""
        n = self.spec.shape[0] if count is None else count
        if n:
            J, D = (data.J, data.dXdot_dq) if jacobians else (_NO_JACOBIAN, _NO_JACOBIAN)
            fill_rows(n, self.spec, self.targets, data.xs, data.us, data.X, data.Xdot, J, D, jacobians, out)


__all__ = ["CONTROLS", "FRAME_POSITION", "FRAME_VELOCITY", "Group", "STATES", "fill_rows"]
