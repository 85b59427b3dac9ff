"""How often a posture drawn from the whole workspace lies in the rest region.

    python benchmarks/posture_regions.py --draws 1000 --seed 0

A stream's first command starts from a posture drawn by ``ICubTableEnv.sample_posture(rng, "workspace")``:
joint angles uniform over their ranges, kept when the fingertip lies in the workspace box over the table
and the arm is clear of everything.  The rest region is the part of it with the fingertip at most
``env.rest_max_x`` in front of the body.  Prints one JSON line: the share of draws in the rest region and
the fingertip's x (m) at the 10th, 50th and 90th percentiles.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from actionwords.config import Config
from actionwords.world.env import ICubTableEnv


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--draws", type=int, default=1000)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    if args.draws < 1:
        p.error("--draws must be >= 1")
    cfg = Config()
    env = ICubTableEnv(cfg.env)
    try:
        env.reset(seed=args.seed)
        rng = np.random.default_rng(args.seed)
        xs = []
        for _ in range(args.draws):
            env.sample_posture(rng, "workspace")
            xs.append(float(env.world.hand_position()[0]))
    finally:
        env.close()
    xs = np.array(xs)
    print(json.dumps({"draws": args.draws, "seed": args.seed, "rest_max_x": cfg.env.rest_max_x,
                      "rest_share": float(np.mean(xs <= cfg.env.rest_max_x)),
                      "hand_x_p10_p50_p90": [round(float(v), 3) for v in np.percentile(xs, [10, 50, 90])]}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
