"""Specification of brachio.line_cli: ``brachio simulate line-*`` writes a trajectory and the line summary."""

import json

from brachio import Trajectory
from brachio.cli import main


def test_simulate_line_writes_the_summary_and_the_trajectory(tmp_path, capsys):
    """`brachio simulate line --line FILE.toml` travels it; summary.json has the line metrics."""
    line = tmp_path / "line.toml"
    line.write_text("[line]\ny = 0.0\ngrasps = [0.0, 1.0, 2.0]\n")
    out = tmp_path / "out"
    assert main(["simulate", "line", "--line", str(line), "--duration", "1.3", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    for key in ("catches", "misses", "consecutive_catches", "distance", "mean_speed", "work", "friction_loss",
                "impact_loss", "cot"):  # fmt: skip
        assert key in summary
    assert summary["catches"] == 1 and summary["distance"] > 0.95
    trajectory = Trajectory.load(out / "trajectory.npz")
    assert trajectory.events[0]["grasp"] == 2 and len(trajectory.meta["swings"]) == 1


def test_a_bad_line_file_is_one_clear_error(tmp_path, capsys):
    """A line whose grasps do not increase ends the command with an error naming the field."""
    line = tmp_path / "line.toml"
    line.write_text("[line]\ngrasps = [0.0, 1.0, 0.5]\n")
    assert main(["simulate", "line", "--line", str(line), "--out", str(tmp_path)]) == 2
    assert "line.grasps[2] = 0.5" in capsys.readouterr().err
