import sys, json, numpy as np
from actionwords.cacla import CaclaAgent, run_episode, train, training_plan
from actionwords.config import Config, with_overrides
from actionwords.lexicon import all_scenes
from actionwords.seeding import component_rng
from actionwords.world.env import OBS_SIZE, ICubTableEnv
seed=int(sys.argv[1]); mult=int(sys.argv[2]); acts=[int(x) for x in sys.argv[3].split(',')]
extra={k:json.loads(v) for k,v in (a.split("=",1) for a in sys.argv[4:])}
cfg=with_overrides(Config(), {"seed":seed,"env.terminate_on_success":True,"env.episode_steps":60, **extra})
scenes=all_scenes(); env=ICubTableEnv(cfg.env)
agent=CaclaAgent(OBS_SIZE,4,cfg.cacla,component_rng(seed,"actor.init"))
plan=training_plan(cfg.cacla.episodes_per_slot*mult, component_rng(seed,"actor.plan"), combos=[(a,s) for a in acts for s in range(3)])
train(env,agent,plan,scenes,component_rng(seed,"actor.train"))
rng=component_rng(seed,"probe.eval"); out={}
for a in acts:
  for s in range(3):
    ok=[run_episode(env,agent,{"action":a,"slot":s,"scene":scenes[int(rng.integers(36))]},seed=int(rng.integers(2**31)))["success"] for _ in range(10)]
    out[f"{a}{s}"]=float(np.mean(ok))
print(json.dumps({"extra":extra,"seed":seed,"mult":mult,"acts":acts,"episodes":len(plan),"pairs":out,"mean":float(np.mean(list(out.values())))}))
