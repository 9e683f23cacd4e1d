"""The robust controller of a task: the preset's NMPC behind a state observer, with a margin.

A robustness campaign scores the controller a robot would be fielded with, not the
bare NMPC: :func:`robust_controller` puts the preset's NMPC (its joint angle bounds
tightened to ``q_margin``, or by a margin that changes with time,
:mod:`brachio.robustness.margin_schedule`) behind a
:class:`~brachio.controllers.observer.StateObserver` (speeds through the model, an
optional torque offset, prediction over a known delay). The presets themselves, and so
the paper's runs, are left as they are.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

from brachio.controllers.observer import ObserverGains, StateObserver
from brachio.exceptions import ParamsError
from brachio.robot import Robot

from .margin_schedule import MarginSchedule, ScheduledMargin


@dataclass(frozen=True)
class RobustSettings:
    """What :func:`robust_controller` adds to a preset.

    Attributes:
        q_margin: Tightening of the joint angle bounds in the NMPC's prediction [rad]
            (the larger of it and the preset's own; 0 keeps the preset's: a wider one
            moved the hand's resting point off the grip without keeping the pushes off
            the limit, ``docs/robustness.md``).
        gains: The observer's gains (by default with the actuator estimate).
        time_budget: The NMPC's time budget per call [s] (``NMPCSettings.time_budget``);
            none here (``math.inf``). The NMPC times its QPs in wall time and refuses a
            QP size whose fastest solve does not fit, for the rest of the run: on this
            loaded machine one hard QP of 20 ms (a descheduled process), or the reach
            preset's elastic QP (240 variables, 0.35–0.9 s), refused its size and every
            later call that needed it fell back (``docs/robustness.md``). The run's own
            wall-time budget bounds a run instead.
        schedule: A joint angle margin that changes with the call's time
            (:class:`~brachio.robustness.margin_schedule.MarginSchedule`), never below
            the one above; None keeps the constant one.
    """

    q_margin: float = 0.0
    gains: ObserverGains = field(default_factory=lambda: ObserverGains(actuator=True))
    time_budget: float = math.inf
    schedule: MarginSchedule | None = None

    def __post_init__(self) -> None:
        if isinstance(self.q_margin, bool) or not isinstance(self.q_margin, (int, float)) or not (
            math.isfinite(self.q_margin) and self.q_margin >= 0
        ):
            raise ParamsError("q_margin", self.q_margin, "must be a finite number >= 0 [rad]")
        if isinstance(self.time_budget, bool) or not isinstance(self.time_budget, (int, float)) or not self.time_budget > 0:
            raise ParamsError("time_budget", self.time_budget, "must be a positive number of seconds or math.inf")
        if not isinstance(self.gains, ObserverGains):
            raise ParamsError("gains", self.gains, "must be an ObserverGains")
        if self.schedule is not None and not isinstance(self.schedule, MarginSchedule):
            raise ParamsError("schedule", self.schedule, "must be a MarginSchedule or None")


PUSHES_END = 1.5
"""How long before the end of a task the pushes' window closes [s] (:func:`brachio.robustness.robustness_axes`)."""


REACH_GAINS = ObserverGains(speed=0.0, actuator=True, torque_noise=True)
"""The ``reach`` task's observer: the speeds from the exact angles through the model, and the measured ones where a torque noise shows.

The angles are exact (the benchmarks' axes noise the speeds only), and the angle term of
:class:`~brachio.controllers.observer.StateObserver` is dead-beat on a speed error, so a
weight on the measured speeds only lets their noise through (the observer's docstring).
With ``speed=0.05`` noise of σ = 0.05–0.1 rad/s already sent 1–3 of 20 runs into
QPs ProxSuite ground on (``docs/robustness.md``). A torque noise is the other way round:
the speeds from the angles miss half the speed change it makes, the measured ones have
it, so ``torque_noise`` takes their part that the innovations show to be torque noise
(:mod:`brachio.controllers.innovation_noise`)."""


def reach_robust(duration: float) -> RobustSettings:
    """The ``reach`` task's settings for a task of ``duration`` [s]: the observer (:data:`REACH_GAINS`), and θ held off the limits.

    The joint angle bounds are tightened by 0.2 rad until 1.4 s before the end, then by
    a margin narrowing to the preset's (2 mrad) over 0.2 s: the pushes come until 1.5 s
    before the end (their widths σ ≤ 0.1 s), and a push of up to 6 N·m·s on the folded
    arm moved θ2 by up to 0.22 rad (``docs/robustness.md``, the margins measured).
    """
    release = max(0.0, float(duration) - (PUSHES_END - 0.1))
    schedule = MarginSchedule(hold=0.2, end=0.0, release=release, fold=round(release + 0.2, 9))
    return RobustSettings(gains=REACH_GAINS, schedule=schedule)


def robust_controller(robot: Robot, preset: str, settings: RobustSettings | None = None) -> Any:
    """The NMPC of ``preset`` on the nominal ``robot``, with the margin (or its schedule) and the observer of ``settings``."""
    from brachio.controllers import NMPC, NMPCSettings

    settings = RobustSettings() if settings is None else settings
    nmpc_settings = NMPCSettings.preset(preset)
    margin = max(nmpc_settings.q_margin, settings.q_margin)
    nmpc = NMPC(robot, dataclasses.replace(nmpc_settings, q_margin=margin, time_budget=settings.time_budget))
    inner = nmpc if settings.schedule is None else ScheduledMargin(nmpc, settings.schedule, floor=margin)
    return StateObserver(inner, robot, settings.gains)


__all__ = ["PUSHES_END", "REACH_GAINS", "RobustSettings", "reach_robust", "robust_controller"]
