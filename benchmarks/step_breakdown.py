"""Where an environment step's time goes: the env's Python, ``TableWorld.step``'s Python, the contact sensors.

Four copies of the same trajectory (random actions from one posture, as ``actionwords bench`` steps them) are
timed in alternating blocks of ``--block`` steps, on the process's CPU clock, so a load change on a shared
machine falls on all four:

- ``env``: ``ICubTableEnv.step``;
- ``world``: ``TableWorld.step`` alone, replaying the joint targets the env sent (its ``mujoco.rollout`` call
  and the Python around it);
- ``sensed``: bare ``mj_step(nstep=frame_skip)`` on the world's own model, contact sensors included;
- ``bare``: bare ``mj_step(nstep=frame_skip)`` on the scene file's model, without the sensors (what
  ``actionwords bench``'s ``mujoco_us_per_env_step`` times).

The differences are the env's Python (env - world), the Python around the rollout (world - sensed) and the
sensors' cost (sensed - bare).  Every copy ends on the same joint angles (checked).

    nice python benchmarks/step_breakdown.py --steps 4000 --repeats 3
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import mujoco
import numpy as np

from actionwords.bench import replay_data
from actionwords.world.env import ICubTableEnv
from actionwords.world.physics import scene_xml_path


def breakdown(n_steps: int, block: int) -> dict:
    env, replay = ICubTableEnv(), ICubTableEnv()
    for e in (env, replay):
        e.reset(seed=0)
    world, frame_skip = replay.world, env.config.frame_skip
    sensed_m = world.model  # a second MjData of the world's own model, its contact sensors included
    bare_m = mujoco.MjModel.from_xml_path(scene_xml_path())
    datas = [replay_data(env.world, m) for m in (sensed_m, bare_m)]
    actions = np.random.default_rng(0).uniform(-1, 1, (n_steps, env.action_space.shape[0]))
    sent = np.empty((n_steps, env.world.model.nu))
    spent = dict.fromkeys(("env", "world", "sensed", "bare"), 0.0)
    clock = time.process_time
    for start in range(0, n_steps, block):
        steps = range(start, min(start + block, n_steps))
        t = clock()
        for i in steps:
            _, _, terminated, truncated, _ = env.step(actions[i])
            sent[i] = env.world.data.ctrl
            if terminated or truncated:
                env.steps = 0  # keep stepping the same episode
        spent["env"] += clock() - t
        t = clock()
        for i in steps:
            world.step(sent[i], frame_skip)
        spent["world"] += clock() - t
        for key, m, d in (("sensed", sensed_m, datas[0]), ("bare", bare_m, datas[1])):
            t = clock()
            for i in steps:
                d.ctrl[:] = sent[i]
                mujoco.mj_step(m, d, nstep=frame_skip)
            spent[key] += clock() - t
    qpos = env.world.data.qpos
    if not all(np.array_equal(qpos, q) for q in (world.data.qpos, datas[0].qpos, datas[1].qpos)):
        raise RuntimeError("a replay left the environment's trajectory")
    us = {k: v / n_steps * 1e6 for k, v in spent.items()}
    return {**{f"{k}_us": v for k, v in us.items()},
            "env_python_us": us["env"] - us["world"], "world_python_us": us["world"] - us["sensed"],
            "sensors_us": us["sensed"] - us["bare"]}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=4000, help="steps per repeat (default 4000)")
    p.add_argument("--block", type=int, default=50, help="steps per alternating block (default 50)")
    p.add_argument("--repeats", type=int, default=3, help="repeats; each figure is their median (default 3)")
    args = p.parse_args(argv)
    if min(args.steps, args.block, args.repeats) < 1:
        p.error("--steps, --block and --repeats must be >= 1")
    runs = [breakdown(args.steps, args.block) for _ in range(args.repeats)]
    out = {k: float(np.median([r[k] for r in runs])) for k in runs[0]}
    out["runs"] = runs
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
