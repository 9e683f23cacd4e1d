r"""The knot data of a horizon: what a term reads at each knot j = 1..N.

A term (:mod:`controllers.terms`) states its residual and Jacobians from a knot's state
:math:`x_j`, the control :math:`u_{j-1}` and the kinematics of the frames it names
(:meth:`HorizonData.frame`). The rollouts fill the kinematics of the hand frame
``"swing_hand"`` (``docs/design.md``, frames); a term asking for another frame gets a
:class:`~brachio.exceptions.ParamsError` naming it until the rollouts carry that frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Protocol

import numpy as np

from brachio.exceptions import ParamsError

HAND = "swing_hand"


class FrameData(Protocol):
    """A frame's planar kinematics at the knots 1..N (index j − 1), as :meth:`HorizonData.frame` gives it.

    Attributes:
        X: Positions (x, y) [m], shape (N, 2).
        Xdot: Velocities [m/s], shape (N, 2).
        J: Jacobians ∂X/∂θ [m/rad], shape (N, 2, nq), or None without derivatives.
        dXdot_dq: ∂Ẋ/∂θ [m/(rad·s)], shape (N, 2, nq), or None without derivatives.
    """

    X: np.ndarray
    Xdot: np.ndarray
    J: Optional[np.ndarray]
    dXdot_dq: Optional[np.ndarray]


@dataclass
class HorizonData:
    """A rollout of the horizon and its derivatives (from ``rollout(..., derivatives=True)`` or :meth:`HorizonProblem.linearize`).

    Knot arrays cover j = 1..N (index j − 1) unless said otherwise.

    Attributes:
        x0: Initial state (θ, θ̇) [rad, rad/s], shape (nx,).
        us: Controls :math:`u_0..u_{N-1}` [N·m], shape (N, nu).
        xs: States :math:`x_0..x_N`, shape (N+1, nx).
        X: Hand positions (x, y) [m], shape (N, 2).
        Xdot: Hand velocities [m/s], shape (N, 2).
        J: Hand Jacobians ∂X/∂θ [m/rad], shape (N, 2, nq).
        dXdot_dq: ∂Ẋ/∂θ [m/(rad·s)], shape (N, 2, nq).
        A, B: Step Jacobians at knots 0..N−1, shapes (N, nx, nx), (N, nx, nu).
        sensitivity: :math:`S_j = \\partial x_j/\\partial z`, shape (N, nx, N·nu).
        free_rows: Rows of the QP's C that no decision can change (bool, (m,)).
        violation: Violations of the QP's rows at this point, in their order, 0 on
            the free rows (as :meth:`HorizonProblem.violation` gives them), (m,).
        linearized: True once the derivatives are filled.
        cost: :math:`\\Phi` at this point, from its linearisation (:meth:`HorizonProblem.linearize`);
            None before.
        blocks: The terms' per-knot blocks at this point (:func:`controllers.terms.evaluate`),
            kept so that the cost, the KKT test and the QP at one point evaluate the
            terms once.
    """

    x0: np.ndarray
    us: np.ndarray
    xs: np.ndarray
    X: np.ndarray
    Xdot: np.ndarray
    J: Optional[np.ndarray] = None
    dXdot_dq: Optional[np.ndarray] = None
    A: Optional[np.ndarray] = None
    B: Optional[np.ndarray] = None
    sensitivity: Optional[np.ndarray] = None
    free_rows: Optional[np.ndarray] = None
    violation: Optional[np.ndarray] = None
    linearized: bool = False
    cost: Optional[float] = None
    blocks: Optional[tuple] = None

    @property
    def horizon(self) -> int:
        """N."""
        return self.us.shape[0]

    @property
    def nx(self) -> int:
        """State dimension."""
        return self.xs.shape[1]

    @property
    def nq(self) -> int:
        """Number of joint angles."""
        return self.xs.shape[1] // 2

    @property
    def derivatives(self) -> bool:
        """True when the step and frame Jacobians are filled."""
        return self.A is not None and self.J is not None

    def frame(self, name: str) -> FrameData:
        """The kinematics of the frame ``name`` at the knots 1..N.

        Raises:
            ParamsError: The rollouts carry no frame of that name.
        """
        check_frame(name)
        return self  # the hand's arrays are the data's own (nothing made: terms ask at every point)


def check_frame(name: str) -> None:
    """Nothing when the rollouts carry the frame ``name``.

    Raises:
        ParamsError: They do not.
    """
    if name != HAND:
        raise ParamsError("frame", name, f"is not a frame of the rollouts (they carry {HAND!r})")


__all__ = ["FrameData", "HAND", "HorizonData", "check_frame"]
