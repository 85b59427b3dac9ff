"""Does the reward the learner climbs prefer the scripted arm to the learned actor, from the actor's own states?

    python benchmarks/return_compare.py --seed 0 [--per-pair 10] [KEY=VALUE ...]

Trains the probe's CACLA actor (``stream_probe.train_agent``: the default plan as a stream, true targets), then
gives it ``--per-pair`` commands of each (verb, slot) pair from random workspace postures and lets it act greedily
through each window.  At steps 0, 15, 30 and 45 of a window a twin of the env (``stream_probe.sync_twin``) takes
over from the actor's state with the scripted arm of ``stream_ceiling.py`` (a measuring stick no learner sees,
planning afresh from there) to the window's end.  From each such state it compares the two futures in the terms
the learner optimises, the discounted return (the config's gamma), and in the window's own terms, the sum of the
rewards and the verdict at the window's end.  If the script's futures succeed where the actor's fail but earn no
more discounted return, the reward at the learner's horizon does not prefer the behaviour that meets the bars.
Prints one JSON line: the shares of states where the script's future earns more, overall, by verb, and among the
states where it succeeds and the actor fails, with the mean differences.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from stream_ceiling import ScriptedArm  # this folder
from stream_probe import make_twin, parse_overrides, sync_twin, train_agent

from actionwords.analysis.stats import ALL_COMBOS
from actionwords.seeding import component_rng

TAKEOVER_STEPS = (0, 15, 30, 45)


def script_future(twin, env, gamma: float) -> tuple[float, float, bool]:
    """From ``env``'s state, the scripted arm in ``twin`` to the window's end: (discounted return, sum of the
    rewards, the verdict at the end)."""
    sync_twin(twin, env)
    script, obs = ScriptedArm(twin), twin._obs.copy()
    discounted, total = 0.0, 0.0
    for k in range(twin.config.episode_steps - twin.steps):
        obs, r, _, _, _ = twin.step(script.act(obs))
        discounted += gamma ** k * r
        total += r
    return discounted, total, bool(twin.judge(twin.snapshot()).success)


def compare(seed: int, per_pair: int, overrides: dict) -> dict:
    cfg, env, agent, train_s = train_agent(seed, overrides)
    twin = make_twin(env)
    gamma, window = cfg.cacla.gamma, cfg.env.episode_steps
    rng = component_rng(seed, "return_compare")
    rows = []
    for a, s in [c for c in ALL_COMBOS for _ in range(per_pair)]:
        obs, _ = env.reset(seed=int(rng.integers(2**31)), options={"action": a, "slot": s, "arm": "workspace"})
        rewards, takeovers, info = [], {}, {}
        for t in range(window):
            if t in TAKEOVER_STEPS:
                takeovers[t] = script_future(twin, env, gamma)
            obs, r, _, _, info = env.step(agent.act(obs))
            rewards.append(r)
        for t, (discounted, total, ok) in takeovers.items():
            rest = rewards[t:]
            rows.append({"verb": env.vocab.actions[a], "step": t, "script_success": ok,
                         "actor_success": bool(info["window_success"]),
                         "discounted": discounted - sum(gamma ** j * r for j, r in enumerate(rest)),
                         "total": total - sum(rest)})
    env.close()
    twin.close()
    return {"seed": seed, "train_s": round(train_s, 1), "gamma": gamma, "states": len(rows), **summary(rows)}


def summary(rows: list[dict]) -> dict:
    """Shares of states where the script's future earns more (discounted, total) and mean differences (script less
    actor): all states, by verb, and where the script succeeds and the actor fails."""
    def part(rs):
        if not rs:
            return {"states": 0}
        d, t = np.array([r["discounted"] for r in rs]), np.array([r["total"] for r in rs])
        return {"states": len(rs), "script_more_discounted": round(float(np.mean(d > 0)), 3),
                "mean_discounted_gain": round(float(d.mean()), 2), "script_more_total": round(float(np.mean(t > 0)), 3),
                "mean_total_gain": round(float(t.mean()), 1)}

    verbs = sorted({r["verb"] for r in rows})
    return {"script_success": round(float(np.mean([r["script_success"] for r in rows])), 3),
            "actor_success": round(float(np.mean([r["actor_success"] for r in rows])), 3),
            "all": part(rows), "by_verb": {v: part([r for r in rows if r["verb"] == v]) for v in verbs},
            "script_wins_actor_fails": part([r for r in rows if r["script_success"] and not r["actor_success"]]),
            "both_succeed": part([r for r in rows if r["script_success"] and r["actor_success"]])}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--per-pair", type=int, default=10, help="commands per (verb, slot) pair (default 10)")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE", help="config overrides, as for stream_probe.py")
    args = p.parse_args(argv)
    if args.per_pair < 1:
        p.error("--per-pair must be >= 1")
    overrides = parse_overrides(p, args.overrides)
    t0 = time.time()
    try:
        out = compare(args.seed, args.per_pair, overrides)
    except ValueError as exc:
        print(f"return_compare: error: {exc}", file=sys.stderr)
        return 2
    print(json.dumps({**out, "seconds": round(time.time() - t0, 1), "over": overrides}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
