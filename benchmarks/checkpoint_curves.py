"""Learning curves of the greedy actor from runs with ``--checkpoints``: success against commands trained.

    python benchmarks/checkpoint_curves.py benchmarks/results/checkpoint-curves.jsonl \
        --png docs/img/checkpoint_curves.png

Reads a results file whose lines are ``stream_probe.py --checkpoints K`` or ``imitation_probe.py --learner
dagger+cacla --checkpoints K`` lines, each with a ``start`` label (how the actor began: "from scratch", "from the
fitted actor"), and draws, per start, each seed's overall success and its verbs' against the commands trained (thin
lines) and their mean (thick), with the bar.  Prints the means at each checkpoint.
"""

from __future__ import annotations

import argparse
import collections
import sys
from pathlib import Path

import numpy as np

from actionwords.jsonio import read_json_lines

PANELS = ("overall", "point", "touch", "push")


def load(path: Path) -> "collections.OrderedDict[str, list[dict]]":
    """The lines of ``path`` grouped by their ``start``, in the file's order; each must carry a ``curve``."""
    groups: collections.OrderedDict[str, list[dict]] = collections.OrderedDict()
    for n, d in read_json_lines(path):
        if not isinstance(d.get("start"), str) or not isinstance(d.get("curve"), list):
            raise ValueError(f"line {n} is not an object with a start label and a curve")
        for c in d["curve"]:
            if not isinstance(c, dict) or not isinstance(c.get("commands"), int) or any(
                    not isinstance(c.get(k), (int, float)) for k in PANELS):
                raise ValueError(f"line {n}: each point of the curve needs commands and {', '.join(PANELS)}")
        groups.setdefault(d["start"], []).append(d)
    return groups


def means(runs: list[dict]) -> list[dict]:
    """The runs' mean of each panel at each checkpoint (the runs must share their checkpoints)."""
    points = [[c["commands"] for c in r["curve"]] for r in runs]
    if any(p != points[0] for p in points):
        raise ValueError("the runs of one start have different checkpoints")
    return [{"commands": n, **{k: float(np.mean([r["curve"][i][k] for r in runs])) for k in PANELS}}
            for i, n in enumerate(points[0])]


def plot(groups, bar: float, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(PANELS), figsize=(14, 4.4), sharey=True)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, (start, runs) in enumerate(groups.items()):
        colour = colours[i % len(colours)]
        m = means(runs)
        for ax, k in zip(axes, PANELS):
            for r in runs:
                ax.plot([c["commands"] for c in r["curve"]], [c[k] for c in r["curve"]], color=colour, lw=0.7,
                        alpha=0.4)
            ax.plot([c["commands"] for c in m], [c[k] for c in m], color=colour, lw=2.2,
                    label=f"{start} ({len(runs)} seeds)")
    for ax, k in zip(axes, PANELS):
        ax.axhline(bar if k == "overall" else 0.85, color="0.3", lw=0.8, ls="--")
        ax.set_title(f"{k} (bar {bar if k == 'overall' else 0.85:.2f})")
        ax.set_xlabel("commands trained")
        ax.set_ylim(0, 1)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("greedy success")
    handles, labels = axes[0].get_legend_handles_labels()
    rows = -(-len(labels) // 3)  # three entries a row
    fig.legend(handles, labels, fontsize=8, loc="lower center", ncol=min(3, len(labels)), frameon=False)
    fig.suptitle("Command stream, actor alone, true target: the greedy actor during CACLA's training", fontsize=10)
    fig.tight_layout(rect=(0, 0.05 + 0.05 * rows, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("file", type=Path, help="a results file of lines with 'start' and 'curve'")
    p.add_argument("--bar", type=float, default=0.90, help="the overall success bar drawn (default: 0.90)")
    p.add_argument("--png", type=Path, help="write the figure here")
    args = p.parse_args(argv)
    try:
        groups = load(args.file)
        table = {start: means(runs) for start, runs in groups.items()}
    except (OSError, ValueError, KeyError) as exc:
        print(f"checkpoint_curves: error: {args.file}: {exc}", file=sys.stderr)
        return 2
    for start, m in table.items():
        print(f"{start} ({len(groups[start])} seeds): " + ", ".join(
            f"{c['commands']}: {c['overall']:.2f} ({c['point']:.2f}/{c['touch']:.2f}/{c['push']:.2f})" for c in m))
    if args.png:
        try:
            args.png.parent.mkdir(parents=True, exist_ok=True)
            plot(groups, args.bar, args.png)
        except OSError as exc:
            print(f"checkpoint_curves: error: cannot write {args.png}: {exc.strerror or exc}", file=sys.stderr)
            return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
