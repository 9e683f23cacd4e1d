"""Specification of brachio.controllers.brachiate: the gait layer's plans, re-targets and retries."""

from dataclasses import replace

import numpy as np
import pytest

from brachio import ParamsError, RobotParams
from brachio.controllers.brachiate import Brachiate, BrachiateSettings
from brachio.line import Gripper, Line, Sphere
from brachio.travel import _Plant, start_state, travel

LINE = Line.regular(1.0, 4)
PARAMS = RobotParams.paper()
# A budget no call reaches, so that what the tests see does not depend on the machine's speed.
UNHURRIED = BrachiateSettings(nmpc=replace(BrachiateSettings().nmpc, time_budget=60.0))


def _gait(settings=None, grasp=1, line=LINE):
    plant = _Plant(PARAMS, line, Gripper(), grasp)
    gait = Brachiate(line, settings)
    gait.on_grip(plant.grip())
    return gait, plant


def test_a_swing_is_planned_over_its_whole_time_to_the_next_grasp():
    """The first call solves swing_time / dt knots with the next grasp point, local to the grip, as the target."""
    gait, plant = _gait()
    assert gait.nmpc.robot is plant.robot and gait.target_grasp == 2
    u = gait(0.0, start_state(PARAMS, LINE))
    info = gait.step_info()
    assert info["phase"] == "plan" and info["horizon"] == 50
    assert gait.nmpc.settings.target == (1.0, 0.0)
    assert u.shape == (2,) and np.all(np.abs(u) <= 30.0)


def test_the_horizon_shrinks_to_the_arrival_and_a_spent_swing_is_planned_again():
    """Each later call re-solves one knot fewer; when none is left the swing is planned again and counted."""
    gait, _ = _gait(BrachiateSettings(swing_time=0.1, min_horizon=2))
    x = start_state(PARAMS, LINE)
    horizons = []
    for k in range(6):
        gait(0.02 * k, x)
        horizons.append(gait.step_info()["horizon"])
    assert horizons == [5, 4, 3, 2, 1, 5]
    assert gait.retries == 1


def test_past_the_last_grasp_the_gait_applies_no_torque():
    """Holding the last grasp point there is no target and the torque is zero."""
    gait, _ = _gait(grasp=3)
    assert gait.target_grasp is None
    np.testing.assert_array_equal(gait(0.0, np.zeros(6)), [0.0, 0.0])


def test_a_call_before_on_grip_is_refused():
    """The gait layer needs to know the grip before its first call."""
    with pytest.raises(ParamsError, match="grip"):
        Brachiate(LINE)(0.0, np.zeros(6))


def test_two_catches_in_a_row_in_closed_loop():
    """On Table 1's robot and a 1 m line the gait catches grasps 2 then 3, hand over hand, within every limit."""
    trajectory = travel(PARAMS, LINE, Brachiate(LINE, UNHURRIED), 2.5)
    catches = [e for e in trajectory.events if e["kind"] == "catch"]
    assert [(e["grasp"], e["hand"]) for e in catches] == [(2, 1), (3, 0)]
    assert all(e["kind"] == "catch" for e in trajectory.events)
    assert all(e["hand_speed"] <= 0.3 + 1e-9 for e in catches)
    assert np.all(np.abs(trajectory.u) <= 30.0) and np.all(np.abs(trajectory.v) <= 20.0)
    assert np.all(np.abs(trajectory.q) <= np.pi)
    assert not np.any(trajectory.stats["fallback"])


