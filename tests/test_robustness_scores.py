"""Scores of a sweep (brachio.robustness.scores)."""

from brachio.robustness.scores import axis_scores, scores_table, trial_results


def _rows(axis, level, seeds, starts=("paper-1", "paper-2")):
    """Rows of one trial: ``seeds`` maps a seed to the successes of its starts."""
    return [
        dict(axis=axis, parameter="", level=level, value=float(level), seed=seed, start=start, success=ok)
        for seed, oks in seeds.items()
        for start, ok in zip(starts, oks)
    ]


def test_a_seed_needs_every_start_and_a_trial_more_than_half_its_seeds():
    """A trial passes with 3 of 5 seeds whose two starts both succeed, and fails with 2 of 4."""
    rows = _rows("torque_noise", 0, {0: (1, 1), 1: (1, 1), 2: (1, 1), 3: (1, 0), 4: (0, 0)})
    rows += _rows("torque_noise", 1, {0: (1, 1), 1: (1, 1), 2: (0, 1), 3: (1, 0)})
    trials = trial_results(rows, starts=2)
    assert trials[("torque_noise", "", 0)]["passed"] and trials[("torque_noise", "", 0)]["succeeded"] == 3
    assert not trials[("torque_noise", "", 1)]["passed"]


def test_axis_score_is_the_fraction_of_passing_trials_and_overall_their_mean():
    """delay 2 of 4 trials, pushes 1 of 1: scores 0.5 and 1, overall 0.75; the others None."""
    rows = [r for level, ok in enumerate((1, 1, 0, 0)) for r in _rows("delay", level, {0: (ok, ok)})]
    rows += _rows("pushes", 0, {0: (1, 1)})
    result = axis_scores(rows, starts=2, axes=("delay", "pushes"))
    assert result["scores"]["delay"] == 0.5 and result["scores"]["pushes"] == 1.0
    assert result["scores"]["overall"] == 0.75 and result["scores"]["model_error"] is None
    assert "| delay | 0.500 | 2/4 |" in scores_table(result["scores"], result["trials"])


def test_trials_with_missing_runs_are_left_out():
    """A trial with a start not yet run, or fewer seeds than the axis has, is not scored."""
    rows = _rows("delay", 0, {0: (1, 1)}) + _rows("delay", 1, {0: (0,)})
    rows += _rows("velocity_noise", 0, {0: (1, 1)})
    result = axis_scores(rows, starts=2, seeds={"velocity_noise": 10})
    assert result["trials"]["delay"] == {"trials": 1, "passed": 1}
    assert result["scores"]["velocity_noise"] is None
