r"""Settings of the gait layer (:class:`controllers.brachiate.Brachiate`): the swing's NMPC, the plan
made ahead, the recovery, the arrival and the hand's bound under the line.

Each is checked at construction and refused by name (:class:`brachio.ParamsError`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from brachio.exceptions import ParamsError

from .arrival import ArrivalPosture, BodyOffSwingArm
from .nmpc import NMPCSettings
from .pump import Pump
from .push_off import PushOff


def _swing_settings() -> NMPCSettings:
    """The swing's NMPC: RK4 prediction at 20 ms, terminal weights on the hand, converged SQP."""
    return replace(
        NMPCSettings.reach(),
        Q=(1e-3, 1e-3),
        R=(1e-3, 1e-3),
        S=1e-3,
        Q_terminal=(1000.0, 1000.0),
        R_terminal=(30.0, 30.0),
        mode="sqp",
        max_iterations=30,
        # Keep the plan 0.05 rad inside the angle limits: the 2.5 ms plant departs from the
        # 20 ms prediction, and a plan on the bound (the reach preset's 2 mrad) let the
        # body pass it at the arrival (seed 1, docs/line.md third session).
        q_margin=0.05,
        # A failed plan is met by the recovery and a new plan (below), not by the elastic QP:
        # at N = 50 that QP has some 400 variables and took seconds, for many calls in a
        # row on the irregular lines.
        soft_limits=False,
        # A link at 5 m/s covers 10 cm between two knots 20 ms apart: the clearance is bounded
        # half a step back from each knot too (line-spheres seed 1 came to 0.81 cm between knots
        # that kept 1.25 cm, docs/obstacles.md).
        clearance_between_knots=True,
    )


