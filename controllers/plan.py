"""The result of one horizon: its :class:`Plan` and the NLP's :class:`KKT` residuals there."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from os import PathLike
from pathlib import Path
from typing import Optional

import numpy as np

from brachio.exceptions import FileFormatError
from brachio.io import load_npz, save_npz

from .knots import HorizonData
from .kkt import qp_kkt
from .qp import QP
from .stage_qp import StageQP

@dataclass
class KKT:
    """KKT residuals of the horizon NLP at a point, with given multipliers.

    Attributes:
        stationarity: :math:`\\|\\nabla\\Phi + C^Tw + w_b\\|_\\infty` [cost/(N·m)].
        primal: Largest constraint violation (rad, rad/s or N·m).
        complementarity: Largest :math:`|w_i|` times its row's slack.
    """

    stationarity: float = math.inf
    primal: float = math.inf
    complementarity: float = math.inf

    def ok(self, tolerance: float) -> bool:
        """True when all three residuals are at most ``tolerance``."""
        return max(self.stationarity, self.primal, self.complementarity) <= tolerance


@dataclass
class Plan:
    """The solution of one horizon.

    Attributes:
        xs: Predicted states :math:`x_0..x_N` [rad, rad/s], shape (N+1, nx).
        us: Planned torques :math:`u_0..u_{N-1}` [N·m], shape (N, nu).
        X: Predicted hand positions at knots 1..N [m], shape (N, 2).
        cost: :math:`\\Phi` of eq. (20) at the plan [cost].
        kkt: The NLP's KKT residuals (at the last linearisation point).
        status: ``"converged"``, ``"max_iter"``, ``"stalled"`` (line search gave
            up), ``"rti"`` (one iteration by design) or ``"fallback"``.
        iterations: SQP iterations (QPs solved).
        qp_status: Status of the last QP.
        w, w_box: Last QP's multipliers, for warm starts.
        soft_qps: QPs of the call solved in their soft (elastic) form, or (with clearance rows) whose violated rows kept a slack.
        slack: Largest slack of those [rad or rad/s; m for a clearance]: how far the plan let a limit go.
        prepared: RTI only: the next call's linearisation point, the plan shifted by
            one control interval and integrated with its derivatives from the state it
            predicts then (:meth:`NMPC.solve`); not saved.
    """

    xs: np.ndarray
    us: np.ndarray
    X: np.ndarray
    cost: float
    kkt: KKT = field(default_factory=KKT)
    status: str = "converged"
    iterations: int = 0
    qp_status: str = ""
    w: Optional[np.ndarray] = None
    w_box: Optional[np.ndarray] = None
    prepared: Optional[HorizonData] = field(default=None, repr=False)
    soft_qps: int = 0
    slack: float = 0.0

    @property
    def u0(self) -> np.ndarray:
        """The control to apply now, eq. (17)."""
        return self.us[0]

    _ARRAYS = ("xs", "us", "X", "w", "w_box")

    def save(self, path: str | PathLike) -> Path:
        """Write the plan to a ``.npz`` file (no pickles, atomically), e.g. to replay a failed step."""
        arrays = {name: getattr(self, name) for name in self._ARRAYS if getattr(self, name) is not None}
        header = {
            "cost": self.cost,
            "kkt": asdict(self.kkt),
            "status": self.status,
            "iterations": self.iterations,
            "qp_status": self.qp_status,
            "soft_qps": self.soft_qps,
            "slack": self.slack,
        }
        return save_npz(path, arrays, header)

    @classmethod
    def load(cls, path: str | PathLike) -> "Plan":
        """Read a plan written by :meth:`save`.

        Raises:
            FileFormatError: The file is not a readable plan; the message names it.
        """
        arrays, header = load_npz(path)
        try:
            return cls(**{k: v for k, v in arrays.items() if k in cls._ARRAYS}, **{**header, "kkt": KKT(**header["kkt"])})
        except (TypeError, KeyError) as error:
            raise FileFormatError(path, f"is not a brachio plan ({type(error).__name__}: {error})") from None


def shift_controls(us: np.ndarray, shift: int) -> np.ndarray:
    """The plan ``us`` (N, nu) advanced by ``shift`` knots, its last control repeated into the freed ones."""
    N = us.shape[0]
    s = min(shift, N)
    out = np.empty_like(us)
    out[: N - s] = us[s:]
    out[N - s :] = us[-1]
    return out


def kkt_at(qp: QP | StageQP, violation: np.ndarray, w: np.ndarray | None, w_box: np.ndarray | None) -> KKT:
    """The NLP's KKT residuals at the linearisation point of ``qp``, with multipliers ``w``, ``w_box``
    (:func:`controllers.kkt.qp_kkt` at Δ = 0, whose rows' residuals are the violations;
    :meth:`StageQP.kkt_residuals`)."""
    if isinstance(qp, StageQP):
        return KKT(*qp.kkt_residuals(violation, w, w_box))
    return KKT(*qp_kkt(qp, None, w, w_box))


__all__ = ["KKT", "Plan", "kkt_at", "shift_controls"]
