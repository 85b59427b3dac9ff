"""Where a trained run's fingertip is, step by step, during one push or pull: relative to the target's centre and
its top, with the stage, the contacts and the change the arm carried out.

    python benchmarks/slide_trace.py runs/seed0 --verb pull --slot left --seed 1 [--every 3]

The command is given from a posture and scene drawn by ``--seed`` (``ICubTableEnv.reset``), the actor acts
greedily, and every ``--every``-th step prints one line; the last line is the window's verdict.  What
docs/RESULTS.md's "pull stuck on the far edge" reads: a fingertip level with the target's top and about 2 cm
beyond its centre, pressing down, is on the target, not behind it.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from actionwords.experiment.runs import load_run
from actionwords.world.env import ICubTableEnv


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("run_dir")
    p.add_argument("--verb", default="pull")
    p.add_argument("--slot", default="left")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--every", type=int, default=3)
    args = p.parse_args(argv)
    run = load_run(args.run_dir)
    cfg = run.model.config
    env = ICubTableEnv(cfg.env, vocab=cfg.vocabulary)
    obs, _ = env.reset(seed=args.seed, options={"action": args.verb, "slot": args.slot})
    w, target = env.world, env.goal.target
    print(f"{args.verb} the {w.shapes[target]} at {args.slot} (seed {args.seed}); cm: fingertip - target centre "
          "(x y z), fingertip above the top, target moved")
    info: dict = {}
    for k in range(cfg.env.episode_steps):
        obs, _, _, truncated, info = env.step(run.model.agent.act(obs))
        if (k + 1) % args.every == 0 or truncated:
            centre, hand = w.object_positions()[target], w.hand_position()
            top = float(w.object_top(w.shapes[target])[2])
            moved = float(np.linalg.norm(centre[:2] - env.goal.start[:2]))
            touched = [n for n, x in zip(w.shapes, env.snapshot().arm_contacts) if x]
            print(f"{k:2d} {info['stage']:5s} {np.round(100 * (hand - centre), 1)} {100 * (hand[2] - top):5.1f} "
                  f"{100 * moved:4.1f}  touch {int(obs[4])}  arm on {touched}  "
                  f"carried out {np.round(info['applied_action'], 2)}")
    print(info.get("reason") or "met")
    env.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
