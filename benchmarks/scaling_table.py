"""Rows of docs/RESULTS.md's scaling table from sweeps' run folders: per measure, mean ± 95% half-interval.

    python benchmarks/scaling_table.py "paper's world=runs/sweep10-stream-today:0-4" \
        "4 verbs=runs/sweep5-four-verbs:0-4"

Each argument is LABEL=SWEEP_DIR[:FIRST-LAST] (the seeds to take; default all).  Prints the Markdown rows and,
per row, the localizer's epochs to its best test accuracy (from each seed's learning_curve.json).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from actionwords.analysis.stats import mean_ci

KEYS = ("localizer.test_accuracy", "action.success_rate", "action.by_action.point", "action.by_action.touch",
        "action.by_action.push", "action.by_action.pull", "generalisation.switch.success_rate",
        "generalisation.heldout.success_rate", "naming.sentence_accuracy", "naming.indecisive_rate")


def _get(d: dict, key: str):
    for k in key.split("."):
        d = d.get(k) if isinstance(d, dict) else None
    return d


def row(label: str, spec: str) -> str:
    path, _, seeds = spec.partition(":")
    dirs = sorted(Path(path).glob("seed*[0-9]"), key=lambda p: int(p.name[4:]))
    if seeds:
        lo, hi = (int(v) for v in seeds.split("-"))
        dirs = [d for d in dirs if lo <= int(d.name[4:]) <= hi]
    if not dirs:
        raise ValueError(f"no seed folders in {path!r}")
    metrics = [json.loads((d / "metrics.json").read_text()) for d in dirs]
    cells = []
    for key in KEYS:
        values = [_get(m, key) for m in metrics]
        if any(v is None for v in values):
            cells.append("–")
            continue
        ci = mean_ci(values)
        cells.append(f"{ci['mean']:.3f} ± {ci['mean'] - ci['ci95'][0]:.3f}")
    epochs = [int(np.argmax(json.loads((d / "learning_curve.json").read_text())["localizer"]["test_accuracy"]))
              for d in dirs]
    return (f"| {label} | " + " | ".join(cells) + " |\n"
            f"  ({label}: seeds {dirs[0].name[4:]}-{dirs[-1].name[4:]}, localizer epochs to its best test accuracy "
            f"{epochs}, mean {np.mean(epochs):.0f})")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("rows", nargs="+", metavar="LABEL=SWEEP_DIR[:FIRST-LAST]")
    args = p.parse_args(argv)
    try:
        for spec in args.rows:
            label, sep, rest = spec.partition("=")
            if not sep:
                raise ValueError(f"{spec!r} is not LABEL=SWEEP_DIR")
            print(row(label, rest))
    except (ValueError, OSError, KeyError) as exc:
        print(f"scaling_table: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
