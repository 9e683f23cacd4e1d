"""Tests of the named scenarios and of the reach preset's closed loop."""

import numpy as np
import pytest

from brachio import Robot, RobotParams
from brachio.controllers import NMPCSettings
from brachio.experiments import run_scenario, summarize
from brachio.scenarios import SCENARIOS, Scenario


def test_paper_scenarios_are_section_4():
    """paper-1 and paper-2 start from the paper's q0 at rest, 500 samples of 10 ms, control every 20 ms."""
    assert np.allclose(SCENARIOS["paper-1"].initial_state, [-np.pi, 0, np.pi / 2, 0, 0, 0])
    assert np.allclose(SCENARIOS["paper-2"].initial_state, [-3 * np.pi / 4, -np.pi / 2, np.pi / 4, 0, 0, 0])
    for scenario in SCENARIOS.values():
        assert (scenario.iterations, scenario.dt, scenario.control_interval) == (500, 0.01, 0.02)
        assert scenario.substeps > 1  # the plant is integrated finer than the prediction


def _check_reached(trajectory, robot):
    summary = summarize(trajectory)
    assert summary["fallbacks"] == 0
    assert summary["final_ee_error"] <= 0.01 and summary["final_ee_speed"] <= 0.05, summary
    assert np.max(np.abs(trajectory.u)) <= np.max(robot.tau_max)
    assert np.all(trajectory.q <= robot.q_upper) and np.all(trajectory.q >= robot.q_lower)
    assert np.all(np.abs(trajectory.v) <= robot.v_max)


def test_reach_preset_brings_the_hand_to_the_grip_from_paper_2():
    """With the reach preset the hand ends within 1 cm of the target and below 0.05 m/s in 5 s, every limit kept."""
    robot = Robot()
    trajectory = run_scenario("paper-2", NMPCSettings.reach(), robot)
    _check_reached(trajectory, robot)


def test_reach_preset_works_for_another_robot_and_start(tmp_path):
    """A heavier, shorter body read from TOML, started elsewhere, also brings the hand to the grip."""
    path = tmp_path / "robot.toml"
    source = RobotParams.paper().to_toml_string().replace("mass = 2.0", "mass = 2.5").replace("length = 1.5", "length = 1.3")
    path.write_text(source)
    robot = Robot(RobotParams.from_toml(path))
    assert robot.params.links[2].mass == pytest.approx(2.5)
    scenario = Scenario("other", "arm half folded, body swinging", (-2.6, -1.0, 0.6, 0.0, 0.0, 0.5))
    _check_reached(run_scenario(scenario, NMPCSettings.reach(), robot), robot)
