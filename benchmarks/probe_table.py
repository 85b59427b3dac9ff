"""Probe tables (as in docs/action.md) from a ``probe.jsonl`` (one ``cacla_probe.py`` run per line, with a ``name``).

    python benchmarks/probe_table.py PROBES.jsonl --baseline CVARa

One row per name, in the file's order: seeds, overall success (mean ± sd over seeds, ddof 0, as the
probe tables have always used), point / touch / push, push left / middle / right, and, with
``--baseline``, the mean paired difference of the overall success against that name on the same seeds
with the seeds better and worse.
"""

from __future__ import annotations

import argparse
import collections
import json
import sys

import numpy as np

from actionwords.lexicon import ACTIONS, SLOTS


def rows(lines: list[dict], baseline: str | None = None) -> list[dict]:
    by_name: dict[str, list[dict]] = collections.OrderedDict()
    for d in lines:
        by_name.setdefault(d["name"], []).append(d)
    if baseline is not None and baseline not in by_name:
        raise ValueError(f"no runs named {baseline!r}")
    base = {d["seed"]: d["overall"] for d in by_name.get(baseline, [])}
    out = []
    for name, rs in by_name.items():
        overall = np.array([r["overall"] for r in rs])
        row = {"name": name, "seeds": len(rs), "overall": float(overall.mean()), "sd": float(overall.std()),
               "by_action": {a: float(np.mean([r["by_action"][a] for r in rs])) for a in ACTIONS},
               "push": {s: float(np.mean([r["by_pair"][f"push {s}"] for r in rs])) for s in SLOTS}}
        if baseline is not None and name != baseline:
            d = np.array([r["overall"] - base[r["seed"]] for r in rs if r["seed"] in base])
            row["vs_baseline"] = {"mean": float(d.mean()), "better": int((d > 0).sum()), "worse": int((d < 0).sum())}
        out.append(row)
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("file", help="a probe.jsonl")
    p.add_argument("--baseline", help="the name the others are compared with, seed by seed")
    args = p.parse_args(argv)
    try:
        with open(args.file) as fh:
            table = rows([json.loads(line) for line in fh if line.strip()], args.baseline)
    except (OSError, ValueError, KeyError) as exc:
        print(f"error: {args.file}: {exc}", file=sys.stderr)
        return 2
    print("| name | seeds | overall | point | touch | push | push left / middle / right | vs baseline (seeds +/−) |")
    print("|---|---|---|---|---|---|---|---|")
    for r in table:
        a, s = r["by_action"], r["push"]
        vs = r.get("vs_baseline")
        vs = f"{vs['mean']:+.3f} ({vs['better']}/{vs['worse']})" if vs else ""
        print(f"| {r['name']} | {r['seeds']} | {r['overall']:.3f} ± {r['sd']:.3f} | {a['point']:.2f} | {a['touch']:.2f} "
              f"| {a['push']:.2f} | {s['left']:.2f} / {s['middle']:.2f} / {s['right']:.2f} | {vs} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
