"""Specification of brachio.controllers.brachiate_settings: the gait layer's settings, checked by name."""

import pytest

from brachio import ParamsError
from brachio.controllers.brachiate_settings import BrachiateSettings


@pytest.mark.parametrize(
    "field, value",
    [("plan_iterations", 0), ("ahead_share", 0.0), ("ahead_share", 1.5), ("tracking_iterations", 1.5),
     ("extend_radius", -0.1), ("extend_time", float("nan")), ("max_extensions", -1), ("active_set_max", 0),
     ("recover_gain", -1.0), ("recover_stiffness", float("inf")), ("recover_deceleration", 0.0),
     ("recover_inset", -0.1), ("arrival_width", 2.0), ("under_line_skip", -1), ("replan_after", 0),
     ("under_line_depth", -0.01), ("under_line_depth", float("nan")), ("under_line_ramp", 0), ("under_line_shoulder", 1),
     ("arrival_margin", 0.0), ("arrival_margin", 2.0), ("arrival_miss", -0.01), ("plain_after_failure", 1), ("plain_after", 0), ("plain_after", True), ("plain_after", 1.5)],
)
def test_bad_gait_settings_are_refused_by_name(field, value):
    """Each setting is checked, and the error names it and its value."""
    with pytest.raises(ParamsError, match=field):
        BrachiateSettings(**{field: value})


def test_the_defaults_plan_a_one_second_swing_of_fifty_knots_with_the_hand_and_shoulder_under_the_line_and_no_replan():
    """The line runs' settings (docs/line.md, seventh session): the shoulder's row, the arrival's switch after a
    converged plan off the capture circle, retries without them after two failures, the posture guess."""
    settings = BrachiateSettings()
    assert settings.knots == 50 and settings.replan_after is None and settings.brake_guess and settings.posture_guess
    assert settings.under_line_skip == 3 and settings.under_line_depth == 0.1 and settings.under_line_ramp == 15
    assert settings.under_line_window is None and settings.under_line_shoulder and not settings.under_line_spheres
    assert settings.plain_after_failure and settings.plain_after == 2
    assert settings.arrival_width == 1.3 and settings.arrival_margin == 0.27 and settings.arrival_miss == 0.015
