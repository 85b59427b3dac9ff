"""Rows of docs/RESULTS.md's scaling table from sweeps' run folders: per measure, mean ± 95% half-interval.

    python benchmarks/scaling_table.py "paper's world=runs/sweep10-stream-today:0-4" \
        "4 verbs=runs/sweep5-four-verbs:0-4"

Each argument is LABEL=SWEEP_DIR[:FIRST-LAST] (the seeds to take; default all finished ones), or several such
joined by ``+``.  Prints the Markdown
rows of docs/RESULTS.md's table (the seeds, then the measures; the last cell: a run's training time in seconds,
median and range, from timings.json) and, per row, the
localizer's epochs to its best test accuracy and the actor's training commands (from learning_curve.json).
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

import numpy as np

from actionwords.analysis.stats import mean_ci
from actionwords.jsonio import dig

KEYS = ("localizer.test_accuracy", "action.success_rate", "action.by_action.point", "action.by_action.touch",
        "action.by_action.push", "action.by_action.pull", "generalisation.switch.success_rate",
        "generalisation.heldout.success_rate", "naming.sentence_accuracy", "naming.indecisive_rate")


def seed_dirs(spec: str) -> list[Path]:
    """The finished seed folders (``seedN`` with a ``COMPLETE`` marker) of ``SWEEP_DIR[:FIRST-LAST]``, or of
    several such joined by ``+`` (one row pooling sweeps made of different seeds)."""
    if "+" in spec:
        return [d for part in spec.split("+") for d in seed_dirs(part)]
    path, _, seeds = spec.partition(":")
    dirs = sorted((p for p in Path(path).glob("seed*") if re.fullmatch(r"seed\d+", p.name) and (p / "COMPLETE").exists()),
                  key=lambda p: int(p.name[4:]))
    if seeds:
        m = re.fullmatch(r"(\d+)-(\d+)", seeds)
        if not m:
            raise ValueError(f"{spec!r}: the seeds must be FIRST-LAST, e.g. {path}:0-4")
        lo, hi = int(m.group(1)), int(m.group(2))
        dirs = [d for d in dirs if lo <= int(d.name[4:]) <= hi]
    if not dirs:
        raise ValueError(f"no finished seed folders in {path!r}")
    return dirs


def _cell(values: list[float]) -> str:
    ci = mean_ci(values)
    if len(values) < 2:
        return f"{ci['mean']:.3f}"
    return f"{ci['mean']:.3f} ± {ci['mean'] - ci['ci95'][0]:.3f}"


def row(label: str, spec: str) -> str:
    dirs = seed_dirs(spec)
    metrics = [json.loads((d / "metrics.json").read_text()) for d in dirs]
    first, last = dirs[0].name[4:], dirs[-1].name[4:]
    cells = [first if first == last else f"{first}–{last}"] if len(dirs) == int(last) - int(first) + 1 else \
        [", ".join(d.name[4:] for d in dirs)]
    for key in KEYS:
        values = [dig(m, key) for m in metrics]
        if any(v is None for v in values):
            cells.append("–")
            continue
        cells.append(_cell(values))
    seconds = [json.loads((d / "timings.json").read_text())["total"] for d in dirs]
    cells.append(f"{np.median(seconds):.0f} ({min(seconds):.0f}–{max(seconds):.0f})")
    curves = [json.loads((d / "learning_curve.json").read_text()) for d in dirs]
    epochs = [1 + int(np.argmax(c["localizer"]["test_accuracy"])) for c in curves]  # one value after each epoch
    sizes = {len(c["action"]["success"]) for c in curves}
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
        metrics = [json.loads((d / "metrics.json").read_text()) for d in seed_dirs(spec)]
        means, errs, xs = [], [], []
        for i, (key, _) in enumerate(PLOTTED):
            values = [dig(m, key) for m in metrics]
            if any(v is None for v in values):
                continue
            ci = mean_ci(values)
            xs.append(i - 0.4 + (k + 0.5) * width)
            means.append(ci["mean"])
            errs.append(ci["mean"] - ci["ci95"][0] if len(values) > 1 else 0.0)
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
    except (ValueError, OSError, KeyError, TypeError) as exc:
        print(f"scaling_table: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
