"""Specification of brachio.viz.line_plots: the travel figures are drawn from the trajectory and written."""

from brachio import RobotParams
from brachio.controllers import ZeroTorque
from brachio.line import Gripper, Line
from brachio.line_metrics import summarize_travel
from brachio.travel import travel
from brachio.viz.line_plots import plot_clearance, plot_distance, save_line_figures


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


def test_the_clearance_figure_draws_the_clearance_and_the_margin():
    """plot_clearance draws the smallest clearance against time (no sphere: nothing finite) and the margin line."""
    import numpy as np

    t = np.linspace(0.0, 1.0, 11)
    clearance = np.linspace(0.5, 0.02, 11)
    clearance[0] = np.inf
    ax = plot_clearance(t, clearance, margin=0.0125)
    curve = [line for line in ax.lines if line.get_label() == "smallest clearance"][0]
    assert np.isnan(curve.get_ydata()[0]) and np.allclose(curve.get_ydata()[1:], clearance[1:])
    assert any(line.get_label().startswith("margin") for line in ax.lines)
