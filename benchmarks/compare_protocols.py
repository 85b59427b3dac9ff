"""Sweeps side by side (the command stream and the first-success protocol, or two models), from their summary.json.

    python benchmarks/compare_protocols.py runs/sweep10-stream runs/sweep10-first-success
    python benchmarks/compare_protocols.py "staged goals=runs/sweep10-staged" "paper's inputs=runs/sweep10-paper"

Prints a Markdown table: each measure's mean and 95% interval over the seeds of each sweep, and the bar the
command stream was set.  Each argument is ``DIR`` or ``LABEL=DIR``; without labels two sweeps are the command
stream and the first-success protocol, as in the first line.  The sweeps should hold the same seeds.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROWS = (  # (label, key, bar for the stream)
    ("overall success", "action.success_rate", "≥ 0.90"),
    ("point", "action.by_action.point", "≥ 0.85"),
    ("touch", "action.by_action.touch", "≥ 0.85"),
    ("push", "action.by_action.push", "≥ 0.85"),
    ("first commands from the rest region", "action.from_rest.success_rate", "≥ 0.85"),
    ("pushes that pulled the target ≥ 5 cm towards the robot", "action.push_toward_robot_rate", "near 0"),
    ("changed command, judged on the new one", "generalisation.switch.success_rate", "≥ 0.80"),
    ("held-out action-slot pairs", "generalisation.heldout.success_rate", "≥ 0.80"),
    ("chains of 5: commands completed in a row", "chains.mean_completed", "≥ 4.0"),
    ("namer sentence accuracy", "naming.sentence_accuracy", "≥ 0.90"),
    ("namer: steps to say a new command", "naming.switch_latency_steps", ""),
    ("localizer test accuracy", "localizer.test_accuracy", "(paper ~0.95)"),
    ("the same episodes judged at the 60-step limit", "action.held_to_end.success_rate", ""),
)


def cell(stats: dict | None) -> str:
    if not stats or stats.get("mean") is None:
        return "–"
    lo, hi = stats["ci95"]
    if lo is None:
        return f"{stats['mean']:.3f}"
    return f"{stats['mean']:.3f} ({lo:.3f}–{hi:.3f})"


def table(columns: list[tuple[str, dict]]) -> str:
    """The Markdown table of ``columns``, (label, summary) pairs."""
    head = " | ".join(f"{label}, {summary['n_runs']} seeds" for label, summary in columns)
    lines = [f"| measure | {head} | bar set for the stream |", "|---|" + "---|" * len(columns) + "---|"]
    for label, key, bar in ROWS:
        cells = " | ".join(cell(summary["metrics"].get(key)) for _, summary in columns)
        lines.append(f"| {label} | {cells} | {bar} |")
    return "\n".join(lines)


DEFAULT_LABELS = ("command stream", "first success")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("sweeps", nargs="+", metavar="[LABEL=]DIR", help="sweep folders, each holding a summary.json")
    args = p.parse_args(argv)
    columns = []
    unlabelled = not any("=" in item for item in args.sweeps)
    for i, item in enumerate(args.sweeps):
        label, sep, folder = item.partition("=") if "=" in item else ("", "", item)
        if not sep:
            label = DEFAULT_LABELS[i] if unlabelled and len(args.sweeps) == 2 else Path(folder).name
        try:
            columns.append((label, json.loads((Path(folder) / "summary.json").read_text())))
        except (OSError, json.JSONDecodeError) as exc:
            print(f"compare_protocols: error: {exc}", file=sys.stderr)
            return 2
    seeds = {tuple(summary["seeds"]) for _, summary in columns}
    if len(seeds) > 1:
        print(f"compare_protocols: note: different seeds ({', '.join(map(str, sorted(seeds)))})", file=sys.stderr)
    print(table(columns))
    return 0


if __name__ == "__main__":
    sys.exit(main())