def test_the_next_swing_is_planned_during_the_current_one_from_the_catch_it_predicts():
    """Tracking calls refine the plan from grasp 2 to 3, started at the impact map of the current plan's arrival."""
    from brachio.impact import FloatingRobot
    from brachio.reroot import wrap

    gait, plant = _gait(replace(UNHURRIED, ahead_max_qps=2))  # every tracking call light (2 QPs at most)
    x = start_state(PARAMS, LINE)
    gait(0.0, x)
    assert gait.step_info()["phase"] == "plan" and "ahead_iterations" not in gait.step_info()  # not on a swing's first call
    for k in range(1, 4):
        gait(0.02 * k, x)
        assert gait.step_info()["phase"] == "track" and gait.step_info()["ahead_iterations"] == k  # one SQP iteration a call
    assert gait.ahead.grasp == 3 and gait.ahead.us.shape == (50, 2)
    after = FloatingRobot(plant.robot).catch(gait._arrival[:3], gait._arrival[3:]).x_after
    np.testing.assert_allclose(gait.ahead.x0, np.concatenate([wrap(after[:3]), after[3:]]), atol=1e-12)
    np.testing.assert_allclose(gait.ahead.nmpc.settings.target, (1.0, 0.0))  # grasp 3 seen from grasp 2


def test_after_a_catch_the_first_call_starts_from_the_plan_made_ahead():
    """The swing's first call takes the plan made ahead (then forgotten) and solves at most plan_iterations QPs."""
    trajectory = travel(PARAMS, LINE, Brachiate(LINE, replace(UNHURRIED, plan_iterations=2)), 1.2)
    stats = trajectory.stats
    first = np.flatnonzero((stats["phase"] == "plan") & (stats["horizon"] == 50))
    assert first.size == 2  # the run's first plan, and the second swing's
    assert not stats["from_ahead"][first[0]] and stats["from_ahead"][first[1]]
    assert stats["status"][first[0]] == "converged"


def test_a_missed_swing_is_planned_again_cold_and_forgets_the_plan_made_ahead():
    """When the horizon runs out without a catch the way back is planned from the state, not from a stale plan."""
    gait, _ = _gait(BrachiateSettings(swing_time=0.1, min_horizon=2))
    x = start_state(PARAMS, LINE)
    for k in range(6):
        gait(0.02 * k, x)
    info = gait.step_info()
    assert gait.retries == 1 and info["phase"] == "plan" and not info["from_ahead"]


def test_without_planning_ahead_each_swing_is_planned_to_convergence_at_its_first_call():
    """plan_ahead=False, real_time=False: the old gait, every swing's first call an untimed converged SQP."""
    settings = BrachiateSettings(plan_ahead=False, real_time=False)
    trajectory = travel(PARAMS, LINE, Brachiate(LINE, settings), 2.5)
    stats = trajectory.stats
    first = np.flatnonzero((stats["phase"] == "plan") & (stats["horizon"] == 50))
    assert not np.any(stats["from_ahead"][first])
    assert [e["grasp"] for e in trajectory.events if e["kind"] == "catch"] == [2, 3]


def test_a_swing_that_runs_out_near_its_grasp_is_extended_then_planned_again():
    """Within extend_radius the spent horizon gets extend_time more (max_extensions in a row), then a new plan."""
    settings = replace(UNHURRIED, swing_time=0.1, min_horizon=2, extend_radius=5.0, extend_time=0.06, max_extensions=1)
    gait, _ = _gait(settings)
    x = start_state(PARAMS, LINE)
    phases = []
    for k in range(9):
        gait(0.02 * k, x)
        info = gait.step_info()
        phases.append((info["phase"], info["horizon"]))
    assert phases[5] == ("extend", 3) and gait.extensions == 1
    assert phases[8] == ("plan", 5) and gait.retries == 1


def test_far_from_its_grasp_a_spent_swing_is_not_extended():
    """Outside extend_radius (the rear hand is 2 m from grasp 2) the swing is planned again at once."""
    gait, _ = _gait(replace(UNHURRIED, swing_time=0.1, min_horizon=2))
    x = start_state(PARAMS, LINE)
    for k in range(6):
        gait(0.02 * k, x)
    assert gait.step_info()["phase"] == "plan" and gait.extensions == 0 and gait.retries == 1


