"""probe.py VARIANT SEED [PER_PAIR] [key=value ...] (config overrides: a JSON value, or else a string): the eighth session's true-slot CACLA probe.

Trains and evaluates exactly as ``benchmarks/cacla_probe.py --seed SEED --per-pair PER_PAIR`` does (the same
streams, the same figures for VARIANT ``base``), with the knobs that were not kept patched in:

- VARIANT ``PA`` / ``PP``: CACLA+Var's running TD-error variance kept per action / per (action, slot)
  of the input, each starting at 1, instead of one for all;
- env ``LVOFF=x``: push's level term less ``push_progress_weight * x`` (x = 0.05: zero at the threshold);
- env ``NOLEVEL_STUCK=1``: no level term in a step in which push's stuck penalty is paid;
- env ``SIGMA_SCHED=exp|quad|sqrt``: the exploration width decays from ``sigma_start`` to ``sigma_end``
  exponentially / as (1 - t)^2 / as (1 - t)^0.5 over training, instead of linearly;
- ``SAVE_DIR=D``: also save the actor and critic to ``D/seed<SEED>/``.

Prints one JSON line.
"""
import json
import sys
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

variant = sys.argv[1]; seed = int(sys.argv[2]); per_pair = int(sys.argv[3]) if len(sys.argv) > 3 else 20
ov = {"seed": seed}
for kv in sys.argv[4:]:
    k, _, v = kv.partition("=")
    try:
        ov[k] = json.loads(v)
    except json.JSONDecodeError:
        ov[k] = v
config = with_overrides(Config(), ov)
scenes = all_scenes()
env = ICubTableEnv(config.env)
agent = CaclaAgent(OBS_SIZE, 4, config.cacla, component_rng(seed, "actor.init"))
plan = training_plan(config.cacla.episodes_per_slot, component_rng(seed, "actor.plan"), n_scenes=len(scenes),
                     combos=[(a, s) for a in range(3) for s in range(3)], shares=config.cacla.action_shares)
import os
import actionwords.world.env as _envmod
_orig_rt = _envmod.reward_terms
LVOFF = float(os.environ.get("LVOFF", "0"))
NOLEVEL_STUCK = os.environ.get("NOLEVEL_STUCK") == "1"
def _rt(snap, goal, cfg, *a, **k):
    terms = _orig_rt(snap, goal, cfg, *a, **k)
    if goal.action == "push" and "progress" in terms:
        if NOLEVEL_STUCK and terms.get("stuck", 0.0) < 0:
            terms["progress"] = 0.0
        terms["progress"] -= cfg.push_progress_weight * LVOFF
    return terms
_envmod.reward_terms = _rt
SIGMA_SCHED = os.environ.get("SIGMA_SCHED", "")
if SIGMA_SCHED:
    import actionwords.cacla as _cm
    _orig_run = _cm.run_episode
    c0 = config.cacla
    def _run(env_, agent_, options, rng=None, learn=False, seed=None, on_step=None):
        if learn:
            frac = (c0.sigma_start - agent_.sigma) / (c0.sigma_start - c0.sigma_end)
            if SIGMA_SCHED == "exp":
                agent_.sigma = c0.sigma_start * (c0.sigma_end / c0.sigma_start) ** frac
            elif SIGMA_SCHED == "quad":
                agent_.sigma = c0.sigma_end + (c0.sigma_start - c0.sigma_end) * (1 - frac) ** 2
            elif SIGMA_SCHED == "sqrt":
                agent_.sigma = c0.sigma_end + (c0.sigma_start - c0.sigma_end) * (1 - frac) ** 0.5
            else:
                raise SystemExit("bad SIGMA_SCHED")
        return _orig_run(env_, agent_, options, rng=rng, learn=learn, seed=seed, on_step=on_step)
    _cm.run_episode = _run
orig = agent.update
if variant in ("PA", "PP"):
    vars_ = {}
    def update(obs, action, reward, next_obs, terminated):
        key = int(np.argmax(obs[5:8])) if variant == "PA" else (int(np.argmax(obs[5:8])), int(np.argmax(obs[8:11])))
        agent.var = vars_.get(key, 1.0)
        out = orig(obs, action, reward, next_obs, terminated)
        vars_[key] = agent.var
        return out
    agent.update = update
elif variant != "base":
    raise SystemExit(f"unknown variant {variant}")
curve = train(env, agent, plan, scenes, component_rng(seed, "actor.train"))
if os.environ.get("SAVE_DIR"):
    d = os.path.join(os.environ["SAVE_DIR"], f"seed{seed}"); os.makedirs(d, exist_ok=True)
    agent.save(os.path.join(d, "actor_critic.npz")); open(os.path.join(d, "config.json"), "w").write(config.to_json())
results = greedy(env, agent, probe_episodes(seed, range(3), per_pair, len(scenes)), scenes)
sm = summarize(results)
print(json.dumps({"seed": seed, variant: {"overall": sm["success_rate"], "by_action": sm["by_action"],
                  "push_left": sm["by_pair"]["push left"], "by_pair": sm["by_pair"]}, "overrides": ov}))
