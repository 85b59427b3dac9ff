"""Greedy success of late checkpoints and of weight averages (true slot)."""
import copy, json, sys
from pathlib import Path
sys.path.insert(0, str(Path(__file__).resolve().parents[3]))  # benchmarks/, for cacla_probe
from cacla_probe import greedy, probe_episodes  # noqa: E402
import numpy as np
from actionwords.cacla import CaclaAgent, train, training_plan
from actionwords.config import Config, with_overrides
from actionwords.lexicon import all_scenes
from actionwords.pipeline import summarize
from actionwords.seeding import component_rng
from actionwords.world.env import OBS_SIZE, ICubTableEnv

seed = int(sys.argv[1]); per_pair = int(sys.argv[2]) if len(sys.argv) > 2 else 10
config = with_overrides(Config(), {"seed": seed})
scenes = all_scenes()
env = ICubTableEnv(config.env)
agent = CaclaAgent(OBS_SIZE, 4, config.cacla, component_rng(seed, "actor.init"))
plan = training_plan(config.cacla.episodes_per_slot, component_rng(seed, "actor.plan"), n_scenes=len(scenes),
                     combos=[(a, s) for a in range(3) for s in range(3)], shares=config.cacla.action_shares)
n = len(plan)
snaps = {}
avg = {}  # name -> (sum params, count)
emas = {0.9: None, 0.97: None}
def params(m): return {k: v.copy() for k, v in m.params().items()}
def progress(rec):
    ep = rec["episode"] + 1
    p = params(agent.actor)
    if ep % 50 == 0 and ep >= 400:
        snaps[f"ep{ep}"] = p
    for start in (450, 525):
        if ep > start:
            s, c = avg.get(start, (None, 0))
            s = {k: v.copy() for k, v in p.items()} if s is None else {k: s[k] + p[k] for k in p}
            avg[start] = (s, c + 1)
    for b in emas:
        e = emas[b]
        emas[b] = p if e is None else {k: b * e[k] + (1 - b) * p[k] for k in p}
train(env, agent, plan, scenes, component_rng(seed, "actor.train"), progress=progress)
variants = dict(snaps)
for start, (s, c) in avg.items():
    variants[f"avg{start}"] = {k: v / c for k, v in s.items()}
for b, e in emas.items():
    variants[f"ema{b}"] = e
final = params(agent.actor)
out = {"seed": seed}
for name, p in variants.items():
    for k, v in p.items():
        getattr(agent.actor, k)[...] = v
    results = greedy(env, agent, probe_episodes(seed, range(3), per_pair, len(scenes)), scenes)
    sm = summarize(results)
    out[name] = {"overall": sm["success_rate"], "by_action": sm["by_action"], "push_left": sm["by_pair"]["push left"]}
print(json.dumps(out))