def test_with_real_time_every_call_after_the_first_plan_keeps_to_the_budget():
    """real_time=True: the run's first plan is untimed; later calls stop at nmpc's budget (here 1 ns: at once)."""
    gait, _ = _gait(replace(UNHURRIED, real_time=True))
    x = start_state(PARAMS, LINE)
    gait(0.0, x)
    assert gait.step_info()["status"] == "converged"
    gait.settings = replace(gait.settings, nmpc=replace(gait.settings.nmpc, time_budget=1e-9))
    u = gait(0.02, x)
    assert "time budget" in gait.step_info()["status"] and np.all(np.abs(u) <= 30.0)


def test_without_real_time_a_run_is_reproducible():
    """real_time=False reads no clock for any decision: the same run twice gives the same torques, bit for bit."""
    runs = [travel(PARAMS, LINE, Brachiate(LINE), 1.2) for _ in range(2)]
    np.testing.assert_array_equal(runs[0].u, runs[1].u)
    np.testing.assert_array_equal(runs[0].q, runs[1].q)
    assert runs[0].events == runs[1].events


def test_from_a_state_no_plan_can_keep_within_the_limits_the_gait_recovers_without_a_solve():
    """The body one turn round (not wrapped back): brake and push back, no plan tried; a plan again once inside."""
    from brachio.controllers.recovery import brake_and_return

    gait, plant = _gait(replace(UNHURRIED, keep_turns=True))
    x = start_state(PARAMS, LINE)
    x[2] += 2 * np.pi
    u = gait(0.0, x)
    info = gait.step_info()
    assert info["phase"] == "recover" and info["fallback"] and "outside" in info["status"]
    s = gait.settings
    np.testing.assert_array_equal(u, brake_and_return(plant.robot, x, s.recover_inset, s.recover_stiffness, s.recover_gain))
    gait(0.02, start_state(PARAMS, LINE))
    assert gait.step_info()["phase"] == "plan" and gait.retries == 0


def test_by_default_a_turn_round_is_wrapped_and_planned_from():
    """keep_turns=False: the body one turn round is the same pose for the plan (the run records the unwrapped angle)."""
    gait, _ = _gait(UNHURRIED)
    x = start_state(PARAMS, LINE)
    x[2] += 2 * np.pi
    gait(0.0, x)
    assert gait.step_info()["phase"] == "plan" and not gait.step_info()["fallback"]


def test_the_next_swing_is_refined_on_heavy_calls_only_when_the_swing_would_end_before_its_minimum_iterations():
    """Tracking calls of two QPs leave the plan made ahead alone until the calls left are no more than the
    iterations it still lacks; from then on every call refines it, so that it has them at the catch."""
    settings = replace(UNHURRIED, swing_time=0.2, ahead_max_qps=0, ahead_min_iterations=4, min_horizon=1)
    gait, _ = _gait(settings)
    x = start_state(PARAMS, LINE)
    gait(0.0, x)  # the plan: 10 knots
    iterations = []
    for k in range(1, 10):
        gait(0.02 * k, x)
        iterations.append(gait.ahead.iterations)
    # 9 knots left after the first call; owed 4: calls refine once 4 or fewer knots are left (the 6th call on).
    assert iterations[:4] == [0, 0, 0, 0]
    assert iterations[-1] >= 4


def _failing(gait, fail):
    """Make the gait's NMPC solve raise while ``fail()`` is true; returns the list of solve calls made."""
    from brachio.exceptions import SolveFailed

    solve, calls = gait.nmpc.solve, []

    def wrapped(*args, **kwargs):
        calls.append(1)
        if fail():
            raise SolveFailed("QP not solved: primal_infeasible")
        return solve(*args, **kwargs)

    gait.nmpc.solve = wrapped
    return calls


def test_a_failed_first_call_from_the_plan_made_ahead_applies_it_and_the_next_call_plans_cold():
    """With replan_after: the plan made ahead does not fit the catch, its first torque now, a cold plan at the next call."""
    gait, plant = _gait(replace(UNHURRIED, replan_after=3))
    gait.ahead.grasp, gait.ahead.us = 2, np.full((50, 2), 1.5)  # as made during the previous swing
    gait.on_grip(plant.grip())
    calls = _failing(gait, lambda: len(calls) == 1)
    x = start_state(PARAMS, LINE)
    np.testing.assert_allclose(gait(0.0, x), [1.5, 1.5])
    info = gait.step_info()
    assert info["phase"] == "plan" and info["fallback"] and info["from_ahead"]
    gait(0.02, x)
    info = gait.step_info()
    assert info["phase"] == "plan" and not info["fallback"] and not info["from_ahead"] and info["horizon"] == 50
    assert gait.retries == 0  # not a missed swing



