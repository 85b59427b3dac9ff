"""A control step of the world as one ``mujoco.rollout`` call against ``mj_step`` called one by one (the sensors
recorded after each), with sleeping islands off and on: the timing behind docs/PERFORMANCE.md's choice of the loop
for sleeping objects.

    python benchmarks/step_loop_timing.py --steps 3000 --repeats 4
    python benchmarks/step_loop_timing.py --env --steps 3000 --repeats 5   # whole env steps, on the CPU clock

The arm moves between random targets (a new one every 20 control steps, the same ones for both ways); the two
ways alternate, each in a fresh world from the same reset. Prints microseconds per control step, every repeat.
With ``--env`` each repeat times whole ``ICubTableEnv`` steps of the same random actions (one episode's step
count reset instead of the episode, as ``actionwords bench`` does) on the process's CPU clock.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np


def reset_env(sleep: bool, rollout: bool):
    """A default env (sleeping islands on or off) after a reset, its world stepping by one rollout a control step
    or by ``mj_step`` one by one (``TableWorld.step`` chooses by ``world.sleep``)."""
    from actionwords.world.env import ICubTableEnv
    from actionwords.world.env_config import EnvConfig

    env = ICubTableEnv(EnvConfig(sleep=sleep))
    env.reset(seed=0)
    env.world.sleep = not rollout
    return env


def time_env_steps(sleep: bool, rollout: bool, steps: int) -> float:
    env = reset_env(sleep, rollout)
    actions = np.random.default_rng(0).uniform(-1, 1, (steps, 4))
    t = time.process_time()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.steps = 0
    return (time.process_time() - t) / steps * 1e6


def time_steps(sleep: bool, rollout: bool, steps: int) -> float:
    world = reset_env(sleep, rollout).world
    rng = np.random.default_rng(1)
    start = world.arm_angles()
    targets = [np.clip(start + rng.uniform(-0.4, 0.4, 4), world.joint_low, world.joint_high) for _ in range(50)]
    t = time.perf_counter()
    for i in range(steps):
        world.step(targets[(i // 20) % 50], 8)
    return (time.perf_counter() - t) / steps * 1e6


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=3000)
    p.add_argument("--repeats", type=int, default=4)
    p.add_argument("--env", action="store_true", help="time whole env steps (CPU clock) instead of the world's")
    args = p.parse_args(argv)
    if args.steps < 1 or args.repeats < 1:
        print("step_loop_timing: error: --steps and --repeats must be >= 1", file=sys.stderr)
        return 2
    timer = time_env_steps if args.env else time_steps
    for sleep in (False, True):
        times: dict[str, list[float]] = {"rollout": [], "mj_step loop": []}
        for _ in range(args.repeats):
            times["rollout"].append(timer(sleep, True, args.steps))
            times["mj_step loop"].append(timer(sleep, False, args.steps))
        print(f"sleep {'on ' if sleep else 'off'}: " + "; ".join(
            f"{k} {', '.join(f'{x:.1f}' for x in v)} µs" for k, v in times.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
