r"""The gait layer: hand over hand along a line, one long-horizon NMPC swing at a time.

:class:`Brachiate` is one ``controller(t, x)`` for :func:`brachio.travel.travel`. It
knows the line, and after each catch (``on_grip``) it takes the new root's robot as its
prediction model and the next grasp point ahead, in the new root's local frame, as the
hand's target.

Each swing is the :meth:`NMPCSettings.reach` NMPC (RTI, N = 30 knots of 20 ms, RK4
prediction, terminal weights asking for the hand at the target at rest) in two phases:

1. ``"down"``: the hand's target is a *via point* below the grip, ``via_depth`` times
   the reach of the two arms down. A receding horizon of 0.6 s aimed straight at the
   grasp point ahead folds the swing arm onto the support arm and stops at the joint
   limit θ2 = ±π (seen: Table 1, 1 m spacing, hand 1 m short for ever); through the via
   point the swing arm goes under, as a pendulum, and carries the momentum forward.
2. ``"reach"``: once the hand is ahead of the grip by ``switch_ahead`` of the spacing,
   the target is the grasp point.

A swing that has not caught after ``timeout`` seconds is a miss: the layer starts the
swing again from phase 1 (it swings back and tries again), for ever, and counts the
retries. Past the last grasp point the hand is held at the via point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from brachio.exceptions import ParamsError
from brachio.line import Line

from .controller import Controller
from .nmpc import NMPC, NMPCSettings


@dataclass(frozen=True)
class BrachiateSettings:
    """Settings of the gait layer.

    Attributes:
        nmpc: The swing's NMPC (:meth:`NMPCSettings.reach` by default); its target is set here.
        via_depth: Depth of the via point below the grip, as a fraction of :math:`l_1 + l_2`.
        switch_ahead: The hand's x ahead of the grip, as a fraction of the spacing, at
            which the target becomes the grasp point.
        timeout: Time [s] after which a swing without a catch is started again.
    """

    nmpc: NMPCSettings = None  # type: ignore[assignment]
    approach: NMPCSettings = None  # type: ignore[assignment]
    via_depth: float = 0.9
    switch_ahead: float = -0.2
    timeout: float = 4.0
    forward_depth: float = 0.8
    reach_ahead: float = 0.6
    qp_max_iter: int = 100

    def __post_init__(self) -> None:
        if self.nmpc is None:
            object.__setattr__(self, "nmpc", NMPCSettings.reach())
        if self.approach is None:
            # Through the via points the hand is not asked to stop: no velocity weight,
            # so the swing keeps its momentum for the reach.
            object.__setattr__(self, "approach", replace(self.nmpc, R=(1e-4, 1e-4), R_terminal=None))
        for name in ("nmpc", "approach"):
            if not isinstance(getattr(self, name), NMPCSettings):
                raise ParamsError(name, getattr(self, name), "must be an NMPCSettings")
        for name, low, high in (("via_depth", 0.0, 1.0), ("switch_ahead", -1.0, 1.0)):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and low <= value <= high):
                raise ParamsError(name, value, f"must be in [{low}, {high}]")
        if not (isinstance(self.timeout, (int, float)) and math.isfinite(self.timeout) and self.timeout > 0):
            raise ParamsError("timeout", self.timeout, "must be > 0 [s]")


class Brachiate(Controller):
    """Travel along ``line``: pick the next grasp, swing to it, re-target after each catch.

    Args:
        line: The line.
        settings: :class:`BrachiateSettings` (defaults when omitted).

    Attributes:
        nmpc: The swing NMPC, built at the first ``on_grip``.
        phase: ``"down"``, ``"reach"`` or ``"hold"`` (no grasp ahead).
        retries: Swings started again after a timeout.
    """

    def __init__(self, line: Line, settings: BrachiateSettings | None = None) -> None:
        self.line = line
        self.settings = BrachiateSettings() if settings is None else settings
        self.nmpc: NMPC | None = None
        self.grip = None
        self.phase = "down"
        self.retries = 0
        self._swing_start = 0.0
        self._t = 0.0
        self._info: dict[str, Any] = {}

    def reset(self, x0: np.ndarray | None = None) -> None:
        """Forget the swing and the retries."""
        self.retries = 0
        self._swing_start = 0.0
        self._t = 0.0
        if self.nmpc is not None:
            self.nmpc.reset()

    def on_grip(self, grip) -> None:
        """A new grip (:class:`brachio.travel.Grip`): new prediction model, next grasp ahead."""
        self.grip = grip
        if self.nmpc is None:
            self.nmpc = NMPC(grip.robot, self.settings.nmpc)
            # A QP made infeasible by the ratchet can keep ProxSuite busy for minutes at
            # its default limit (seen): past this many iterations it is a failed call,
            # met by the NMPC's fallback and recorded.
            self.nmpc.solver.max_iter = self.settings.qp_max_iter
        elif self.nmpc.robot is not grip.robot:
            self.nmpc.robot = grip.robot
        self._start_swing(self._t)

    def _start_swing(self, t: float) -> None:
        self.phase = "down" if self.grip.grasp + 1 < self.line.count else "hold"
        self._swing_start = t
        self.nmpc.reset()
        self.nmpc.settings = replace(self.settings.approach, target=tuple(self._via()))

    def _forward(self, spacing: float) -> np.ndarray:
        params = self.grip.robot.params
        return np.array([spacing, -self.settings.forward_depth * params.links[1].length])

    def _via(self) -> np.ndarray:
        params = self.grip.robot.params
        reach = params.links[0].length + params.links[1].length
        return np.array([0.0, -self.settings.via_depth * reach])

    @property
    def target_grasp(self) -> int | None:
        """Index of the grasp point the swing goes to, or None past the last."""
        nxt = self.grip.grasp + 1
        return nxt if nxt < self.line.count else None

    def __call__(self, t: float, x: np.ndarray) -> np.ndarray:
        """Torques [N·m] of the swing NMPC at the local state ``x``, after the phase logic."""
        self._t = t
        if self.grip is None:
            raise ParamsError("grip", None, "Brachiate needs on_grip(grip) before its first call")
        robot, nxt = self.grip.robot, self.target_grasp
        if nxt is not None:
            if t - self._swing_start > self.settings.timeout:
                self.retries += 1
                self._start_swing(t)
            spacing = self.line.grasps[nxt] - self.line.grasps[self.grip.grasp]
            hand_x = robot.end_effector(x[:3])[0]
            if self.phase == "down" and hand_x > self.settings.switch_ahead * spacing:
                self.phase = "forward"
                self.nmpc.set_target(self._forward(spacing))
            if self.phase == "forward" and hand_x > self.settings.reach_ahead * spacing:
                self.phase = "reach"
                self.nmpc.settings = replace(self.settings.nmpc, target=tuple(self.grip.target(nxt)))
        u = self.nmpc(t, x)
        self._info = dict(self.nmpc.step_info())
        self._info["phase"] = self.phase
        self._info["retries"] = self.retries
        return u

    def step_info(self) -> dict[str, Any]:
        """The swing NMPC's step info, with the phase and the number of retries."""
        return dict(self._info)


__all__ = ["Brachiate", "BrachiateSettings"]
