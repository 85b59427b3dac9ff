"""Two measurements of the world behind the first-success push diagnosis (docs/action.md).

1. Where the starting postures put the hand: ``ICubTableEnv.sample_posture``
   (the real sampler, clearance rule included) for a starting-posture box, as
   percentiles of the fingertip's distance beyond the objects' row (x) and of
   its height above the table.
2. Whether each shape can be pushed: the hand driven (test-only IK from
   ``tests/helpers.py``; no learner sees it) from in front of the target
   straight through it, at three lateral offsets, and how far the target moved.

::

    python benchmarks/push_world.py [--postures 2000]

Prints one JSON object.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from baselines import BASELINE_ENV  # noqa: E402  (this folder)
from helpers import drive_through  # noqa: E402  (test-only IK)

from actionwords.lexicon import SHAPES, all_scenes  # noqa: E402
from actionwords.world.env import EnvConfig, ICubTableEnv  # noqa: E402

#: the older starting box the baselines still use, for comparison with today's default
OLD_BOX = (BASELINE_ENV["init_low_deg"], BASELINE_ENV["init_high_deg"])


def start_postures(config: EnvConfig, n: int, seed: int = 0) -> dict:
    env = ICubTableEnv(config)
    rng = np.random.default_rng(seed)
    scenes = all_scenes()
    w = env.world
    hands = []
    for _ in range(n):
        w.reset(scenes[int(rng.integers(len(scenes)))], env._init_low)
        w.pose_arm(env.sample_posture(rng))
        hands.append(w.hand_position())
    hands = np.array(hands)
    beyond = hands[:, 0] - w.slot_xy[:, 0].mean()
    above = hands[:, 2] - w.table_height
    pct = (5, 50, 95)
    return {"beyond_objects_cm": dict(zip(map(str, pct), np.round(100 * np.percentile(beyond, pct), 1).tolist())),
            "above_table_cm": dict(zip(map(str, pct), np.round(100 * np.percentile(above, pct), 1).tolist()))}


def scripted_pushes(slot: int = 0) -> dict:
    """Target displacement (cm) after the hand drives through it, per shape and lateral offset."""
    env = ICubTableEnv()
    out = {}
    for shape in SHAPES:
        others = [s for s in SHAPES if s != shape]
        order = [shape, *others] if slot == 0 else [others[0], shape, others[1]]
        scene = ", ".join(f"{c} {s}" for c, s in zip(("red", "green", "blue"), order))
        row = {}
        for dy in (-0.015, 0.0, 0.015):
            env.reset(seed=0, options={"scene": scene, "slot": slot, "action": "push"})
            t = env.goal.target
            c = env.world.start_positions[t]
            snap = drive_through(env, [c + np.array(p) for p in ([-0.08, dy, 0.06], [-0.08, dy, 0.0], [0.04, dy, 0.0])])
            row[f"{100 * dy:+.1f} cm"] = round(100 * float(snap.displacement[t]), 1)
        out[shape] = row
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--postures", type=int, default=2000, help="starting postures drawn per box")
    args = p.parse_args(argv)
    print(json.dumps({
        "start_postures": {"default": start_postures(EnvConfig(), args.postures),
                           "older_box": start_postures(EnvConfig(init_low_deg=OLD_BOX[0],
                                                                     init_high_deg=OLD_BOX[1]), args.postures)},
        "scripted_push_left_slot_cm": scripted_pushes(0),
    }, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
