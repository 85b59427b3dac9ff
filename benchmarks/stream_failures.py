"""How the command stream fails, drawn from a sweep's run folders (their metrics.json only).

    python benchmarks/stream_failures.py runs/sweep10-stream --out docs/img/stream_failures.png

Three panels, pooled over the seeds: the failed commands by reason, success by
(action, slot) pair, and success by position in the chains of five.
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

from actionwords.lexicon import ACTIONS, SLOTS  # noqa: E402
from actionwords.plots import save_figure  # noqa: E402


def load(sweep: Path) -> list[dict]:
    runs = sorted(p for p in sweep.glob("seed*/metrics.json"))
    if not runs:
        raise ValueError(f"no seed*/metrics.json under {str(sweep)!r}")
    return [json.loads(p.read_text()) for p in runs]


def plot(metrics: list[dict], out: Path, title: str) -> dict:
    reasons: dict[str, int] = {}
    for m in metrics:
        for k, v in m["action"]["failures_by_reason"].items():
            reasons[k] = reasons.get(k, 0) + v
    n_cmds = sum(m["action"]["eval_episodes"] for m in metrics)
    pairs = np.array([[np.mean([m["action"]["by_pair"][f"{a} {s}"] for m in metrics]) for s in SLOTS]
                      for a in ACTIONS])
    pos = np.array([m["chains"]["by_position"] for m in metrics], dtype=float)
    fig, (ax1, ax2, ax3) = plt.subplots(1, 3, figsize=(16, 4.2), gridspec_kw={"width_ratios": [1.6, 1, 1]})
    fig.subplots_adjust(wspace=0.55)
    items = sorted(reasons.items(), key=lambda kv: kv[1])
    ax1.barh([k for k, _ in items], [v / n_cmds for _, v in items], color="#c0392b")
    ax1.set_xlabel(f"share of all {n_cmds} commands")
    ax1.set_title("why commands failed (judged at the window's end)", fontsize=10)
    im = ax2.imshow(pairs, vmin=0, vmax=1, cmap="RdYlGn")
    ax2.set_xticks(range(len(SLOTS)), SLOTS)
    ax2.set_yticks(range(len(ACTIONS)), ACTIONS)
    for i in range(len(ACTIONS)):
        for j in range(len(SLOTS)):
            ax2.text(j, i, f"{pairs[i, j]:.2f}", ha="center", va="center", fontsize=10)
    ax2.set_title("success by action and slot (mean over seeds)", fontsize=10)
    fig.colorbar(im, ax=ax2, fraction=0.046)
    x = np.arange(1, pos.shape[1] + 1)
    ax3.plot(x, pos.mean(axis=0), "o-", color="#333")
    ax3.fill_between(x, pos.min(axis=0), pos.max(axis=0), color="#999", alpha=0.3, label="range over seeds")
    ax3.set_ylim(0, 1)
    ax3.set_xticks(x)
    ax3.set_xlabel("position in the chain (1: from a random posture)")
    ax3.set_ylabel("success")
    ax3.set_title("success by position in chains of five", fontsize=10)
    ax3.legend(fontsize=8)
    fig.suptitle(title, fontsize=11)
    save_figure(fig, out)
    return {"reasons": {k: v / n_cmds for k, v in sorted(reasons.items(), key=lambda kv: -kv[1])},
            "by_pair": {f"{a} {s}": float(pairs[i, j]) for i, a in enumerate(ACTIONS) for j, s in enumerate(SLOTS)},
            "by_position": pos.mean(axis=0).tolist(), "n_seeds": len(metrics), "n_commands": n_cmds}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("sweep", type=Path)
    p.add_argument("--out", type=Path, default=Path("stream_failures.png"))
    args = p.parse_args(argv)
    try:
        metrics = load(args.sweep)
        summary = plot(metrics, args.out, f"command stream, {len(metrics)} seeds ({args.sweep.name})")
    except (ValueError, KeyError) as exc:
        print(f"stream_failures: error: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(summary, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
