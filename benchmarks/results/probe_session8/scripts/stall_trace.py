"""stall_trace.py ACTOR_DIR PER_PAIR: the failed greedy pushes of a probe actor, one line each (the trace behind
docs/cacla.md's "held by the table"): displacement, when it last grew by a millimetre in one step, where the hand
ended relative to the target, the touch sensor, arm and hand contact with the target, and the last step's reward
terms. ACTOR_DIR/seed<S> is written by ``SAVE_DIR=ACTOR_DIR python probe.py base S 20``; PER_PAIR must match."""
import json, sys, numpy as np
from pathlib import Path
sys.path.insert(0, str(Path(__file__).resolve().parents[3]))  # benchmarks/, for cacla_probe
from cacla_probe import greedy, probe_episodes  # noqa: E402
from actionwords.cacla import CaclaAgent
from actionwords.config import Config, with_overrides
from actionwords.lexicon import all_scenes, SLOTS
from actionwords.world.env import ICubTableEnv
d = sys.argv[1]; seed = int(d.rstrip("/").split("seed")[-1]); per = int(sys.argv[2])
config = with_overrides(Config(), {"seed": seed}); scenes = all_scenes(); env = ICubTableEnv(config.env)
agent = CaclaAgent.load(d + "/actor_critic.npz")
for a, s, si, es in probe_episodes(seed, range(3), per, len(scenes)):
    scene = scenes[si]
    if a != 2: continue
    obs, info = env.reset(seed=es, options={"action": a, "slot": s, "scene": scene})
    t = env.goal.target; start = env.snapshot().positions[t].copy()
    disp = []; last_inc = 0; prev = 0.0
    for k in range(60):
        act = agent.act(obs)
        obs, r, term, trunc, info = env.step(act)
        dd = info["target_displacement"]; disp.append(dd)
        if dd > prev + 0.001: last_inc = k + 1
        prev = max(prev, dd)
        if term or trunc: break
    if info["is_success"]: continue
    snap = env.snapshot(); rel = (snap.hand - snap.positions[t]) * 100; mv = (snap.positions[t] - start) * 100
    others = np.max(np.delete(snap.displacement, t)) * 100
    print(f"{SLOTS[s]:6s} {env.world.shape_in_slot(s):8s} steps {k+1} disp {dd*100:4.1f}cm (max {max(disp)*100:4.1f}) last_inc@{last_inc:2d} "
          f"move xy ({mv[0]:+.1f},{mv[1]:+.1f}) hand-rel ({rel[0]:+.1f},{rel[1]:+.1f},{rel[2]:+.1f}) others {others:.1f} "
          f"joints {np.round(obs[:4], 2)} act {np.round(act, 2)} touch {obs[4]:.0f} armT {snap.arm_contacts[t]:d} handT {snap.hand_contacts[t]:d} r={r:.2f} " + " ".join(f"{k[7:]}={v:.2f}" for k, v in info.items() if k.startswith("reward_") and abs(v) > 1e-3))
