"""The localizer over many seeds on the real data set (issue 3's table): mean, sd, range, errors by kind.

    python benchmarks/localizer_seeds.py [--seeds 10] [--first-seed 0] [--normalize max|none] [--learning-rate ETA]

Uses the same random streams as ``actionwords train`` (``localizer.split``,
``localizer.init``, ``localizer.train``), so seed N here is seed N of a run.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from actionwords import dataset
from actionwords.localizer import LocalizerConfig, TargetLocalizer, error_breakdown
from actionwords.seeding import component_rng
from actionwords.vision import VisionConfig


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--normalize", choices=("max", "none"), default=VisionConfig().normalize)
    ap.add_argument("--learning-rate", type=float, default=LocalizerConfig().learning_rate)
    args = ap.parse_args()
    data = dataset.build(VisionConfig(normalize=args.normalize))
    rows = []
    for seed in range(args.first_seed, args.first_seed + args.seeds):
        train, test = data.split(component_rng(seed, "localizer.split"))
        config = LocalizerConfig(learning_rate=args.learning_rate)
        model = TargetLocalizer(data.X.shape[1], 3, config, component_rng(seed, "localizer.init"))
        t = time.perf_counter()
        model.fit(data.X[train], data.Y[train], component_rng(seed, "localizer.train"))
        seconds = time.perf_counter() - t
        b = error_breakdown(model, data.X[test], data.Y[test], data.word_index[test], data.slot[test])
        rows.append((model.accuracy(data.X[train], data.Y[train]), b["accuracy"],
                     b["by_kind"]["color"]["accuracy"], b["by_kind"]["shape"]["accuracy"], seconds))
        print(f"seed {seed}: train {rows[-1][0]:.3f}  test {rows[-1][1]:.3f}  "
              f"colour words {rows[-1][2]:.3f}  shape words {rows[-1][3]:.3f}  ({seconds:.1f} s)")
    r = np.array(rows)
    print(f"test accuracy over {args.seeds} seeds: mean {r[:, 1].mean():.3f}  sd {r[:, 1].std(ddof=1):.3f}  "
          f"range {r[:, 1].min():.3f}-{r[:, 1].max():.3f}  (paper: ~0.95); "
          f"colour words {r[:, 2].mean():.3f}, shape words {r[:, 3].mean():.3f}; normalize={args.normalize}, "
          f"learning rate {args.learning_rate}")


if __name__ == "__main__":
    main()
