"""Paired differences of a sweep's seeds against a committed sweep summary (its per-seed values), seed by seed.

For comparing a new sweep with one whose run folders are not at hand, only its ``summary.json`` (as
docs/results/ keeps them: each metric's ``values`` in the order of its ``seeds``).  Prints, per metric, the
summary's mean and the new runs' over the seeds both have, the mean paired difference (new - summary) with
its 95% t interval (``analysis.stats.mean_ci``), and the seeds better and worse.

    python benchmarks/paired_against_summary.py runs/sweep10-budget400-slow --against docs/results/sweep10-stream-today.json
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from actionwords.analysis.stats import mean_ci
from actionwords.jsonio import dig, read_json

KEYS = ("action.success_rate", "action.by_action.point", "action.by_action.touch", "action.by_action.push",
        "action.from_rest.success_rate", "generalisation.switch.success_rate", "generalisation.heldout.success_rate",
        "generalisation.heldout.trained_pairs_success_rate", "chains.mean_completed", "naming.sentence_accuracy",
        "localizer.test_accuracy")


def paired(runs: dict[int, dict], summary: dict, keys=KEYS) -> dict[str, dict]:
    base_seeds = summary["seeds"]
    seeds = sorted(s for s in runs if s in base_seeds)
    if not seeds:
        raise ValueError("no seed in common with the summary")
    out = {}
    for key in keys:
        if key not in summary["metrics"]:
            continue
        values = summary["metrics"][key]["values"]
        old = np.array([values[base_seeds.index(s)] for s in seeds], dtype=float)
        new = np.array([dig(runs[s], key) for s in seeds], dtype=float)
        d = new - old
        ci = mean_ci(d.tolist())
        half = ci["ci95"][1] - ci["mean"] if ci["ci95"][1] is not None else float("nan")
        out[key] = {"seeds": len(d), "summary": float(old.mean()), "new": float(new.mean()),
                    "difference": ci["mean"], "ci95_half": half, "better": int((d > 0).sum()),
                    "worse": int((d < 0).sum())}
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("sweep", help="a sweep folder (seed*/metrics.json inside)")
    p.add_argument("--against", required=True, metavar="SUMMARY_JSON", help="a sweep's summary.json")
    args = p.parse_args(argv)
    try:
        runs = {int(f.parent.name[len("seed"):]): read_json(f, "a run's metrics")
                for f in Path(args.sweep).glob("seed*/metrics.json")}
        table = paired(runs, read_json(Path(args.against), "the sweep summary"))
    except (OSError, ValueError, KeyError) as exc:
        print(f"paired_against_summary: error: {exc}", file=sys.stderr)
        return 2
    print(f"{'metric':52s} {'summary':>8s} {'new':>8s}  difference, 95% interval  better/worse")
    for key, r in table.items():
        print(f"{key:52s} {r['summary']:8.3f} {r['new']:8.3f}  {r['difference']:+.3f} ± {r['ci95_half']:.3f}"
              f"            {r['better']}/{r['worse']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
