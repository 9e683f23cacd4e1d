"""Tests of the brachio command line: simulate's files and summary, and its errors."""

import json

import numpy as np
import pytest

from brachio.cli import main
from brachio.trajectory import Trajectory

SUMMARY_KEYS = {"final_ee_error", "final_ee_speed", "max_abs_u", "max_abs_v", "max_abs_q", "fallbacks", "median_step_ms", "success"}


def test_simulate_writes_trajectory_and_summary(tmp_path, capsys):
    """`brachio simulate paper-2` writes the npz arrays and the summary keys of issue 3 and prints the hand path."""
    assert main(["simulate", "paper-2", "--out", str(tmp_path)]) == 0
    with np.load(tmp_path / "trajectory.npz") as data:
        for name in ("t", "q", "v", "u", "ee", "ee_vel", "cost", "solve_time"):
            assert name in data.files
        assert data["t"].shape == (501,)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert SUMMARY_KEYS <= set(summary)
    trajectory = Trajectory.load(tmp_path / "trajectory.npz")
    assert summary["final_ee_error"] == pytest.approx(np.linalg.norm(trajectory.ee[-1]), rel=1e-12)
    assert summary["max_abs_u"] <= 30.0
    out = capsys.readouterr().out
    assert "x [m]" in out and "final hand error" in out


def test_unknown_robot_file_is_one_clear_error(tmp_path, capsys):
    """A missing --robot file gives exit status 2 and a one-line error, not a traceback."""
    status = main(["simulate", "paper-1", "--robot", str(tmp_path / "nope.toml"), "--out", str(tmp_path)])
    assert status == 2
    assert "nope.toml" in capsys.readouterr().err


def _failed_run():
    from brachio import Robot, simulate

    x0 = np.array([-np.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0])
    return simulate(Robot(), x0, lambda t, x: np.array([np.nan, np.nan]), 0.1)


def test_a_failed_run_prints_its_reasons_and_exits_1(tmp_path, capsys, monkeypatch):
    """simulate of a run that failed (every call fell back) says FAILED with the reason, writes success false, exits 1."""
    import brachio.cli as cli

    monkeypatch.setattr(cli, "run_scenario", lambda *args, **kwargs: _failed_run())
    assert main(["simulate", "paper-1", "--out", str(tmp_path)]) == cli.EXIT_RUN_FAILED == 1
    out = capsys.readouterr().out
    assert "paper-1: FAILED: 5 of 5 control calls fell back" in out
    assert "| success | False |" in out
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["success"] is False and summary["fallback_fraction"] == 1.0
    assert summary["failures"] and summary["status"] == "ok"
