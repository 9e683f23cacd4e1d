"""Specification of brachio.viz.line_plots: the travel figures are drawn from the trajectory and written."""

from brachio import RobotParams
from brachio.controllers import ZeroTorque
from brachio.line import Gripper, Line
from brachio.line_metrics import summarize_travel
from brachio.travel import travel
from brachio.viz.line_plots import plot_distance, save_line_figures


def _run():
    line = Line.regular(1.0, 4)
    trajectory = travel(RobotParams.paper(), line, ZeroTorque(), 1.2, gripper=Gripper(1.1, 10.0))
    return trajectory, summarize_travel(trajectory, RobotParams.paper())


def test_the_distance_figure_marks_each_catch():
    """plot_distance draws the grip's distance and one marker per catch."""
    trajectory, _ = _run()
    ax = plot_distance(trajectory)
    markers = [line for line in ax.lines if line.get_label() == "catches"]
    catches = [e for e in trajectory.events if e["kind"] == "catch"]
    assert len(markers) == 1 and len(markers[0].get_xdata()) == len(catches) >= 1


def test_save_line_figures_writes_three_pngs(tmp_path):
    """save_line_figures writes the distance, energy and hand-path figures."""
    trajectory, summary = _run()
    paths = save_line_figures(trajectory, summary["swings"], tmp_path, "run")
    assert [p.name for p in paths] == ["run_distance.png", "run_energy.png", "run_hands.png"]
    assert all(p.stat().st_size > 1000 for p in paths)
