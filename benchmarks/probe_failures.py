"""How the commands of actor-alone probes fail, by kind: one group of bars per probe, from the probe results file.

    python benchmarks/probe_failures.py base2 v34 v37 v38 --png docs/img/probe_failures.png

Each probe's failed chain commands (``fails`` of every seed's line in ``benchmarks/results/stream-probes.jsonl``,
written by ``benchmarks/stream_probe.py``) are summed over its seeds and drawn as bars, one per kind of failure,
beside its success by action.  Prints the table as Markdown.
"""

from __future__ import annotations

import argparse
import json
import sys
import textwrap
from collections import Counter
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results" / "stream-probes.jsonl"
MEASURES = ("overall", "point", "touch", "push")


def load(path: Path, probes: list[str]) -> dict[str, list[dict]]:
    lines: dict[str, list[dict]] = {p: [] for p in probes}
    with open(path) as fh:
        for line in fh:
            rec = json.loads(line)
            if rec.get("probe") in lines:
                lines[rec["probe"]].append(rec)
    missing = [p for p, recs in lines.items() if not recs]
    if missing:
        raise ValueError(f"no probe named {', '.join(missing)} in {path}")
    return lines


def summarize(lines: dict[str, list[dict]]) -> tuple[list[str], dict[str, Counter], dict[str, dict[str, float]]]:
    fails = {p: sum((Counter(r["fails"]) for r in recs), Counter()) for p, recs in lines.items()}
    rates = {p: {m: sum(r[m] for r in recs) / len(recs) for m in MEASURES} for p, recs in lines.items()}
    total = sum(fails.values(), Counter())
    kinds = [k for k, _ in total.most_common()]
    return kinds, fails, rates


def markdown(lines, kinds, fails, rates) -> str:
    head = "| probe | seeds | " + " | ".join(MEASURES) + " | " + " | ".join(kinds) + " |"
    rows = [head, "|" + "---|" * (2 + len(MEASURES) + len(kinds))]
    for p, recs in lines.items():
        rows.append(f"| {p} | {len(recs)} | " + " | ".join(f"{rates[p][m]:.2f}" for m in MEASURES) + " | "
                    + " | ".join(str(fails[p][k]) for k in kinds) + " |")
    return "\n".join(rows)


def plot(lines, kinds, fails, rates, png: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    probes = list(lines)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.2), gridspec_kw={"width_ratios": [3, 1.3]})
    width = 0.8 / len(probes)
    x = np.arange(len(kinds))
    for i, p in enumerate(probes):
        ax1.bar(x + i * width, [fails[p][k] for k in kinds], width, label=f"{p} ({len(lines[p])} seeds)")
    ax1.set_xticks(x + width * (len(probes) - 1) / 2)
    ax1.set_xticklabels([textwrap.fill(k, 16) for k in kinds], fontsize=7)
    ax1.set_ylabel("failed chain commands (all seeds)")
    ax1.set_title("how commands fail")
    ax1.legend(fontsize=8)
    xm = np.arange(len(MEASURES))
    for i, p in enumerate(probes):
        ax2.bar(xm + i * width, [rates[p][m] for m in MEASURES], width)
    ax2.set_xticks(xm + width * (len(probes) - 1) / 2)
    ax2.set_xticklabels(MEASURES)
    ax2.set_ylim(0, 1)
    ax2.set_ylabel("success (mean over seeds)")
    ax2.set_title("success")
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("probes", nargs="+", help="probe names, as in the results file's 'probe' field")
    p.add_argument("--results", default=str(RESULTS), help="the probe results file (JSON lines)")
    p.add_argument("--png", help="write the plot here")
    args = p.parse_args(argv)
    try:
        lines = load(Path(args.results), args.probes)
    except (OSError, ValueError) as exc:
        print(f"probe_failures: error: {exc}", file=sys.stderr)
        return 2
    kinds, fails, rates = summarize(lines)
    print(markdown(lines, kinds, fails, rates))
    if args.png:
        plot(lines, kinds, fails, rates, args.png)
    return 0


if __name__ == "__main__":
    sys.exit(main())
