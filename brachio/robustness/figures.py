"""One figure per axis: the fraction of seeds that succeed against the level."""

from __future__ import annotations

from collections import defaultdict
from os import PathLike
from pathlib import Path
from typing import Any

from .axes import AXIS_NAMES
from .scores import TrialKey


def axis_figures(trials: dict[TrialKey, dict[str, Any]], out_dir: str | PathLike, units: dict[str, str]) -> list[Path]:
    """Write ``DIR/<axis>.png`` for every axis with trials; return the paths.

    Each parameter of the axis is one line of success fraction (seeds succeeded / run)
    against the level; a trial passes above the dashed line at one half.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    paths = []
    for axis in AXIS_NAMES:
        lines: dict[str, list[tuple[float, float]]] = defaultdict(list)
        for (a, parameter, _), trial in sorted(trials.items()):
            if a == axis and trial["seeds"]:
                lines[parameter].append((trial["value"], trial["succeeded"] / trial["seeds"]))
        if not lines:
            continue
        figure, ax = plt.subplots(figsize=(6, 3.5))
        for parameter, points in sorted(lines.items()):
            points.sort()
            ax.plot([p[0] for p in points], [p[1] for p in points], marker="o", ms=3, label=parameter or None)
        ax.axhline(0.5, color="grey", ls="--", lw=0.8)
        ax.set_ylim(-0.05, 1.05)
        ax.set_xlabel(f"level [{units.get(axis, '')}]")
        ax.set_ylabel("fraction succeeded")
        ax.set_title(axis.replace("_", " "))
        if len(lines) > 1:
            ax.legend(fontsize=6, ncol=3)
        figure.tight_layout()
        path = out / f"{axis}.png"
        figure.savefig(path, dpi=110)
        plt.close(figure)
        paths.append(path)
    return paths


__all__ = ["axis_figures"]
