"""Train one CACLA actor with the true target slot and say how each action fails.

The tuning tool behind the tables in docs/action.md: one seed, any config
overrides, greedy evaluation on fresh postures, and for every failed episode
the reason the success test gave (docs/action.md, "Success")::

    python benchmarks/cacla_probe.py --seed 0 --set cacla.gamma=0.9 --set env.action_base=target

Prints one JSON line: success by action, slot and pair, and the failure
reasons per action.  The actor sees the true target slot (no localizer).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter

import numpy as np

from actionwords.analysis.stats import summarize
from actionwords.cacla import CaclaAgent, run_episode, train, training_plan
from actionwords.config import Config, with_overrides
from actionwords.lexicon import ACTIONS, N_SLOTS, SHAPES, all_scenes
from actionwords.seeding import component_rng
from actionwords.world.env import N_JOINTS, ICubTableEnv


def parse_value(text: str):
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def failure_reason(env) -> str:
    """Why the episode that just ended failed (the first unmet condition of its success test)."""
    snap = env.snapshot()
    goal, mem, rc = env.goal, env.memory, env.config.reward
    t = goal.target
    others = np.arange(len(SHAPES)) != t
    if goal.action == "point":
        if mem.ever_touched.any():
            return "touched an object"
        return "too far from the spot"
    if goal.action == "touch":
        if mem.ever_touched[others].any() or (snap.displacement[others] > rc.touch_other_max_displacement).any():
            return "touched/moved another object"
        if snap.displacement[t] >= rc.touch_max_displacement:
            return "moved the target"
        if snap.arm_contacts[t] and not snap.hand_contacts[t]:
            return "arm (not hand) on target"
        return "not in contact at the end"
    if snap.fallen.any():
        return "something fell"
    if (snap.displacement[others] > rc.push_other_max_displacement).any():
        return "moved another object"
    d = snap.displacement[t]
    if d < 0.005:
        return "target not moved"
    return f"target moved {int(d * 100)}-{int(d * 100) + 1} cm"


def probe_episodes(seed: int, actions, per_pair: int, n_scenes: int) -> list[tuple[int, int, int, int]]:
    """The probe's greedy evaluation episodes, (action, slot, scene index, episode seed): per_pair of each
    pair of ``actions`` x slots, drawn from the seed's ``probe.eval`` stream, so the same on every call."""
    rng = component_rng(seed, "probe.eval")
    episodes = []
    for a in actions:
        for s in range(N_SLOTS):
            for _ in range(per_pair):
                episode_seed = int(rng.integers(2**31))
                episodes.append((a, s, int(rng.integers(n_scenes)), episode_seed))
    return episodes


def greedy(env, agent, episodes, scenes, after=None) -> list[dict]:
    """Run ``probe_episodes`` greedily; ``after(env, result)`` sees the world each episode left."""
    results = []
    for a, s, si, episode_seed in episodes:
        res = {**run_episode(env, agent, {"action": a, "slot": s, "scene": scenes[si]}, seed=episode_seed),
               "action": a, "slot": s}
        results.append(res)
        if after is not None:
            after(env, res)
    return results


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a dotted config override")
    p.add_argument("--per-pair", type=int, default=20, help="greedy evaluation episodes per action-slot pair")
    p.add_argument("--actions", default=",".join(ACTIONS),
                   help="comma-separated actions to train and test on (default all three), e.g. 'push'")
    p.add_argument("--save", default=None, help="also save the trained actor and critic here (.npz)")
    args = p.parse_args(argv)
    try:
        acts = [ACTIONS.index(a.strip()) for a in args.actions.split(",")]
    except ValueError:
        p.error(f"--actions must name some of {', '.join(ACTIONS)}, got {args.actions!r}")
    overrides = {"seed": args.seed}
    for item in args.set:
        key, _, value = item.partition("=")
        overrides[key] = parse_value(value)
    config = with_overrides(Config(), overrides)
    seed = config.seed
    scenes = all_scenes()
    env = ICubTableEnv(config.env)
    agent = CaclaAgent(env.observation_space.shape[0], N_JOINTS, config.cacla, component_rng(seed, "actor.init"))
    plan = training_plan(config.cacla.episodes_per_slot, component_rng(seed, "actor.plan"), n_scenes=len(scenes),
                         combos=[(a, s) for a in acts for s in range(N_SLOTS)], shares=config.cacla.action_shares)
    t0 = time.perf_counter()
    curve = train(env, agent, plan, scenes, component_rng(seed, "actor.train"))
    train_s = time.perf_counter() - t0
    if args.save:
        agent.save(args.save)
    reasons = {a: Counter() for a in ACTIONS}
    shapes = {a: Counter() for a in ACTIONS}

    episodes = probe_episodes(seed, acts, args.per_pair, len(scenes))

    def explain(on_env, res) -> None:
        if not res["success"]:
            reasons[ACTIONS[res["action"]]][failure_reason(on_env)] += 1
            shapes[ACTIONS[res["action"]]][on_env.world.shape_in_slot(res["slot"])] += 1

    results = greedy(env, agent, episodes, scenes, after=explain)
    summary = summarize(results)
    held = None
    if config.env.terminate_on_success:  # the same episodes again, run to the time limit
        held = summarize(greedy(ICubTableEnv(with_overrides(config, {"env.terminate_on_success": False}).env),
                                agent, episodes, scenes))
    out = {
        "seed": seed,
        "overrides": {k: v for k, v in overrides.items() if k != "seed"},
        "overall": summary["success_rate"],
        "by_action": summary["by_action"],
        "by_slot": summary["by_position"],
        "by_pair": summary["by_pair"],
        "failures": {a: dict(c.most_common()) for a, c in reasons.items()},
        "failed_shapes": {a: dict(c.most_common()) for a, c in shapes.items()},
        "held_to_end": None if held is None else {"overall": held["success_rate"], "by_action": held["by_action"]},
        "mean_steps": float(np.mean([r["steps"] for r in results])),
        "train_success_last_100": float(np.mean([r["success"] for r in curve[-100:]])),
        "train_s": round(train_s, 1),
    }
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
