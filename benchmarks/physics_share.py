"""How much of a whole train is MuJoCo's physics: a default ``train`` in this process (``--jobs 1``), with a timer
around every ``mujoco.rollout`` call (the physics steps of every control step of every stage, learning and
evaluation alike).

    OMP_NUM_THREADS=1 python benchmarks/physics_share.py [--config FILE] [--seed N] [--quick] [--json]

Prints the train's wall and CPU seconds (the CPU clock of this process, its threads included), the number of
control steps (``rollout`` calls), the seconds inside them, and the stage times of ``timings.json``.  With
sleeping objects (``env.sleep``) the world steps ``mj_step`` one by one instead of calling ``rollout``, so such a
config is refused.  The run folder is written to a temporary folder and removed.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time


def measure(config_path: str | None = None, seed: int = 0, quick: bool = False) -> dict:
    from actionwords.config import load_config  # first: actionwords picks the offscreen GL before MuJoCo loads
    from actionwords.experiment.train import train_run

    import mujoco.rollout

    config = load_config(config_path, seed=seed, quick_budget=quick)
    if config.env.sleep:
        raise ValueError("a config with env.sleep steps mj_step one by one, not rollout; its physics is not timed here")
    calls, inside = 0, 0.0
    original = mujoco.rollout.Rollout.rollout

    def timed(self, *args, **kwargs):
        nonlocal calls, inside
        t = time.perf_counter()
        try:
            return original(self, *args, **kwargs)
        finally:
            inside += time.perf_counter() - t
            calls += 1

    mujoco.rollout.Rollout.rollout = timed
    try:
        with tempfile.TemporaryDirectory() as tmp:
            wall, cpu = time.perf_counter(), time.process_time()
            out = train_run(config, os.path.join(tmp, "run"), progress=False, jobs=1)
            wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
            with open(os.path.join(out, "timings.json"), encoding="utf-8") as f:
                stages = json.load(f)
    finally:
        mujoco.rollout.Rollout.rollout = original
    return {"config": config_path, "seed": seed, "quick": quick, "train_wall_s": wall, "train_cpu_s": cpu,
            "control_steps": calls, "rollout_s": inside, "rollout_share_of_cpu": inside / cpu,
            "stages_s": {k: v for k, v in stages.items() if k != "jobs"}}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--config", default=None)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--quick", action="store_true")
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    try:
        figures = measure(args.config, args.seed, args.quick)
    except (OSError, ValueError) as exc:
        print(f"physics_share: error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(figures, indent=2, sort_keys=True))
    else:
        print(f"train {figures['train_wall_s']:.1f} s wall, {figures['train_cpu_s']:.1f} s CPU; "
              f"{figures['control_steps']} control steps, {figures['rollout_s']:.1f} s inside mujoco.rollout "
              f"({100 * figures['rollout_share_of_cpu']:.0f} % of the CPU)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
