"""One scripted push episode (60 random steps, fixed seeds): the fingertip, the three objects and the reward after
every step, as JSON. Run it under two MuJoCo versions and compare the outputs (docs/RESULTS.md, "MuJoCo 4.1.0")."""
import numpy as np, sys, json
from actionwords.world.env import ICubTableEnv, EnvConfig
from actionwords.lexicon import all_scenes
env = ICubTableEnv(EnvConfig()); scenes = all_scenes()
rng = np.random.default_rng(0)
obs, _ = env.reset(seed=1, options={"action": "push", "slot": "left", "scene": scenes[0]})
out = []
for t in range(60):
    a = np.clip(rng.normal(0, 0.6, 4) + np.array([0.3, 0.0, 0.2, -0.2]), -1, 1)
    obs, r, term, trunc, info = env.step(a)
    snap = env.snapshot()
    out.append(np.concatenate([snap.hand, snap.positions.ravel(), [r]]).tolist())
print(json.dumps(out))
