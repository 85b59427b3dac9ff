import sys, numpy as np
from actionwords.cacla import CaclaAgent, train, training_plan
from actionwords.config import Config, with_overrides
from actionwords.lexicon import all_scenes
from actionwords.seeding import component_rng
from actionwords.world.env import OBS_SIZE, ICubTableEnv
seed=int(sys.argv[1]); config = with_overrides(Config(), {"seed": seed}); scenes = all_scenes()
env = ICubTableEnv(config.env); agent = CaclaAgent(OBS_SIZE, 4, config.cacla, component_rng(seed, "actor.init"))
plan = training_plan(config.cacla.episodes_per_slot, component_rng(seed, "actor.plan"), n_scenes=len(scenes),
                     combos=[(a, s) for a in range(3) for s in range(3)], shares=config.cacla.action_shares)
log=[]
orig=agent.update
def upd(obs, action, reward, next_obs, terminated):
    d,n=orig(obs, action, reward, next_obs, terminated); log.append((int(np.argmax(obs[5:8])), int(np.argmax(obs[8:11])), d, n, reward)); return d,n
agent.update=upd
train(env, agent, plan, scenes, component_rng(seed, "actor.train"))
L=np.array(log); N=len(L)
for part,sl in (("first third",slice(0,N//3)),("last third",slice(2*N//3,N))):
    for a in range(3):
        m=L[sl][L[sl][:,0]==a]
        print(part, "action",a,"steps",len(m),"td std %.3f"%m[:,2].std(),"pos frac %.2f"%(m[:,2]>0).mean(),"mean n_upd %.2f"%m[:,3].mean(), "reward mean %.2f std %.2f"%(m[:,4].mean(), m[:,4].std()))
print("final sqrt var", np.sqrt(agent.var))
