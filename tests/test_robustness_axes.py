"""The six robustness axes (brachio.robustness.axes) and their cases (brachio.robustness.campaign)."""

import pytest

from brachio import ParamsError, Robot
from brachio.robustness.axes import AXIS_NAMES, robustness_axes
from brachio.robustness.campaign import parse_axes, robustness_cases
from brachio.robustness.departures import CoulombFriction, DampingShift, LinkScale

ROBOT = Robot()


def test_the_axes_have_the_benchmark_ranges_scaled_to_the_torque_limit():
    """21 levels from none to the largest; torque ranges scaled by τmax/6 = 5 for 30 N·m."""
    axes = robustness_axes(ROBOT)
    assert tuple(axes) == AXIS_NAMES
    assert axes["velocity_noise"].grids[0][1][0] == 0.0 and axes["velocity_noise"].grids[0][1][-1] == 0.5
    assert axes["torque_noise"].grids[0][1][-1] == pytest.approx(1.1 * 5.0)
    assert axes["delay"].grids[0][1][-1] == pytest.approx(0.04)
    assert axes["torque_response"].grids[0][1][0] == pytest.approx(0.1)
    assert all(len(levels) == 21 for axis in axes.values() if axis.name != "pushes" for _, levels in axis.grids)
    assert axes["velocity_noise"].seeds == 10 and axes["pushes"].trials == 50


def test_model_error_departs_in_one_parameter_at_a_time():
    """Model error: 9 inertial scalings, 3 damping shifts and one Coulomb friction."""
    model = robustness_axes(ROBOT)["model_error"]
    kinds = {name: model.make(name, levels[-1]) for name, levels in model.grids}
    assert len(kinds) == 13
    assert kinds["inertia[2]"] == LinkScale(2, "inertia", 1.25)
    assert isinstance(kinds["damping[1]"], DampingShift) and kinds["damping[1]"].shift == pytest.approx(0.1)
    assert isinstance(kinds["coulomb"], CoulombFriction) and kinds["coulomb"].force == pytest.approx(0.2 * 5.0)


def test_a_campaign_has_one_case_per_level_seed_and_start():
    """Cases: levels × seeds × starts per axis, each with a distinct id."""
    axes = robustness_axes(ROBOT, levels=3, noise_seeds=2, push_runs=4)
    cases = robustness_cases("reach", {n: axes[n] for n in ("velocity_noise", "pushes")})
    assert len(cases) == (3 * 2 + 4) * 2
    assert len({case.case_id for case in cases}) == len(cases)


def test_axes_are_parsed_from_a_comma_list():
    """``delay,pushes`` selects two axes in the benchmark order; an unknown name is refused by name."""
    assert parse_axes("pushes,delay") == ("delay", "pushes") and parse_axes(None) == AXIS_NAMES
    with pytest.raises(ParamsError, match="wind"):
        parse_axes("delay,wind")
