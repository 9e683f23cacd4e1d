"""The record of a simulated run: states, controls, hand path and per-step solve stats."""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from .exceptions import BrachioError, FileFormatError
from .io import load_npz, save_npz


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
        grip: Travel runs only (:func:`brachio.travel.travel`): world (x, y) [m] of the
            holding grip per sample, shape (K+1, 2); None otherwise.
        grasp: Index of the held grasp point per sample, shape (K+1,); or None.
        hand: Which hand holds per sample (0: the support hand of the parameters), shape
            (K+1,); or None.
        events: Catches and misses in time order, each a mapping with ``kind``, ``time``
            [s], ``grasp``, ``hand``, ``hand_speed`` [m/s] and ``energy_lost`` [J].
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
    grip: np.ndarray | None = None
    grasp: np.ndarray | None = None
    hand: np.ndarray | None = None
    events: list[dict[str, Any]] = field(default_factory=list)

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
        """Write the trajectory to a ``.npz`` file (no pickles), atomically, and return its path.

        Every array field (``t, q, v, u, ee, ee_vel, control_t``, and any a later
        version adds) is stored under its name, each stat under its own name
        (``cost``, ``solve_time``, ...), and the other fields (``status``, ``meta``,
        ...) in the JSON header (:func:`brachio.io.save_npz`).
        """
        arrays: dict[str, np.ndarray] = {}
        header: dict[str, Any] = {}
        for f in fields(self):
            if f.name == "stats":
                continue
            value = getattr(self, f.name)
            if isinstance(value, np.ndarray):
                arrays[f.name] = value
            else:
                header[f.name] = value
        clash = set(arrays) & set(self.stats)
        if clash:
            raise BrachioError(f"stats {sorted(clash)} would overwrite trajectory arrays")
        arrays.update(self.stats)
        header["stats"] = sorted(self.stats)
        return save_npz(path, arrays, header)

    @classmethod
    def load(cls, path: str | PathLike) -> "Trajectory":
        """Read a trajectory written by :meth:`save` (by this version or an earlier one).

        Raises:
            FileFormatError: The file is not a readable ``.npz``, not a brachio
                trajectory, or its arrays are missing or of inconsistent shapes; the
                message names the file and what is wrong.
        """
        arrays, header = load_npz(path)
        if header is None:
            raise FileFormatError(path, "is not a brachio trajectory: no 'header' array")
        stat_names = header.get("stats", [])
        if not isinstance(stat_names, list) or not all(isinstance(n, str) for n in stat_names):
            raise FileFormatError(path, f"header 'stats' = {stat_names!r}: must be a list of names")
        kwargs: dict[str, Any] = {}
        for f in fields(cls):
            if f.name == "stats":
                continue
            if f.name in arrays and f.name not in stat_names:  # a stat may share a header field's name
                kwargs[f.name] = arrays[f.name]
            elif f.name in header:
                kwargs[f.name] = header[f.name]
            elif f.name in cls._ARRAYS[:6]:
                raise FileFormatError(path, f"is not a brachio trajectory: no {f.name!r} array")
        missing = [n for n in stat_names if n not in arrays]
        if missing:
            raise FileFormatError(path, f"stats {missing} are listed in its header but not stored")
        trajectory = cls(**kwargs, stats={name: arrays[name] for name in stat_names})
        _check_shapes(trajectory, path)
        return trajectory


def _check_shapes(trajectory: Trajectory, path: str | PathLike) -> None:
    """Raise FileFormatError unless the arrays of a loaded trajectory fit together."""
    t = np.asarray(trajectory.t)
    if t.ndim != 1 or t.size < 1:
        raise FileFormatError(path, f"t has shape {t.shape}: must be (K+1,) with K >= 0")
    samples = t.size
    expected = {"q": samples, "v": samples, "ee": samples, "ee_vel": samples, "u": samples - 1}
    for name, rows in expected.items():
        array = np.asarray(getattr(trajectory, name))
        if array.ndim != 2 or array.shape[0] != rows:
            raise FileFormatError(path, f"{name} has shape {array.shape}: must have {rows} rows, as t has {samples} samples")
    if trajectory.ee.shape[1] != 2 or trajectory.ee_vel.shape[1] != 2:
        raise FileFormatError(path, f"ee has shape {trajectory.ee.shape}: must be (K+1, 2)")
    if not isinstance(trajectory.meta, dict) or not isinstance(trajectory.status, str):
        raise FileFormatError(path, "header 'meta' must be an object and 'status' a string")
