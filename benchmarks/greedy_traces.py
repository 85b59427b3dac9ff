"""What a trained actor does, episode by episode: the traces behind docs/cacla.md's diagnoses.

For one run folder, one action and one slot, runs greedy episodes (true target
slot, scenes and initial postures drawn from ``--seed``) and prints one line
per episode:

- whether it succeeded, and in how many steps;
- the first step at which the arm touched the target (at any physics step of it);
- how far the target moved (cm) and in which direction (x: away from the
  robot, y: to the robot's left), and how far the other objects moved at most;
- where the fingertip ended, relative to the target's centre (cm);
- ``pinned``: the joints that end at a limit with the actor still pressing
  them further (scaled angle beyond 0.98 and the action of the same sign,
  above 0.1): a posture no exploration at the final width can leave;
- the hand's starting position (cm, world frame).

::

    python benchmarks/greedy_traces.py runs/sweep10-s5/seed0 --action push --slot left [-n 12] [--json]

Nothing here trains; it only reads ``config.json`` and ``actor_critic.npz``.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from actionwords.cacla import CaclaAgent
from actionwords.lexicon import ACTIONS, SHAPES, SLOTS, all_scenes
from actionwords.pipeline import load_run
from actionwords.world.env import ICubTableEnv

JOINTS = ("pitch", "roll", "yaw", "elbow")


def trace(env: ICubTableEnv, agent: CaclaAgent, action: int, slot: int, scene, seed: int) -> dict:
    obs, _ = env.reset(seed=seed, options={"action": action, "slot": slot, "scene": scene})
    hand_start = env.world.hand_position().copy()
    t = env.goal.target
    contact, steps, info = None, 0, {}
    while True:
        obs, _, terminated, truncated, info = env.step(agent.act(obs))
        steps += 1
        snap = env.snapshot()
        if contact is None and (snap.arm_contacts[t] or snap.arm_contacts_step[t]):  # a brush within the step counts
            contact = steps
        if terminated or truncated:
            break
    snap = env.snapshot()
    act = agent.act(obs)
    q = obs[:4]
    pinned = [JOINTS[j] for j in range(4) if abs(q[j]) > 0.98 and np.sign(q[j]) == np.sign(act[j]) and abs(act[j]) > 0.1]
    moved = snap.positions[t] - env.goal.start
    return {
        "success": bool(info["is_success"]), "steps": steps, "target": SHAPES[t], "first_contact": contact,
        "target_moved_cm": round(100 * float(snap.displacement[t]), 1),
        "direction_cm": [round(100 * float(moved[0]), 1), round(100 * float(moved[1]), 1)],
        "others_moved_cm": round(100 * float(np.delete(snap.displacement, t).max()), 1),
        "fell": bool(snap.fallen.any()),
        "hand_minus_target_cm": np.round(100 * (snap.hand - snap.positions[t]), 1).tolist(),
        "pinned": pinned,
        "hand_start_cm": np.round(100 * hand_start, 1).tolist(),
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run", help="a finished run folder")
    p.add_argument("--action", default="push", choices=ACTIONS)
    p.add_argument("--slot", default="left", choices=SLOTS)
    p.add_argument("-n", type=int, default=12, help="greedy episodes")
    p.add_argument("--seed", type=int, default=11, help="draws the scenes and initial postures")
    p.add_argument("--json", action="store_true", help="one JSON object per episode instead of a table")
    args = p.parse_args(argv)
    if args.n < 1:
        print(f"error: -n must be at least 1, got {args.n}", file=sys.stderr)
        return 2
    try:
        run = load_run(args.run)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    env = ICubTableEnv(run.config.env)
    agent = run.model.agent
    scenes = all_scenes()
    rng = np.random.default_rng(args.seed)
    a, s = ACTIONS.index(args.action), SLOTS.index(args.slot)
    rows = [trace(env, agent, a, s, scenes[int(rng.integers(len(scenes)))], int(rng.integers(2**31)))
            for _ in range(args.n)]
    for r in rows:
        if args.json:
            print(json.dumps(r))
        else:
            print(f"{'ok  ' if r['success'] else 'FAIL'} {r['target']:8s} steps {r['steps']:2d}  contact@{r['first_contact']!s:4s}"
                  f" moved {r['target_moved_cm']:5.1f} cm towards ({r['direction_cm'][0]:+.1f}, {r['direction_cm'][1]:+.1f})"
                  f"  others {r['others_moved_cm']:4.1f}{'  fell' if r['fell'] else ''}"
                  f"  hand-target ({', '.join(f'{v:+.1f}' for v in r['hand_minus_target_cm'])})"
                  f"  start ({', '.join(f'{v:.0f}' for v in r['hand_start_cm'])})"
                  f"{'  pinned: ' + ','.join(r['pinned']) if r['pinned'] else ''}")
    if not args.json:
        print(f"success {np.mean([r['success'] for r in rows]):.2f} over {len(rows)} episodes")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
