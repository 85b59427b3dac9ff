"""The localizer alone over many seeds on a config's data set: mean, sd, range, errors by kind.

    python benchmarks/localizer_seeds.py [--seeds 10] [--first-seed 0] [--config FILE] [KEY=VALUE ...]

The data set, the split and the localizer are those of ``actionwords train`` with the same config (its scenes,
``experiment.n_train``, ``[vision]``, ``[localizer]``) and the same random streams (``localizer.split``,
``localizer.init``, ``localizer.train``), so seed N here is seed N of a run.  Each ``KEY=VALUE`` (VALUE in
JSON) overrides the config, e.g. ``world.max_scenes=360 localizer.epochs=100``; for the paper's table with the
stretch off: ``vision.normalize='"none"' localizer.learning_rate=2.0``.  The data set is rendered once per seed
when the seed draws the scenes (``world.max_scenes``), once in all otherwise.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from actionwords import dataset
from actionwords.config import Config, load_config, with_overrides
from actionwords.localizer import TargetLocalizer, error_breakdown
from actionwords.seeding import component_rng


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--config", help="config file (default: the default config)")
    ap.add_argument("overrides", nargs="*", metavar="KEY=VALUE")
    args = ap.parse_args(argv)
    if args.seeds < 1 or args.first_seed < 0:
        ap.error("--seeds must be >= 1 and --first-seed >= 0")
    try:
        base = load_config(args.config) if args.config else Config()
        overrides = {}
        for kv in args.overrides:
            key, sep, value = kv.partition("=")
            if not sep:
                raise ValueError(f"{kv!r} is not KEY=VALUE")
            overrides[key] = json.loads(value)
        base = with_overrides(base, overrides)
    except (ValueError, json.JSONDecodeError) as exc:
        print(f"localizer_seeds: error: {exc}", file=sys.stderr)
        return 2
    rows, data, scenes_key = [], None, None
    for seed in range(args.first_seed, args.first_seed + args.seeds):
        try:
            cfg = with_overrides(base, {"seed": seed})
        except ValueError as exc:
            print(f"localizer_seeds: error: {exc}", file=sys.stderr)
            return 2
        scenes = cfg.scenes()
        if scenes != scenes_key:
            t = time.perf_counter()
            data = dataset.build(cfg.vision, scenes=scenes)
            print(f"data set: {len(scenes)} scenes, {len(data.X)} inputs ({time.perf_counter() - t:.1f} s)")
            scenes_key = scenes
        train, test = data.split(component_rng(seed, "localizer.split"), n_train=cfg.experiment.n_train)
        vocab = cfg.vocabulary
        model = TargetLocalizer(dataset.input_size(vocab), vocab.n_slots, cfg.localizer,
                                component_rng(seed, "localizer.init"))
        t = time.perf_counter()
        model.fit(data.X[train], data.Y[train], component_rng(seed, "localizer.train"))
        seconds = time.perf_counter() - t
        b = error_breakdown(model, data.X[test], data.Y[test], data.word_index[test], data.slot[test], vocab=vocab)
        rows.append((model.accuracy(data.X[train], data.Y[train]), b["accuracy"],
                     b["by_kind"]["color"]["accuracy"], b["by_kind"]["shape"]["accuracy"], seconds))
        print(f"seed {seed}: train {rows[-1][0]:.3f}  test {rows[-1][1]:.3f}  "
              f"colour words {rows[-1][2]:.3f}  shape words {rows[-1][3]:.3f}  ({seconds:.1f} s)")
    r = np.array(rows)
    sd = r[:, 1].std(ddof=1) if len(r) > 1 else 0.0
    print(f"test accuracy over {len(r)} seeds: mean {r[:, 1].mean():.3f}  sd {sd:.3f}  "
          f"range {r[:, 1].min():.3f}-{r[:, 1].max():.3f}  (paper: ~0.95); "
          f"colour words {r[:, 2].mean():.3f}, shape words {r[:, 3].mean():.3f}; overrides {overrides}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