@dataclass(frozen=True)
class BrachiateSettings:
    """Settings of the gait layer.

    Attributes:
        nmpc: The swing's NMPC settings; its horizon and target are set here.
        swing_time: Duration [s] of a planned swing, from its first call to the arrival.
        tracking_iterations: SQP iterations of each call after the swing's first.
        plan_iterations: SQP iterations of a swing's first call when it starts from the
            plan made ahead (:mod:`controllers.swing_ahead`).
        plan_ahead: Plan the next swing during the current one; False plans each swing
            to convergence at its first call, which is not a real-time call.
        ahead_share: With ``real_time``, the part of a call's time budget, tracking
            included, that it may fill with refining the next swing's plan; the rest is
            left free, so that calls stay well under the budget.
        ahead_max_qps: Without ``real_time``, the next swing's plan is refined only on tracking
            and open-loop calls whose own solve took at most this many QPs (open-loop calls
            take none), never on a swing's first call: the calls that take both are the
            slowest (docs/line.md, third and fourth sessions).
        ahead_min_iterations: SQP iterations the next swing's plan gets in any case: once the
            calls left in the swing are no more than the iterations it still lacks, every call
            refines it, whatever its own QPs.
        real_time: Hold every call after the run's first plan to the NMPC's time budget
            (``nmpc.budget``, CPU time by default): the SQP stops with the iterate it has,
            and the next swing's plan gets what is left of ``ahead_share``. Off by
            default: on the irregular lines it cost catches (seeds 1, 4 and 7 fell short
            of 20 in a row with it, made 23 without; ``docs/line.md``). Off, no decision
            reads a clock (each call refines the next swing's plan by one SQP
            iteration), so a run is reproducible.
        min_horizon: Fewest knots re-solved; below it the plan's torques are applied as they are.
        extend_radius: A swing whose horizon runs out with the hand this close to its
            grasp point [m] is extended by ``extend_time`` (a short horizon from the
            state, at most ``max_extensions`` times in a row) rather than planned again
            from scratch: the arrival missed the capture circle by a little.
        extend_time: Duration [s] of an extension.
        max_extensions: Extensions in a row before the swing is planned again.
        qp_max_iter: ProxSuite's (outer) iteration limit on the swing's QPs.
        active_set_max: Most active constraints of a swing QP that the dual active-set
            method solves before ProxSuite takes it (:func:`~controllers.swing_ahead.limit_qps`;
            the chain's default is 10).
        arrival_width: w [rad]: the plan's last knot keeps the body's absolute angle within
            w of straight down, so that the next root starts inside its angle bounds
            (:class:`~controllers.arrival.ArrivalPosture`); None for no such bound.
        arrival_margin: m [rad]: once a plan of a swing arrives farther than ``arrival_miss`` from its grasp
            point, the swing's later plans (its tracking, extensions and retries, until the next catch) keep the
            body at least m off the swing arm at the last knot, m ≤ |θ3 − θ2| ≤ 2π − m,
            in place of ``arrival_width``'s band: what the next root needs of the body (its angle within
            π − m; :class:`~controllers.arrival.BodyOffSwingArm`), which asks less than the band. None: the
            band always. (With the row in every plan, line-irregular seed 4 made 15 catches and a miss,
            the arrivals' bodies farther off straight down; docs/line.md, sixth session.)
        arrival_miss: The distance [m] of the plan's arrival from its grasp point past which
            ``arrival_margin`` replaces the band; under the gripper's capture radius (2 cm).
        keep_turns: Plan from the motor joints' angles as they are, so that one turn round
            is out of the limits and the recovery turns it back; False (the default)
            wraps every angle to (−π, π] first, as the dynamics are 2π-periodic: a turn
            round is then planned from and not undone (the run records the unwrapped
            angles; ``docs/line.md`` third session compares the two).
        recover_gain: k_d [N·m·s/rad] of the recovery's brake while no swing can be
            planned (:func:`~controllers.recovery.brake_and_return`).
        recover_stiffness: k_p [N·m/rad] pushing an actuated joint past its limit back inside.
        recover_inset: How far inside its bound [rad] the recovery pushes such a joint back:
            more than the plan's ``q_margin``, so that it does not settle on the edge of
            what :func:`~controllers.recovery.plannable` accepts.
        recover_deceleration: a [rad/s²] of an actuated joint braking, in the test of
            whether a plan is worth trying (:func:`~controllers.recovery.plannable`) and
            in the plan's last knot (:class:`~controllers.arrival.StoppableArrival`).
        brake_guess: Start a cold plan (after a miss, or once the recovery lets one be
            tried) from the recovery's brake along its own rollout
            (:func:`~controllers.recovery.brake_guess`) rather than from zero torques. (The next
            swing's plan starts from zero torques: from the brake, line-regular made 9 catches,
            docs/line.md fourth session.)
        posture_guess: Start the plan of the next swing (:class:`~controllers.swing_ahead.SwingAhead`) from
            torques that ramp the motors' joints to the arms' V at its grasp point
            (:func:`~controllers.recovery.posture_guess`, gains ``recover_stiffness`` and ``recover_gain``)
            rather than from zero torques; a plan that restarts after failures restarts from zero torques.
            From zero torques the plans of short spacings folded the swing arm back onto the support arm
            under the shoulder's row (docs/line.md, seventh session).
        replan_after: Failed tracking solves in a row (each met by the plan so far) after which
            the next call plans the swing again cold; a failed first call of a swing (from the
            plan made ahead) is then met so at once. None (the default): the plan so far until
            the swing runs out. With 3 and ``under_line_skip`` = 3 (no depth), 7 of the 14 line runs made
            20 in a row where 11 did without (``docs/line.md``, fourth session).
        push_off: While recovering, push the links near a sphere away from it
            (:class:`~controllers.push_off.PushOff`, added to the brake); None for the brake alone.
        pump: Once a swing past a sphere has run out without a catch, pump the grip's swing before the
            next plan (:class:`~controllers.pump.Pump`); None to plan again at once.
        under_line_skip: Keep the swing hand under the line at every knot of a swing plan but the
            first ``under_line_skip`` (3, the default; :class:`~controllers.under_line.HandUnderLine`);
            None for no such bound. Not on a line with spheres (line-sphere's hand went 0.48 m into its
            sphere with it, ``docs/line.md`` fifth session).
        under_line_depth: d [m]: with ``under_line_skip``, mid-swing the hand keeps at least d under the
            line, a depth ramped from 0 at the swing's start and to 0 at its arrival over
            ``under_line_ramp`` knots each (:meth:`~controllers.under_line.HandUnderLine.depths`), so that
            it does not skim the line, and the capture circles on it, at speed. The default 0.1 m: the
            bound with d = 0 cost seeds 0, 4 and 6-9 a miss each (at 5.6-7.5 m/s on 4, 6-9); with 0.1 m (and ramps of 15
            knots) every line run made 20-23 in a row with no miss (``docs/line.md``, fifth session).
            The window below was tried and is off.
        under_line_ramp: Knots of each ramp of ``under_line_depth`` (15: with 10, robot-0's 0.46 m swing had no plan).
        plain_after_failure: Once a swing from the grip has run out or failed into the recovery, plan it (until
            the next catch) without ``under_line_shoulder``'s row and ``arrival_margin``'s switch, as without
            them: from such states they left no plan on some lines (docs/line.md, sixth session).
        plain_after: With ``plain_after_failure``, the failures of a swing from the grip (horizons run out, or
            recoveries entered) before its retries are planned so; 1: from the first.
        under_line_spheres: On a line with spheres, keep ``under_line_skip``'s bound (and the shoulder's row) in
            the swings with no sphere near the grip; False: no such bound on a line with spheres.
        arrival_shoulder: Where a swing plan has no under-line bound (a line with spheres) and passes no
            sphere, keep the shoulder under the line at its last knot (:class:`~controllers.arrival.ShoulderUnderLine`),
            but in the retries ``plain_after_failure`` plans without the shoulder's row. In every swing it cost
            line-spheres seed 0 its spheres (15.5 cm into one, 12 in a row; docs/obstacles.md, seventh session).
        under_line_window: σ [m]: the depth only round the grasp points other than the held one, in windows
            exp(−((x − g)/σ)²) of the hand's x; None: everywhere.
        under_line_shoulder: With ``under_line_skip``, keep the shoulder under the line too (the support
            arm not over the cable), at the same knots. A catch with the shoulder over the line behind the new
            grip leaves no plan within the grip's angle bound, and the support arm falls through θ1 = π (every
            line run that lost its limits, docs/line.md fifth session). Off by default: with it, ``arrival_margin``
            = 0.27 and ``plain_after_failure``, 8 of the 14 line runs kept every limit with 23 in a row (5 without),
            but 4 fell short of 20 in a row (docs/line.md, sixth session).
    """

    nmpc: NMPCSettings = None  # type: ignore[assignment]
    swing_time: float = 1.0
    tracking_iterations: int = 2
    plan_iterations: int = 3
    plan_ahead: bool = True
    ahead_share: float = 0.5
    ahead_max_qps: int = 1
    ahead_min_iterations: int = 10
    real_time: bool = False
    min_horizon: int = 3
    extend_radius: float = 0.15
    extend_time: float = 0.2
    max_extensions: int = 3
    qp_max_iter: int = 100
    active_set_max: int = 100
    arrival_width: float | None = 1.3
    arrival_margin: float | None = 0.27
    arrival_miss: float = 0.015
    keep_turns: bool = False
    recover_gain: float = 10.0
    recover_stiffness: float = 60.0
    recover_inset: float = 0.2
    recover_deceleration: float = 20.0
    brake_guess: bool = True
    posture_guess: bool = True
    under_line_skip: int | None = 3
    under_line_depth: float = 0.1
    under_line_ramp: int = 15
    under_line_shoulder: bool = True
    under_line_window: float | None = None
    under_line_spheres: bool = False
    arrival_shoulder: bool = False
    plain_after_failure: bool = True
    plain_after: int = 2
    replan_after: int | None = None
    push_off: PushOff | None = PushOff()
    pump: Pump | None = Pump()

    def __post_init__(self) -> None:
        if not (isinstance(self.ahead_share, (int, float)) and 0.0 < self.ahead_share <= 1.0):
            raise ParamsError("ahead_share", self.ahead_share, "must be in (0, 1]")
        if self.nmpc is None:
            object.__setattr__(self, "nmpc", _swing_settings())
        if not isinstance(self.nmpc, NMPCSettings):
            raise ParamsError("nmpc", self.nmpc, "must be an NMPCSettings")
        if self.push_off is not None and not isinstance(self.push_off, PushOff):
            raise ParamsError("push_off", self.push_off, "must be a PushOff or None")
        if self.pump is not None and not isinstance(self.pump, Pump):
            raise ParamsError("pump", self.pump, "must be a Pump or None")
        for name, unit in (("recover_gain", "N·m·s/rad"), ("recover_stiffness", "N·m/rad"), ("recover_inset", "rad")):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ParamsError(name, value, f"must be a finite number >= 0 [{unit}]")
        if not (isinstance(self.recover_deceleration, (int, float)) and math.isfinite(self.recover_deceleration)
                and self.recover_deceleration > 0):  # fmt: skip
            raise ParamsError("recover_deceleration", self.recover_deceleration, "must be > 0 [rad/s²]")
        if not (isinstance(self.swing_time, (int, float)) and math.isfinite(self.swing_time) and self.swing_time > 0):
            raise ParamsError("swing_time", self.swing_time, "must be > 0 [s]")
        if self.swing_time < 2 * self.nmpc.dt:
            raise ParamsError("swing_time", self.swing_time, f"must be at least two knots of {self.nmpc.dt} s")
        for name in ("extend_radius", "extend_time", "arrival_miss"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ParamsError(name, value, "must be a finite number >= 0")
        if self.arrival_width is not None:
            ArrivalPosture(self.arrival_width)  # validates it
        if self.arrival_margin is not None:
            BodyOffSwingArm(self.arrival_margin)  # validates it
        if not (isinstance(self.ahead_max_qps, int) and self.ahead_max_qps >= 0):
            raise ParamsError("ahead_max_qps", self.ahead_max_qps, "must be an integer >= 0")
        if self.under_line_skip is not None and not (isinstance(self.under_line_skip, int) and self.under_line_skip >= 0):
            raise ParamsError("under_line_skip", self.under_line_skip, "must be an integer >= 0 or None")
        if self.under_line_window is not None and not (isinstance(self.under_line_window, (int, float))
                                                       and math.isfinite(self.under_line_window) and self.under_line_window > 0):  # fmt: skip
            raise ParamsError("under_line_window", self.under_line_window, "must be a number > 0 [m] or None")
        for name in ("under_line_shoulder", "plain_after_failure", "under_line_spheres", "arrival_shoulder"):
            if not isinstance(getattr(self, name), bool):
                raise ParamsError(name, getattr(self, name), "must be True or False")
        if not (isinstance(self.under_line_depth, (int, float)) and math.isfinite(self.under_line_depth) and self.under_line_depth >= 0):
            raise ParamsError("under_line_depth", self.under_line_depth, "must be a finite number >= 0 [m]")
        if not (isinstance(self.plain_after, int) and not isinstance(self.plain_after, bool) and self.plain_after >= 1):
            raise ParamsError("plain_after", self.plain_after, "must be an integer >= 1")
        if self.replan_after is not None and not (isinstance(self.replan_after, int) and self.replan_after >= 1):
            raise ParamsError("replan_after", self.replan_after, "must be an integer >= 1 or None")
        if not (isinstance(self.max_extensions, int) and self.max_extensions >= 0):
            raise ParamsError("max_extensions", self.max_extensions, "must be an integer >= 0")
        for name in ("tracking_iterations", "plan_iterations", "min_horizon", "qp_max_iter", "active_set_max",
                     "ahead_min_iterations", "under_line_ramp"):  # fmt: skip
            value = getattr(self, name)
            if not (isinstance(value, int) and value >= 1):
                raise ParamsError(name, value, "must be an integer >= 1")

    @property
    def knots(self) -> int:
        """Knots of a whole swing, N = swing_time / dt."""
        return max(int(round(self.swing_time / self.nmpc.dt)), 2)


__all__ = ["BrachiateSettings"]
