"""The command stream and the first-success protocol side by side, from two sweeps' summary.json.

    python benchmarks/compare_protocols.py runs/sweep10-stream runs/sweep10-first-success

Prints a Markdown table: each measure's mean and 95% interval over the seeds under each protocol, and the
bar the command stream was set.  The two sweeps should hold the same seeds.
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


def table(stream: dict, first: dict) -> str:
    lines = [f"| measure | command stream, {stream['n_runs']} seeds | first success, {first['n_runs']} seeds | "
             "bar set for the stream |", "|---|---|---|---|"]
    for label, key, bar in ROWS:
        lines.append(f"| {label} | {cell(stream['metrics'].get(key))} | {cell(first['metrics'].get(key))} | {bar} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("stream", type=Path)
    p.add_argument("first_success", type=Path)
    args = p.parse_args(argv)
    try:
        s, f = (json.loads((d / "summary.json").read_text()) for d in (args.stream, args.first_success))
    except (OSError, json.JSONDecodeError) as exc:
        print(f"compare_protocols: error: {exc}", file=sys.stderr)
        return 2
    if s["seeds"] != f["seeds"]:
        print(f"compare_protocols: note: different seeds ({s['seeds']} and {f['seeds']})", file=sys.stderr)
    print(table(s, f))
    return 0


if __name__ == "__main__":
    sys.exit(main())
