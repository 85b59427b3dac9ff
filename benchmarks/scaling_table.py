"""Rows of docs/RESULTS.md's scaling table from sweeps' run folders: per measure, mean ± 95% half-interval.

    python benchmarks/scaling_table.py "paper's world=runs/sweep10-stream-today:0-4" \
        "4 verbs=runs/sweep5-four-verbs:0-4"

Each argument is LABEL=SWEEP_DIR[:FIRST-LAST] (the seeds to take; default all).  Prints the Markdown rows (the
last cell: a run's training time in seconds, median and range, from timings.json) and, per row, the
localizer's epochs to its best test accuracy and the actor's training commands (from learning_curve.json).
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


def _dirs(spec: str) -> list[Path]:
    path, _, seeds = spec.partition(":")
    dirs = sorted(Path(path).glob("seed*[0-9]"), key=lambda p: int(p.name[4:]))
    if seeds:
        lo, hi = (int(v) for v in seeds.split("-"))
        dirs = [d for d in dirs if lo <= int(d.name[4:]) <= hi]
    if not dirs:
        raise ValueError(f"no seed folders in {path!r}")
    return dirs


def row(label: str, spec: str) -> str:
    dirs = _dirs(spec)
    metrics = [json.loads((d / "metrics.json").read_text()) for d in dirs]
    cells = []
    for key in KEYS:
        values = [_get(m, key) for m in metrics]
        if any(v is None for v in values):
            cells.append("–")
            continue
        ci = mean_ci(values)
        cells.append(f"{ci['mean']:.3f} ± {ci['mean'] - ci['ci95'][0]:.3f}")
    seconds = [json.loads((d / "timings.json").read_text())["total"] for d in dirs]
    cells.append(f"{np.median(seconds):.0f} ({min(seconds):.0f}–{max(seconds):.0f})")
    epochs = [int(np.argmax(json.loads((d / "learning_curve.json").read_text())["localizer"]["test_accuracy"]))
              for d in dirs]
    sizes = {len(json.loads((d / "learning_curve.json").read_text())["action"]["success"]) for d in dirs}
    return (f"| {label} | " + " | ".join(cells) + " |\n"
            f"  ({label}: seeds {dirs[0].name[4:]}-{dirs[-1].name[4:]}, localizer epochs to its best test accuracy "
            f"{epochs}, mean {np.mean(epochs):.0f}; actor training commands {sorted(sizes)})")


PLOTTED = (("localizer.test_accuracy", "localizer"), ("action.by_action.point", "point"),
           ("action.by_action.touch", "touch"), ("action.by_action.push", "push"), ("action.by_action.pull", "pull"),
           ("action.success_rate", "all verbs"), ("naming.sentence_accuracy", "naming"))


def plot(rows: list[tuple[str, str]], png: str) -> None:
    """Grouped bars: per measure, one bar per world (mean over its seeds, the 95% interval as a line)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8.0, 3.6))
    width = 0.8 / len(rows)
    for k, (label, spec) in enumerate(rows):
        metrics = [json.loads((d / "metrics.json").read_text()) for d in _dirs(spec)]
        means, errs, xs = [], [], []
        for i, (key, _) in enumerate(PLOTTED):
            values = [_get(m, key) for m in metrics]
            if any(v is None for v in values):
                continue
            ci = mean_ci(values)
            xs.append(i - 0.4 + (k + 0.5) * width)
            means.append(ci["mean"])
            errs.append(ci["mean"] - ci["ci95"][0])
        ax.bar(xs, means, width, yerr=errs, capsize=2, label=label)
    ax.set_xticks(range(len(PLOTTED)), [name for _, name in PLOTTED])
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("mean over seeds (95% interval)")
    ax.set_title("Success at the window's end, localizer and namer accuracy, by world", fontsize=10)
    ax.legend(fontsize=7, loc="upper center", ncol=2)
    fig.tight_layout()
    fig.savefig(png, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("rows", nargs="+", metavar="LABEL=SWEEP_DIR[:FIRST-LAST]")
    p.add_argument("--png", help="also write a bar plot of the rows here")
    args = p.parse_args(argv)
    try:
        rows = []
        for spec in args.rows:
            label, sep, rest = spec.partition("=")
            if not sep:
                raise ValueError(f"{spec!r} is not LABEL=SWEEP_DIR")
            rows.append((label, rest))
            print(row(label, rest))
        if args.png:
            plot(rows, args.png)
    except (ValueError, OSError, KeyError) as exc:
        print(f"scaling_table: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
