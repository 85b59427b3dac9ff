"""Every stream probe at a glance: each probe's success by seed against the default's and the bars.

    python benchmarks/probe_forest.py benchmarks/results/stream-probes.jsonl --png docs/img/probe_forest.png

Reads a results file of ``stream_probe.py`` lines (one per seed, each with ``probe``, ``seed``, ``overall`` and
the verbs' rates) and draws, per probe in the file's order, its seeds' success (dots) and their mean (a bar),
overall and for each verb, against the default learner's seeds (``--baseline``, a shaded band from its worst to
its best seed) and the success bar (``--bar``).  Probes whose description calls them a diagnostic (not a learner
of the package) are drawn in grey.  Prints the probes' means as a table, best first, and how many of the other
probes have their mean inside the baseline's band and above it.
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
    """The lines of ``path`` grouped by probe, in the file's order; a line that is not an object with a ``probe``
    and a rate in [0, 1] for each of ``PANELS`` is refused (``ValueError``), and so is a file without lines."""
    by_probe: collections.OrderedDict[str, list[dict]] = collections.OrderedDict()
    for n, d in read_json_lines(path):
        if not isinstance(d.get("probe"), str):
            raise ValueError(f"line {n} is not an object with a probe name")
        bad = [k for k in PANELS if not isinstance(d.get(k), (int, float)) or not 0 <= d[k] <= 1]
        if bad:
            raise ValueError(f"line {n} ({d['probe']}) has no rate in [0, 1] for {', '.join(bad)}")
        by_probe.setdefault(d["probe"], []).append(d)
    return by_probe


def summary(by_probe, baseline: str) -> dict:
    """Per probe: seeds, the mean of each panel, whether it is a diagnostic; and the baseline's band (min, max of
    its seeds' overall)."""
    if baseline not in by_probe:
        raise ValueError(f"no probe named {baseline!r}")
    band = [r["overall"] for r in by_probe[baseline]]
    rows = {name: {"seeds": len(rs), **{k: float(np.mean([r[k] for r in rs])) for k in PANELS},
                   "diagnostic": "diagnostic" in str(rs[0].get("variant", ""))}
            for name, rs in by_probe.items()}
    return {"band": (min(band), max(band)), "rows": rows}


def plot(by_probe, baseline: str, bar: float, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(by_probe)
    s = summary(by_probe, baseline)
    base = {k: [r[k] for r in by_probe[baseline]] for k in PANELS}
    fig, axes = plt.subplots(1, len(PANELS), figsize=(13, 0.13 * len(names) + 1.6), sharey=True)
    y = np.arange(len(names))[::-1]
    for ax, k in zip(axes, PANELS):
        ax.axvspan(min(base[k]), max(base[k]), color="tab:blue", alpha=0.15, lw=0,
                   label=f"{baseline}: its seeds' range")
        if k == "overall":
            ax.axvline(bar, color="tab:green", lw=1.2, label=f"the bar ({bar:.2f})")
        for yi, name in zip(y, names):
            rs = by_probe[name]
            colour = "0.55" if s["rows"][name]["diagnostic"] else "tab:red"
            ax.plot([r[k] for r in rs], [yi] * len(rs), ".", ms=3, color=colour, alpha=0.6)
            ax.plot([np.mean([r[k] for r in rs])], [yi], "|", ms=7, mew=2, color=colour)
        ax.set_xlim(-0.02, 1.0)
        ax.set_title(k if k == "overall" else f"{k} (the bar 0.85)")
        ax.grid(axis="x", alpha=0.3)
        ax.tick_params(axis="y", labelsize=6)
    axes[0].set_yticks(y)
    axes[0].set_yticklabels(names)
    axes[0].set_ylim(-1, len(names))
    axes[0].legend(loc="lower right", fontsize=7)
    fig.suptitle("Command stream, actor alone, true target: every probe's success by seed (dots) and mean (bar); "
                 "grey: diagnostics, not learners", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("file", type=Path, help="a results file of stream_probe.py lines")
    p.add_argument("--baseline", default="base2", help="the probe whose seeds' range is shaded (default: base2)")
    p.add_argument("--bar", type=float, default=0.90, help="the overall success bar drawn (default: 0.90)")
    p.add_argument("--png", type=Path, help="write the figure here")
    args = p.parse_args(argv)
    try:
        by_probe = load(args.file)
        s = summary(by_probe, args.baseline)
    except (OSError, ValueError) as exc:
        print(f"probe_forest: error: {args.file}: {exc}", file=sys.stderr)
        return 2
    lo, hi = s["band"]
    rows = sorted(s["rows"].items(), key=lambda kv: -kv[1]["overall"])
    others = [(name, r) for name, r in rows if name != args.baseline]
    print(f"| probe | seeds | overall | point | touch | push |\n|---|---|---|---|---|---|")
    for name, r in rows:
        print(f"| {name}{' (diagnostic)' if r['diagnostic'] else ''} | {r['seeds']} | {r['overall']:.3f} | "
              f"{r['point']:.2f} | {r['touch']:.2f} | {r['push']:.2f} |")
    inside = sum(lo <= r["overall"] <= hi for _, r in others)
    above = sum(r["overall"] > hi for _, r in others)
    print(f"\n{len(others)} probes besides {args.baseline}; means inside its range of seeds ({lo:.3f}-{hi:.3f}): "
          f"{inside}, above it: {above}, best mean {rows[0][1]['overall']:.3f} ({rows[0][0]})")
    if args.png:
        try:
            args.png.parent.mkdir(parents=True, exist_ok=True)
            plot(by_probe, args.baseline, args.bar, args.png)
        except OSError as exc:
            print(f"probe_forest: error: cannot write {args.png}: {exc.strerror or exc}", file=sys.stderr)
            return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
