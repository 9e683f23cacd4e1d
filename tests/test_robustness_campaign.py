"""The robustness campaign and its command (brachio.robustness.campaign, ``brachio sweep``)."""

import json
import math

from brachio import Robot
from brachio.cli import main
from brachio.robustness.axes import robustness_axes
from brachio.robustness.campaign import robustness_cases, sweep_robustness
from brachio.robustness.cases import FIGURES
from brachio.robustness.store import ResultStore


def test_the_command_refuses_an_unknown_axis_by_name(capsys):
    """``--axes delay,wind`` exits with status 2 and a message naming 'wind'."""
    assert main(["sweep", "robustness", "--axes", "delay,wind", "--out", "unused"]) == 2
    assert "wind" in capsys.readouterr().err


def test_a_finished_sweep_is_scored_without_running_again(tmp_path):
    """With every run of the grid already in DIR, the campaign runs nothing and writes the scores
    (delay: level 0 passes, level 1 fails: 0.5), the summary and the figure."""
    axes = robustness_axes(Robot(), levels=2)
    store = ResultStore(tmp_path)
    for case in robustness_cases("reach", {"delay": axes["delay"]}):
        row = dict(case_id=case.case_id, task="reach", preset="", axis=case.axis, parameter=case.parameter,
                   level=case.level, value=case.value, seed=case.seed, start=case.start,
                   departure=repr(case.departure), success=case.level == 0, reason="", figures="{}",
                   wall_time=0.0, worker="test", finished_at=0.0)  # fmt: skip
        row.update({name: math.nan for name in FIGURES})
        store.write(row)
    result = sweep_robustness(tmp_path, axes="delay", levels=2, progress=False)
    assert result["report"].ran == 0 and result["report"].skipped == 4
    scores = json.loads((tmp_path / "scores.json").read_text())
    assert scores["delay"] == 0.5 and scores["overall"] == 0.5 and scores["pushes"] is None
    assert json.loads((tmp_path / "summary.json").read_text())["complete"]
    assert (tmp_path / "delay.png").stat().st_size > 0
