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
