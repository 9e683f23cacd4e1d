"""Specification of brachio.line_metrics: the summary of a travel run."""

import math

import numpy as np
import pytest

from brachio import RobotParams, Trajectory
from brachio.line_metrics import summarize_travel


def _trajectory():
    K = 100
    t = 0.01 * np.arange(K + 1)
    v = np.tile([0.5, 2.0, -1.0], (K + 1, 1))
    u = np.tile([3.0, 4.0], (K, 1))  # motor powers 6 W and −4 W: only the 6 W counts
    grip = np.zeros((K + 1, 2))
    grip[50:, 0] = 1.0
    events = [
        {"kind": "miss", "time": 0.2, "grasp": 2, "hand": 1, "hand_speed": 1.0, "energy_lost": 0.0},
        {"kind": "catch", "time": 0.5, "grasp": 2, "hand": 1, "hand_speed": 0.2, "energy_lost": 0.7},
    ]
    return Trajectory(
        t=t, q=np.zeros((K + 1, 3)), v=v, u=u, ee=np.zeros((K + 1, 2)), ee_vel=np.zeros((K + 1, 2)),
        grip=grip, grasp=np.zeros(K + 1, int), hand=np.zeros(K + 1, int), events=events,
    )


def test_work_counts_only_positive_motor_power():
    """work = Σ_j ∫ max(τ_j θ̇_j, 0) dt: 6 W for 1 s here; friction Σ b θ̇² over 1 s; cot = work / (m g d)."""
    params = RobotParams.paper()
    summary = summarize_travel(_trajectory(), params)
    assert summary["work"] == pytest.approx(6.0)
    assert summary["friction_loss"] == pytest.approx(0.1 * 0.25 + 0.1 * 4.0 + 0.4 * 1.0)
    assert summary["distance"] == 1.0 and summary["mean_speed"] == pytest.approx(1.0)
    assert summary["cot"] == pytest.approx(6.0 / (5.0 * 9.81 * 1.0))


def test_catches_misses_and_swings_are_counted():
    """A miss breaks a run of catches; each catch closes a swing with its work and impact loss."""
    summary = summarize_travel(_trajectory(), RobotParams.paper())
    assert (summary["catches"], summary["misses"], summary["consecutive_catches"]) == (1, 1, 1)
    assert summary["impact_loss"] == 0.7
    (swing,) = summary["swings"]
    assert swing["duration"] == 0.5 and swing["work"] == pytest.approx(3.0) and swing["peak_torque"] == 4.0


def test_a_catch_onto_a_grasp_reached_before_is_a_repeat_and_breaks_the_run():
    """From grasp 1: 2, 3, back onto 2, 3 again, 4, 5: catches onto new grasps 2, 3, 4, 5; repeats 2 and 3; the longest run 2."""
    trajectory = _trajectory()
    trajectory.grasp[:] = 1
    catch = {"kind": "catch", "hand": 0, "hand_speed": 0.2, "energy_lost": 0.1}
    trajectory.events = [dict(catch, time=0.1 * (i + 1), grasp=g) for i, g in enumerate((2, 3, 2, 3, 4, 5))]
    summary = summarize_travel(trajectory, RobotParams.paper())
    assert (summary["catches"], summary["repeat_catches"], summary["misses"], summary["consecutive_catches"]) == (4, 2, 0, 2)
    assert len(summary["swings"]) == 6


def test_no_distance_is_an_infinite_cost_of_transport():
    """A run that does not move has cot = inf."""
    trajectory = _trajectory()
    trajectory.grip[:] = 0.0
    assert math.isinf(summarize_travel(trajectory, RobotParams.paper())["cot"])
