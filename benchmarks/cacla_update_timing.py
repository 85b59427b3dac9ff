"""One CACLA+Var update and one exploration step of the default learner, in microseconds: the fastest of
``--repeats`` runs of ``--steps`` calls on fixed random observations (the fastest run is the one least disturbed
by the machine's other work, so two versions of the code compare on it).

    python benchmarks/cacla_update_timing.py --repeats 15 --steps 2000

Run it alternately with two checkouts (``PYTHONPATH=OTHER/src``) to compare them.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from actionwords.cacla import CaclaAgent
from actionwords.config import Config
from actionwords.seeding import component_rng
from actionwords.world.env_config import obs_size


def fastest_update_us(repeats: int, steps: int) -> float:
    cfg = Config()
    n_obs = obs_size(cfg.env, cfg.vocabulary)
    agent = CaclaAgent(n_obs, 4, cfg.cacla, component_rng(0, "bench.update"))
    rng = np.random.default_rng(0)
    obs, actions = rng.standard_normal((steps + 1, n_obs)), rng.uniform(-1, 1, (steps, 4))
    rewards = rng.standard_normal(steps)
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        for i in range(steps):
            agent.update(obs[i], actions[i], rewards[i], obs[i + 1], False)
            agent.explore(obs[i], rng)
        best = min(best, (time.perf_counter() - t) / steps * 1e6)
    return best


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repeats", type=int, default=15)
    p.add_argument("--steps", type=int, default=2000)
    args = p.parse_args(argv)
    if args.repeats < 1 or args.steps < 1:
        p.error("--repeats and --steps must be at least 1")
    print(f"{fastest_update_us(args.repeats, args.steps):.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