def test_every_swing_plan_keeps_the_hand_and_the_shoulder_under_the_line_but_not_on_a_line_with_spheres():
    """The default bound (controllers/under_line.py) is a row of the swing's problem, with the depth ramped from
    the swing's start, and the shoulder's row at the support arm's length; a line with spheres plans without it
    (docs/line.md, fifth session)."""
    for line, bounded in ((LINE, True), (replace(LINE, obstacles=(Sphere(2.5, 0.0, 0.2),)), False)):
        gait, _ = _gait(UNHURRIED, line=line)
        gait(0.0, start_state(PARAMS, line))
        rows = [c for c in gait.nmpc.problem.constraints if c.name == "hand_under_line"]
        assert len(rows) == int(bounded)
        if bounded:
            assert rows[0].skip == 3 and rows[0].depth == 0.1 and rows[0].elapsed == 0 and rows[0].shoulder == 1.0


def test_once_a_converged_plan_arrives_off_the_capture_circle_the_swing_bounds_the_body_off_the_swing_arm():
    """A 0.1 s swing cannot bring the hand the 2 m to grasp 2: its converged plan arrives off the circle, and the
    swing's later plans take the body's margin off the swing arm in place of the band, until the next grip;
    without ``arrival_margin`` the band stays."""
    arrivals = lambda gait: {c.name for c in gait.nmpc.problem.constraints} & {"arrival_posture", "arrival_body"}  # noqa: E731
    for margin, later in ((0.27, {"arrival_body"}), (None, {"arrival_posture"})):
        gait, plant = _gait(replace(UNHURRIED, swing_time=0.1, min_horizon=2, plan_ahead=False, arrival_margin=margin))
        x = start_state(PARAMS, LINE)
        gait(0.0, x)
        assert gait.step_info()["status"] == "converged" and arrivals(gait) == {"arrival_posture"}
        gait(0.02, x)
        assert gait.step_info()["phase"] == "track" and arrivals(gait) == later
        gait.on_grip(plant.grip())
        gait(0.04, x)
        assert gait.step_info()["phase"] == "plan" and arrivals(gait) == {"arrival_posture"}


def test_after_a_swing_from_the_grip_ran_out_its_retry_is_planned_without_the_shoulders_row():
    """The first plan bounds the shoulder under the line; once the swing has run out ``plain_after`` times, its
    retries plan without it (plain_after_failure), and with plain_after_failure off they keep it."""
    for plain, after, shoulders in ((True, 1, (None, None)), (True, 2, (1.0, None)), (False, 1, (1.0, 1.0))):
        settings = replace(UNHURRIED, swing_time=0.1, min_horizon=2, extend_radius=0.0, under_line_shoulder=True,
                           plain_after_failure=plain, plain_after=after)  # fmt: skip
        gait, _ = _gait(settings)
        x = start_state(PARAMS, LINE)
        bound = lambda: next(c for c in gait.nmpc.problem.constraints if c.name == "hand_under_line")  # noqa: E731
        gait(0.0, x)
        assert bound().shoulder == 1.0
        t = 0.0
        for retries, shoulder in enumerate(shoulders, start=1):
            while gait.retries < retries:
                t += 0.02
                gait(t, x)
            assert gait.step_info()["phase"] == "plan" and bound().shoulder == shoulder, (plain, after, retries)


