"""Tests of brachio.viz.plots: the paper's figures 4–10 from trajectories."""

from __future__ import annotations

import math

import numpy as np
import pytest

import brachio
from brachio.viz import plots


def _run(name_seed: int, with_cost: bool = True, steps: int = 40) -> brachio.Trajectory:
    """A small synthetic run: 3 joints, 2 torques held per sample, a cost per control call."""
    rng = np.random.default_rng(name_seed)
    t = 0.01 * np.arange(steps + 1)
    q = np.cumsum(rng.normal(0, 0.05, (steps + 1, 3)), axis=0)
    u = rng.uniform(-30, 30, (steps, 2))
    ee = np.column_stack([np.linspace(-2, 1, steps + 1), -np.sin(np.linspace(0, math.pi, steps + 1))])
    control_t = t[:-1:2]
    stats = {"cost": np.linspace(10, 1, len(control_t))} if with_cost else {}
    return brachio.Trajectory(t=t, q=q, v=np.zeros_like(q), u=u, ee=ee, ee_vel=np.zeros_like(ee),
                              control_t=control_t, stats=stats)


def _labels_and_legend(ax) -> None:
    assert "[" in ax.get_xlabel() and "]" in ax.get_xlabel(), ax.get_xlabel()
    assert "[" in ax.get_ylabel() and "]" in ax.get_ylabel(), ax.get_ylabel()
    assert ax.get_legend() is not None


def _horizontal_lines(ax) -> set[float]:
    return {round(float(line.get_ydata()[0]), 6) for line in ax.get_lines()
            if len(set(np.asarray(line.get_ydata(), float))) == 1 and line.get_linestyle() == "--"}


def test_save_paper_figures_writes_figures_4_to_10(tmp_path):
    """Two runs with costs give the seven PNG files of figures 4–10, named by figure and run."""
    written = plots.save_paper_figures(
        {"paper-1": _run(1), "paper-2": _run(2)}, tmp_path / "figs", 30.0, (1.0, 0.0)
    )
    assert [path.name for path in written] == [
        "fig4_joint_angles_paper-1.png", "fig5_joint_angles_paper-2.png",
        "fig6_torque_joint2.png", "fig7_torque_joint3.png", "fig8_objective.png",
        "fig9_end_effector_paper-1.png", "fig10_end_effector_paper-2.png",
    ]
    for path in written:
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_save_paper_figures_skips_the_objective_without_costs(tmp_path):
    """Runs without a recorded cost give every figure but figure 8."""
    written = plots.save_paper_figures({"paper-1": _run(1, with_cost=False)}, tmp_path, 30.0, (1.0, 0.0))
    assert "fig8_objective.png" not in [path.name for path in written]
    assert [path.name for path in written] == [
        "fig4_joint_angles_paper-1.png", "fig6_torque_joint2.png",
        "fig7_torque_joint3.png", "fig9_end_effector_paper-1.png",
    ]


def test_torque_is_drawn_as_held_steps_with_the_bounds():
    """Figure 6 draws u[:, 0] as post steps from t[:-1] for each run, with ±τ_max dashed lines."""
    runs = {"paper-1": _run(1), "paper-2": _run(2)}
    ax = plots.plot_torque(runs, 2, tau_max=30.0)
    steps = [line for line in ax.get_lines() if line.get_drawstyle() == "steps-post"]
    assert [line.get_label() for line in steps] == ["paper-1", "paper-2"]
    np.testing.assert_allclose(steps[0].get_xdata(), runs["paper-1"].t[:-1])
    np.testing.assert_allclose(steps[0].get_ydata(), runs["paper-1"].u[:, 0])
    np.testing.assert_allclose(plots.plot_torque(runs, 3).get_lines()[1].get_ydata(), runs["paper-2"].u[:, 1])
    assert _horizontal_lines(ax) == {30.0, -30.0}
    _labels_and_legend(ax)


def test_torque_of_a_passive_joint_is_refused():
    """Joint 1 is passive: asking for its torque raises ValueError naming the joint."""
    with pytest.raises(ValueError, match="joint = 1"):
        plots.plot_torque({"paper-1": _run(1)}, 1)


def test_joint_angles_have_three_curves_and_the_angle_bounds():
    """Figure 4 draws θ1, θ2, θ3 against t, with ±q_max dashed lines."""
    run = _run(3)
    ax = plots.plot_joint_angles(run)
    curves = [line for line in ax.get_lines() if line.get_linestyle() == "-"]
    assert len(curves) == 3
    np.testing.assert_allclose(curves[2].get_ydata(), run.q[:, 2])
    assert _horizontal_lines(ax) == {round(math.pi, 6), round(-math.pi, 6)}
    _labels_and_legend(ax)


def test_objective_is_drawn_against_the_control_times():
    """Figure 8 draws stats['cost'] against control_t, and leaves out a run without costs."""
    runs = {"paper-1": _run(1), "paper-2": _run(2, with_cost=False)}
    ax = plots.plot_cost(runs)
    assert [line.get_label() for line in ax.get_lines()] == ["paper-1"]
    np.testing.assert_allclose(ax.get_lines()[0].get_xdata(), runs["paper-1"].control_t)
    _labels_and_legend(ax)


def test_end_effector_path_has_the_line_the_target_and_equal_aspect():
    """Figure 9 draws the hand path, the line y = 0 and the target, with equal axis scales."""
    run = _run(4)
    ax = plots.plot_end_effector_path(run, target=(1.0, 0.0))
    by_label = {line.get_label(): line for line in ax.get_lines()}
    np.testing.assert_allclose(by_label["end effector"].get_xydata(), run.ee)
    assert set(np.asarray(by_label["line y = 0"].get_ydata(), float)) == {0.0}
    np.testing.assert_allclose(by_label["target"].get_xydata(), [[1.0, 0.0]])
    assert ax.get_aspect() == 1.0
    _labels_and_legend(ax)
