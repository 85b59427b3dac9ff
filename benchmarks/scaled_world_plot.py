"""Where the scaled world's commands succeed and how they fail: a figure of sweeps' run folders.

    python benchmarks/scaled_world_plot.py "joints=runs/scaled-governor" "fingertip=runs/scaled-fingertip" \
        --png docs/img/scaled_world.png

Each argument is LABEL=SWEEP_DIR[:FIRST-LAST][+SWEEP_DIR...], as ``scaling_table.py`` reads it (the finished ``seedN``
folders, several sweeps pooled). Three panels: success by verb (mean over the
seeds with a 95% t interval, one bar per sweep), success by (verb, slot) pair of the last sweep (mean over its
seeds), and the last sweep's failures by reason (all seeds' evaluation commands together).
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from scaling_table import seed_dirs  # this folder

from actionwords.analysis.stats import mean_ci
from actionwords.jsonio import read_json


def _metrics(spec: str) -> list[dict]:
    dirs = seed_dirs(spec)
    if not dirs:
        raise ValueError(f"{spec}: no finished seed folders")
    return [read_json(d / "metrics.json", "a run's metrics") for d in dirs]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("sweeps", nargs="+", help="LABEL=SWEEP_DIR[+SWEEP_DIR...]")
    parser.add_argument("--png", required=True)
    args = parser.parse_args(argv)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sweeps = []
    for spec in args.sweeps:
        label, sep, path = spec.partition("=")
        if not sep:
            parser.error(f"{spec!r}: expected LABEL=SWEEP_DIR")
        sweeps.append((label, _metrics(path)))
    verbs = list(sweeps[-1][1][0]["action"]["by_action"])
    slots = list(sweeps[-1][1][0]["action"]["by_position"])

    fig, axes = plt.subplots(1, 3, figsize=(15, 5.4), gridspec_kw={"width_ratios": [1.4, 1.0, 1.2]})
    ax = axes[0]
    width = 0.8 / len(sweeps)
    for k, (label, runs) in enumerate(sweeps):
        means, halves = [], []
        for v in ["overall", *verbs]:
            values = [m["action"]["success_rate"] if v == "overall" else m["action"]["by_action"][v] for m in runs]
            ci = mean_ci(values)
            means.append(ci["mean"])
            halves.append(0.0 if ci["ci95"][1] is None else ci["ci95"][1] - ci["mean"])
        x = np.arange(len(verbs) + 1) + (k - (len(sweeps) - 1) / 2) * width
        ax.bar(x, means, width, yerr=halves, capsize=2, label=f"{label} ({len(runs)} seeds)")
    ax.axhline(0.85, color="k", lw=0.8, ls="--")
    ax.axhline(0.80, color="k", lw=0.8, ls=":")
    ax.set_xticks(np.arange(len(verbs) + 1), ["overall", *verbs])
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("success at the window's end")
    ax.set_title("by verb (lines: the bars, 0.85 overall and 0.80 per verb)", fontsize=10)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.09), ncol=1)

    label, runs = sweeps[-1]
    grid = np.array([[np.mean([m["action"]["by_pair"][f"{v} {s}"] for m in runs]) for s in slots] for v in verbs])
    ax = axes[1]
    im = ax.imshow(grid, vmin=0, vmax=1, cmap="RdYlGn")
    for i in range(len(verbs)):
        for j in range(len(slots)):
            ax.text(j, i, f"{grid[i, j]:.2f}", ha="center", va="center", fontsize=8)
    ax.set_xticks(range(len(slots)), slots, fontsize=8)
    ax.set_yticks(range(len(verbs)), verbs)
    ax.set_title("the last sweep, by pair")
    fig.colorbar(im, ax=ax, fraction=0.046)

    reasons: dict[str, int] = {}
    total = 0
    for m in runs:
        total += m["action"]["eval_episodes"]
        for reason, n in m["action"]["failures_by_reason"].items():
            reasons[reason] = reasons.get(reason, 0) + n
    ordered = sorted(reasons.items(), key=lambda kv: kv[1])
    ax = axes[2]
    ax.barh([r for r, _ in ordered], [100.0 * n / total for _, n in ordered])
    ax.set_xlabel(f"% of the {total} evaluation commands")
    ax.set_title("the last sweep: failures by reason")
    ax.tick_params(axis="y", labelsize=7)
    fig.tight_layout()
    fig.savefig(args.png, dpi=110)
    print(f"wrote {args.png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
