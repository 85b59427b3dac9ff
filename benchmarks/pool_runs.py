"""Pool finished run folders (several sweeps' seeds) into one table: the figures docs/RESULTS.md quotes.

    python benchmarks/pool_runs.py runs/sweep10-s6cvara/seed*/ runs/sweep10-s6cvara-b/seed*/ runs/sweep10-s6cvara-c/seed*/
    python benchmarks/pool_runs.py A_RUN... --against B_RUN...

Prints the sweep table (``actionwords sweep``'s, mean, sd with ddof 1, 95% t interval) over all the runs
given, with success by action with the true target and by push pair added, and how often each pair is
the worst of its seed (outright, or tied). With ``--against`` it also prints the paired differences of
the overall success (localizer's and true target), and of the command stream's measures where every run has
them, matched by seed: mean, standard error, and the seeds better and worse.
"""

from __future__ import annotations

import argparse
import collections
import math
import sys

import numpy as np

from actionwords.analysis.stats import HEADLINE, summarize_runs, summary_markdown
from actionwords.jsonio import dig, read_json
from actionwords.lexicon import ACTIONS, SLOTS

EXTRA = tuple(f"action.with_truth.by_action.{a}" for a in ACTIONS) + tuple(
    f"action.by_pair.push {s}" for s in SLOTS) + tuple(f"action.with_truth.by_pair.push {s}" for s in SLOTS)
PAIRED = ("action.success_rate", "action.with_truth.success_rate")
#: the command stream's measures, paired too where every run has them
PAIRED_STREAM = tuple(f"action.by_action.{a}" for a in ACTIONS) + (
    "action.from_rest.success_rate", "generalisation.switch.success_rate", "generalisation.heldout.success_rate",
    "chains.mean_completed", "naming.sentence_accuracy", "naming.switch_latency_steps")
#: measures where less is better: their "better" counts the seeds where the difference is negative
LOWER_IS_BETTER = {"naming.switch_latency_steps"}


def load(runs: list[str]) -> dict[int, dict]:
    """seed -> metrics of each run folder; one line error for a missing or repeated seed."""
    out = {}
    for run in runs:
        m = read_json(f"{run}/metrics.json", "metrics file")
        if m["seed"] in out:
            raise ValueError(f"seed {m['seed']} is given twice ({run})")
        out[m["seed"]] = m
    return dict(sorted(out.items()))


def worst_pairs(metrics: list[dict]) -> dict[str, dict[str, int]]:
    """For each pair, in how many runs it is the lowest (localizer's target) alone, and tied for lowest."""
    counts: dict[str, dict[str, int]] = collections.defaultdict(lambda: {"outright": 0, "tied": 0})
    for m in metrics:
        pairs = m["action"]["by_pair"]
        low = min(pairs.values())
        worst = [k for k, v in pairs.items() if v == low]
        for k in worst:
            counts[k]["outright" if len(worst) == 1 else "tied"] += 1
    return dict(sorted(counts.items(), key=lambda kv: -kv[1]["outright"]))


def paired(a: dict[int, dict], b: dict[int, dict]) -> dict[str, dict]:
    seeds = sorted(set(a) & set(b))
    out = {}
    for key in PAIRED + PAIRED_STREAM:
        pairs = [(dig(a[s], key), dig(b[s], key)) for s in seeds]
        if key not in PAIRED and any(x is None or y is None for x, y in pairs):
            continue
        d = np.array([y - x for x, y in pairs], dtype=float)
        se = float(d.std(ddof=1) / math.sqrt(len(d))) if len(d) > 1 else None
        gain = -d if key in LOWER_IS_BETTER else d
        out[key] = {"seeds": len(d), "mean": float(d.mean()), "se": se, "better": int((gain > 0).sum()),
                    "worse": int((gain < 0).sum())}
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+", metavar="RUN", help="finished run folders")
    p.add_argument("--against", nargs="+", metavar="RUN", help="run folders to compare with, seed by seed")
    args = p.parse_args(argv)
    try:
        a = load(args.runs)
        b = load(args.against) if args.against else None
    except (ValueError, KeyError, TypeError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    metrics = list(a.values())
    summary = summarize_runs(metrics, list(a), keys=HEADLINE + EXTRA)
    print(summary_markdown(summary, "python benchmarks/pool_runs.py " + " ".join(args.runs[:2]) + " ..."))
    print("| pair | worst of its seed, outright | tied |\n|---|---|---|")
    for k, c in worst_pairs(metrics).items():
        print(f"| {k} | {c['outright']} | {c['tied']} |")
    if b is not None:
        print("\n| paired difference (--against minus the runs) | seeds | mean | standard error | better | worse |")
        print("|---|---|---|---|---|---|")
        for key, d in paired(a, b).items():
            se = "–" if d["se"] is None else f"{d['se']:.3f}"
            print(f"| {key} | {d['seeds']} | {d['mean']:+.3f} | {se} | {d['better']} | {d['worse']} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
