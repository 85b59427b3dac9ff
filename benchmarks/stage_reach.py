"""Can the arm reach the points its staged goals lead through?  For every verb, slot and shape of a config's
world: each stage's point and the verb's own goal, and how near the fingertip comes to it with the arm clear of
the table (the search of the reachability check made at load time, ``world.reach``).

    python benchmarks/stage_reach.py --config configs/scaled.toml [--verbs push pull] [--all]

One line per (verb, stage) and slot: the farthest miss over the shapes, in cm, and the shape it belongs to; a
miss above the check's tolerance (1.5 cm) is marked "OUT OF REACH".  ``--all`` prints every shape.  For push
and pull a last row, "slid", is the goal carried along the slide's line as far as the target must slide
(``reward.push_min_displacement``): a slot whose "slid" point is out of reach cannot be pushed or pulled far
enough by this arm (the five-slot world's right slot, for push).  A stage
whose point is out of reach is never reached: it ends by waiting (``reward.stage_patience``), the fingertip
pressing towards the point wherever the arm stops, or, with ``reward.stage_still``, once the arm has stalled.
What docs/RESULTS.md found of pull's low stage at the scaled world's left slot.

Every command starts from the posture ``ICubTableEnv.reset(seed=0)`` draws. The points of "over", "behind", "low"
and the goal depend only on the target; "rise" (and whether "over" is asked for at all) depends on where the
fingertip starts, so its row speaks for that one start.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from actionwords.config import load_config
from actionwords.tasks.base import STAGE_KINDS, get_task
from actionwords.tasks.push import Slide
from actionwords.world.env import ICubTableEnv
from actionwords.world.reach import TOLERANCE, Reacher


def stage_points(env: ICubTableEnv, verb: str, slot: int, scene) -> list[tuple[str, object]]:
    """(stage name, point) of the command (verb, slot) in ``scene``, the verb's own goal next, and for a slide
    the goal's point carried ``push_min_displacement`` along the slide's line ("slid"): where the fingertip must
    get to for the target to have slid far enough."""
    env.reset(seed=0, options={"scene": scene, "action": verb, "slot": slot})
    goal = env.goal
    out = []
    if goal.stages is not None:
        out = [(STAGE_KINDS[k], p) for k, p in zip(goal.stages.kinds, goal.stages.points)]
    out.append(("goal", goal.point))
    task, reward = get_task(verb), env.config.reward
    if isinstance(task, Slide):
        slid = np.array(goal.point, dtype=float)
        slid[:2] += reward.push_min_displacement * task.direction(goal, reward)
        out.append(("slid", slid))
    return out


def reach_table(config, verbs: list[str] | None = None) -> list[tuple[str, str, str, str, float]]:
    """(verb, stage, slot, shape, miss in m) for every stage point and verb goal of ``config``'s world, a row for
    each shape in each slot; the stages in the order the fingertip passes them."""
    vocab = config.vocabulary
    verbs = list(vocab.actions) if verbs is None else verbs
    unknown = [v for v in verbs if v not in vocab.actions]
    if unknown:
        raise ValueError(f"unknown verb {unknown[0]!r}; the world's verbs: {', '.join(vocab.actions)}")
    env = ICubTableEnv(config.env, vocab=vocab)
    reacher = Reacher(config.world.layout())
    where: dict[tuple[int, str], object] = {}  # a scene with each shape in each slot
    for i in range(vocab.n_scenes):
        scene = vocab.scene_at(i)
        for slot, shape in enumerate(scene.shapes):
            where.setdefault((slot, shape), scene)
        if len(where) == vocab.n_slots * len(vocab.shapes):
            break
    rows = []
    try:
        for verb in verbs:
            for (slot, shape), scene in sorted(where.items(), key=lambda kv: (kv[0][0], kv[0][1])):
                for name, point in stage_points(env, verb, slot, scene):
                    rows.append((verb, name, vocab.slots[slot], shape, reacher.nearest(point)[0]))
    finally:
        env.close()
    return rows


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--config", default=None)
    p.add_argument("--verbs", nargs="*", default=None, help="the verbs to check (default: all of the world's)")
    p.add_argument("--all", action="store_true", help="a line for every shape, not only the farthest miss")
    args = p.parse_args(argv)
    try:
        rows = reach_table(load_config(args.config), args.verbs)
    except ValueError as exc:
        p.error(str(exc))
    worst: dict[tuple[str, str, str], tuple[float, str]] = {}
    for verb, stage, slot, shape, miss in rows:
        key = (verb, stage, slot)
        if args.all or miss > worst.get(key, (-1.0, ""))[0]:
            worst[key] = (miss, shape)
        if args.all:
            print(f"{verb:6s} {stage:7s} {slot:9s} {100 * miss:8.1f}  {shape}{_flag(miss)}")
    if not args.all:
        print(f"{'verb':6s} {'stage':7s} {'slot':9s} {'miss cm':>8s}  shape")
        for (verb, stage, slot), (miss, shape) in worst.items():
            print(f"{verb:6s} {stage:7s} {slot:9s} {100 * miss:8.1f}  {shape}{_flag(miss)}")
    return 0


def _flag(miss: float) -> str:
    return "  OUT OF REACH" if miss > TOLERANCE else ""


if __name__ == "__main__":
    sys.exit(main())
