"""Success against the training budget, from sweeps at several budgets (their summary.json or run folders).

    python benchmarks/budget_curve.py 100=runs/budget100-stream 200=runs/sweep10-stream \\
        400=runs/budget400-stream 800=runs/budget800-stream --out docs/img/budget_curve.png

Each BUDGET=FOLDER names a sweep folder trained with that many commands per slot; the plot shows every
seed's overall success and per-action means, the table the mean over the seeds each folder holds.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from actionwords.lexicon import ACTIONS  # noqa: E402
from actionwords.plots import ACTION_COLORS, save_figure  # noqa: E402


def seeds(folder: Path) -> list[dict]:
    runs = [json.loads(p.read_text()) for p in sorted(folder.glob("seed*/metrics.json"))]
    if not runs:
        raise ValueError(f"no finished seed under {str(folder)!r}")
    return runs


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("points", nargs="+", metavar="BUDGET=FOLDER")
    p.add_argument("--out", type=Path, default=Path("budget_curve.png"))
    args = p.parse_args(argv)
    try:
        points = []
        for item in args.points:
            budget, sep, folder = item.partition("=")
            if not sep or not budget.isdigit():
                raise ValueError(f"{item!r} is not BUDGET=FOLDER")
            points.append((int(budget), seeds(Path(folder))))
    except ValueError as exc:
        print(f"budget_curve: error: {exc}", file=sys.stderr)
        return 2
    points.sort(key=lambda bp: bp[0])
    fig, ax = plt.subplots(figsize=(7, 4))
    print("| commands per slot | seeds | overall | " + " | ".join(ACTIONS) + " |")
    print("|---|---|---|" + "---|" * len(ACTIONS))
    for budget, runs in points:
        overall = [m["action"]["success_rate"] for m in runs]
        ax.scatter([budget] * len(overall), overall, color="#333", s=14, zorder=3)
        per = {a: float(np.mean([m["action"]["by_action"][a] for m in runs])) for a in ACTIONS}
        print(f"| {budget} | {len(runs)} | {np.mean(overall):.3f} | " + " | ".join(f"{per[a]:.3f}" for a in ACTIONS) + " |")
    xs = [b for b, _ in points]
    ax.plot(xs, [np.mean([m["action"]["success_rate"] for m in r]) for _, r in points], "k-", label="overall (mean)")
    for a in ACTIONS:
        ax.plot(xs, [np.mean([m["action"]["by_action"][a] for m in r]) for _, r in points], "--",
                color=ACTION_COLORS.get(a), label=a)
    ax.set_xscale("log", base=2)
    ax.set_xticks(xs, [str(x) for x in xs])
    ax.set_ylim(0, 1)
    ax.set_xlabel("training commands per slot (log scale)")
    ax.set_ylabel("success, judged at the window's end")
    ax.set_title("command stream: success against the training budget (dots: single seeds)", fontsize=10)
    ax.legend(fontsize=8)
    save_figure(fig, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
