"""The record of a simulated run: states, controls, hand path and per-step solve stats."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from .exceptions import BrachioError


@dataclass
class Trajectory:
    """A closed-loop run sampled every ``dt``.

    K is the number of sampling intervals, C the number of control calls.

    Attributes:
        t: Sample times [s], shape (K+1,).
        q: Joint angles θ [rad], shape (K+1, nq).
        v: Joint velocities θ̇ [rad/s], shape (K+1, nv).
        u: Actuated torques [N·m] applied over [t[k], t[k+1]), shape (K, nu).
        ee: Planar end-effector position (x, y) [m], shape (K+1, 2).
        ee_vel: Planar end-effector velocity [m/s], shape (K+1, 2).
        control_t: Times of the control calls [s], shape (C,).
        stats: Per control call, named arrays of shape (C,): whatever the controller
            reported (``cost``, ``solve_time`` [s], ``status``, ...), plus
            ``fallback`` (bool) and ``clipped`` (bool: the plant saturated the torque).
        status: ``"ok"``, or why the run stopped early (``"diverged: ..."``).
        meta: Plain settings of the run (dt, control interval, substeps, ...).
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    u: np.ndarray
    ee: np.ndarray
    ee_vel: np.ndarray
    control_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    stats: dict[str, np.ndarray] = field(default_factory=dict)
    status: str = "ok"
    meta: dict[str, Any] = field(default_factory=dict)

    _ARRAYS = ("t", "q", "v", "u", "ee", "ee_vel", "control_t")

    @property
    def x(self) -> np.ndarray:
        """States (θ, θ̇), shape (K+1, nq + nv)."""
        return np.hstack([self.q, self.v])

    @property
    def duration(self) -> float:
        """Simulated time [s]."""
        return float(self.t[-1] - self.t[0]) if len(self.t) else 0.0

    @property
    def failed_steps(self) -> np.ndarray:
        """Indices of the control calls that fell back instead of using a fresh solve."""
        fallback = self.stats.get("fallback")
        if fallback is None:
            return np.zeros(0, dtype=int)
        return np.flatnonzero(np.asarray(fallback, dtype=bool))

    @property
    def failures(self) -> list[str]:
        """Why the run failed, one line each (:func:`brachio.verdict.failures`); empty on success."""
        from .verdict import failures

        return failures(self)

    @property
    def success(self) -> bool:
        """True when the run went to the end without diverging, without more than
        :data:`brachio.verdict.MAX_FALLBACK_FRACTION` of its calls falling back, and
        with every recorded limit kept (:mod:`brachio.verdict`)."""
        return not self.failures

    def save(self, path: str | PathLike) -> Path:
        """Write the trajectory to a ``.npz`` file (no pickles) and return its path.

        Arrays ``t, q, v, u, ee, ee_vel, control_t`` are stored under their names and
        each stat under its own name (``cost``, ``solve_time``, ...).
        """
        path = Path(path)
        arrays = {name: getattr(self, name) for name in self._ARRAYS}
        clash = set(arrays) & set(self.stats)
        if clash:
            raise BrachioError(f"stats {sorted(clash)} would overwrite trajectory arrays")
        arrays.update(self.stats)
        header = {"status": self.status, "meta": self.meta, "stats": sorted(self.stats)}
        arrays["header"] = np.array(json.dumps(header))
        with open(path, "wb") as file:  # np.savez would append .npz to other suffixes
            np.savez(file, **arrays)
        return path

    @classmethod
    def load(cls, path: str | PathLike) -> "Trajectory":
        """Read a trajectory written by :meth:`save`."""
        with np.load(path, allow_pickle=False) as data:
            if "header" not in data:
                raise BrachioError(f"{path} is not a brachio trajectory: no 'header' array")
            header = json.loads(str(data["header"]))
            arrays = {name: data[name] for name in cls._ARRAYS}
            stats = {name: data[name] for name in header["stats"]}
        return cls(**arrays, stats=stats, status=header["status"], meta=header["meta"])
