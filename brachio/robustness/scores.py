"""Scores of a robustness sweep: per trial pass or fail, per axis the fraction that pass.

A *seed* of a trial (axis, parameter, level) succeeds when all the task's starts
succeed at it; a trial passes when more than half its seeds succeed. An axis' score is
the fraction of its trials that pass; ``overall`` is the mean of the axes' scores.
Trials with a run still missing (a partial sweep) are left out and counted.
"""

from __future__ import annotations

from collections import defaultdict
from typing import Any, Iterable, Sequence

from .axes import AXIS_NAMES

TrialKey = tuple[str, str, int]


def trial_results(rows: Iterable[dict[str, Any]], starts: int) -> dict[TrialKey, dict[str, Any]]:
    """Per trial ``(axis, parameter, level)``: its ``value``, seeds run, seeds succeeded, ``passed``.

    Args:
        rows: Rows of the results (:class:`~brachio.robustness.store.ResultStore`).
        starts: Starts of the task: a seed with fewer rows is incomplete.
    """
    seeds: dict[TrialKey, dict[int, list[bool]]] = defaultdict(lambda: defaultdict(list))
    values: dict[TrialKey, float] = {}
    for row in rows:
        key = (row["axis"], row["parameter"], int(row["level"]))
        seeds[key][int(row["seed"])].append(bool(row["success"]))
        values[key] = float(row["value"])
    trials = {}
    for key, by_seed in seeds.items():
        complete = [all(runs) for runs in by_seed.values() if len(runs) >= starts]
        succeeded = sum(complete)
        trials[key] = {
            "value": values[key],
            "seeds": len(complete),
            "succeeded": succeeded,
            "incomplete": len(by_seed) - len(complete),
            "passed": bool(complete) and succeeded > len(complete) / 2,
        }
    return trials


def axis_scores(
    rows: Iterable[dict[str, Any]], starts: int, seeds: dict[str, int] | None = None,
    axes: Sequence[str] = AXIS_NAMES,
) -> dict[str, Any]:  # fmt: skip
    """The ``scores.json`` of a sweep, and the details behind it.

    Args:
        rows: Rows of the results.
        starts: Starts of the task.
        seeds: Seeds a trial of each axis should have; a trial with fewer is incomplete
            (left out of its score). None trusts the rows.
        axes: Axes of the campaign; the others are ``None``.

    Returns:
        ``{"scores": {axis: fraction or None, "overall": mean}, "trials": {axis: counts}}``.
    """
    trials = trial_results(rows, starts)
    scores: dict[str, float | None] = {}
    counts: dict[str, dict[str, int]] = {}
    for axis in AXIS_NAMES:
        mine = [
            t for (a, _, _), t in trials.items()
            if a == axis and t["incomplete"] == 0 and t["seeds"] >= (seeds or {}).get(axis, 1)
        ]  # fmt: skip
        passed = sum(t["passed"] for t in mine)
        counts[axis] = {"trials": len(mine), "passed": passed}
        scores[axis] = passed / len(mine) if (mine and axis in axes) else None
    present = [s for s in scores.values() if s is not None]
    scores["overall"] = sum(present) / len(present) if present else None
    return {"scores": scores, "trials": counts}


def scores_table(scores: dict[str, float | None], counts: dict[str, dict[str, int]] | None = None) -> str:
    """The scores as a markdown table (with trials passed / run when ``counts`` is given)."""
    lines = ["| axis | score | trials passed |", "|---|---|---|"]
    for axis in (*AXIS_NAMES, "overall"):
        score = scores.get(axis)
        cell = "—" if score is None else f"{score:.3f}"
        count = (counts or {}).get(axis)
        passed = f"{count['passed']}/{count['trials']}" if count and count["trials"] else ""
        lines.append(f"| {axis} | {cell} | {passed} |")
    return "\n".join(lines) + "\n"


__all__ = ["axis_scores", "scores_table", "trial_results"]