def test_a_swing_past_a_sphere_that_ran_out_is_pumped_until_the_grip_turns_back_then_planned_again():
    """Line 0, 1, 1 + √2 with a sphere between the last two: the spent swing is not re-planned at once but
    pumped (no retry counted per call), until a back turn of the grip after a forward turn of ``ready``; on
    LINE, without the sphere, the same spent swing is planned again at once; nor does the pumping start with a
    link within the push's reach of the sphere."""
    from brachio.line import Sphere

    line = Line((0.0, 1.0, 1.0 + np.sqrt(2.0)), obstacles=(Sphere(1.0 + np.sqrt(0.5), 0.0, 0.3),))
    settings = BrachiateSettings(swing_time=0.1, min_horizon=2)
    gait, _ = _gait(settings, line=line)
    x = start_state(PARAMS, line)
    for k in range(6):
        gait(0.02 * k, x)
    assert gait.retries == 1 and gait.step_info()["phase"] == "pump"
    pump, w, t = settings.pump, 3.0, 0.12
    phases = []
    while t < 4.0:  # the grip's swing θ1 = −π/2 + 0.7 sin(ω t'), forward turns of 0.7 > ready
        s = t - 0.12
        swing = np.array([-0.5 * np.pi + 0.7 * np.sin(w * s), 0.0, 0.0, 0.7 * w * np.cos(w * s), 0.0, 0.0])
        u = gait(t, swing)
        phases.append(gait.step_info()["phase"])
        if phases[-1] != "pump":
            break
        assert np.all(np.abs(u) <= 30.0)
        t += 0.02
    assert phases[-1] == "plan" and gait.retries == 1
    assert t - 0.12 == pytest.approx(3 * np.pi / (2 * w), abs=0.021)  # the back turn after the first forward turn
    plain, _ = _gait(settings)
    for k in range(6):
        plain(0.02 * k, start_state(PARAMS, LINE))
    assert plain.step_info()["phase"] == "plan"
    # A link within the push's reach of the sphere: no pumping starts (the recovery's push, or a plan, first).
    near, _ = _gait(settings, line=line)
    for k in range(5):
        near(0.02 * k, x)
    raised = np.array([-0.5 * np.pi + 0.3, 2.1, 0.0, 0.0, 0.0, 0.0])  # the swing arm raised toward the sphere
    assert near._nearest(raised) < settings.push_off.reach < near._nearest(x)
    near(0.1, raised)  # the spent swing's retry
    assert near.retries == 1 and near.step_info()["phase"] in ("plan", "recover")


def test_no_plan_is_tried_with_the_shoulder_over_the_line_behind_the_grip_and_falling():
    """θ1 past π/2 (the shoulder over the line, behind the grip) with θ̇1 > 0: the recovery, no plan; the
    same pose swinging forward (θ̇1 < 0), or the shoulder under the line, is plannable."""
    gait, _ = _gait()
    falling = np.array([2.2, 1.0, 0.5, 1.0, 0.0, 0.0])
    assert not gait._plannable(falling)
    assert gait._plannable(np.concatenate([falling[:3], [-1.0, 0.0, 0.0]]))
    assert gait._plannable(np.array([-1.2, 1.0, 0.5, 1.0, 0.0, 0.0]))
    u = gait(0.0, falling)
    assert gait.step_info()["phase"] == "recover" and gait.step_info()["fallback"]
    assert np.all(np.abs(u) <= gait.grip.robot.tau_max)


def test_past_the_last_grasp_point_the_gait_brakes_the_motors_and_pushes_their_joints_back_inside():
    """Held at the last grasp there is no swing: the torques are the recovery's brake, zero at rest inside the
    limits, and against a swing arm turning past its bound they push it back (not zero torques)."""
    from brachio.controllers.recovery import brake_and_return

    gait, plant = _gait(grasp=LINE.count - 1)
    settings = gait.settings
    at_rest = np.array([-np.pi / 2, 0.3, 0.1, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(gait(0.0, at_rest), 0.0, atol=1e-12)
    assert gait.step_info()["phase"] == "hold"
    past = np.array([-np.pi / 2, 3.1, 0.1, 0.0, 4.0, 0.0])
    u = gait(0.02, past)
    np.testing.assert_array_equal(u, brake_and_return(plant.robot, past, settings.recover_inset, settings.recover_stiffness, settings.recover_gain))
    assert u[0] < -10.0
