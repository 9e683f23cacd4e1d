"""Tests of the brachio command line: simulate's files and summary, and its errors."""

import json
from pathlib import Path

import numpy as np
import pytest

from brachio.cli import main
from brachio.trajectory import Trajectory

PAPER_TOML = (Path(__file__).resolve().parents[1] / "urdf" / "paper.toml").read_text()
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


def _one_line_error(capsys, *needles):
    err = capsys.readouterr().err.strip()
    assert err.startswith("brachio: error: ") and "\n" not in err and "Traceback" not in err, err
    for needle in needles:
        assert needle in err, err
    return err


def test_a_damaged_trajectory_file_to_view_is_one_line_naming_it(tmp_path, capsys):
    """`brachio view` of a truncated .npz exits 2 with one line naming the file, no traceback."""
    from brachio import Robot, simulate
    from brachio.controllers import ZeroTorque

    path = simulate(Robot(), np.array([-1.5, 0, 0, 0, 0, 0]), ZeroTorque(), 0.1).save(tmp_path / "run.npz")
    path.write_bytes(path.read_bytes()[:-300])
    assert main(["view", str(path), "--html", str(tmp_path / "x.html")]) == 2
    _one_line_error(capsys, "run.npz")


@pytest.mark.parametrize(
    "text, needles",
    [
        (PAPER_TOML.replace("mass = 1.5", "mass = 1" + "0" * 400, 1), ["links[0].mass", "too large"]),
        (b"gravity = 9.81 # \xff\xfe\n", ["bad.toml", "not UTF-8"]),
    ],
    ids=["overflow", "not-utf8"],
)
def test_a_bad_parameter_file_is_one_line_naming_it(tmp_path, capsys, text, needles):
    """An integer too large for a float, or a file that is not UTF-8: exit 2, the field or the file named."""
    path = tmp_path / "bad.toml"
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    assert main(["simulate", "paper-1", "--robot", str(path), "--out", str(tmp_path / "o")]) == 2
    _one_line_error(capsys, *needles)


@pytest.mark.parametrize(
    "argv, needles",
    [
        (["bench", "--repeats", "0"], ["repeats = 0"]),
        (["bench", "--json", "/proc/brachio.json"], ["--json", "/proc/brachio.json"]),
        (["simulate", "paper-1", "--out", "/proc/brachio"], ["--out", "/proc/brachio"]),
        (["simulate", "paper-1", "--viz", "--speed", "0"], ["--speed = 0.0"]),
        (["simulate", "paper-1", "--html", "/proc/x/swing.html"], ["--html"]),
    ],
)
def test_bad_options_are_refused_before_the_run(argv, needles, capsys, monkeypatch):
    """Unwritable outputs, zero repeats, a zero speed: exit 2 at once, before any run or bench starts."""
    import brachio.cli as cli
    import brachio.bench

    def no_run(*args, **kwargs):
        raise AssertionError("the run started before the options were checked")

    monkeypatch.setattr(cli, "run_scenario", no_run)
    monkeypatch.setattr(brachio.bench, "run_scenario", no_run)
    assert main(argv) == 2
    _one_line_error(capsys, *needles)


def test_simulate_onto_a_file_is_refused_at_once(tmp_path, capsys):
    """--out naming an existing file is refused before the run, naming it."""
    (tmp_path / "taken").write_text("x")
    assert main(["simulate", "paper-1", "--out", str(tmp_path / "taken")]) == 2
    _one_line_error(capsys, "--out", "is a file")


def test_default_output_folders_differ_by_run():
    """Without --out, each scenario, preset and robot file writes a folder of its own."""
    from brachio.cli import _default_out, build_parser

    parse = build_parser().parse_args
    folders = {
        _default_out(parse(argv))
        for argv in (
            ["simulate", "paper-1"],
            ["simulate", "paper-2"],
            ["simulate", "paper-2", "--preset", "reach"],
            ["simulate", "paper-1", "--robot", "my.toml"],
        )
    }
    assert folders == {"out/paper-1", "out/paper-2", "out/paper-2-reach", "out/paper-1-my"}


def test_view_draws_the_robot_that_ran(tmp_path, monkeypatch):
    """A trajectory records its robot; `brachio view` rebuilds that robot, not Table 1."""
    import brachio.cli as cli
    from brachio import Robot, RobotParams, simulate
    from brachio.controllers import ZeroTorque

    params = RobotParams.paper().replace_link(1, length=1.2)
    path = simulate(Robot(params), np.array([-1.5, 0, 0, 0, 0, 0]), ZeroTorque(), 0.1).save(tmp_path / "r.npz")
    seen = {}
    monkeypatch.setattr(cli, "show", lambda trajectory, args, robot=None, target=None: seen.update(robot=robot))
    assert main(["view", str(path), "--html", str(tmp_path / "r.html")]) == 0
    assert seen["robot"].params == params
