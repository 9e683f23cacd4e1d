"""Regenerate docs/line/: the figures of line-regular and line-irregular (seed 0).

Run from the repository: ``python benchmarks/line_figures.py [--out docs/line]``.
"""

import argparse
import json

from brachio.line_runs import line_run, run_line
from brachio.viz.line_plots import save_line_figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/line")
    args = parser.parse_args()
    summaries = {}
    for name, seed in (("line-regular", 0), ("line-irregular", 0)):
        trajectory, summary = run_line(line_run(name, seed=seed))
        for path in save_line_figures(trajectory, summary["swings"], args.out, name):
            print(f"wrote {path}")
        summary.pop("swings")
        summaries[name] = summary
    with open(f"{args.out}/summary.json", "w") as file:
        json.dump(summaries, file, indent=2)
    print(f"wrote {args.out}/summary.json")


if __name__ == "__main__":
    main()
