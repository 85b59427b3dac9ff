"""``actionwords bench``: how fast the pieces are, measured in one run on one machine.

Figures (keys carry their units):

- ``env_steps_per_s``: Gymnasium steps of ``ICubTableEnv`` per second (zero actions, no rendering);
- ``mujoco_steps_per_env_step_s``: seconds of the bare ``mj_step`` calls one environment step makes
  (``frame_skip`` physics steps), timed on the same model from the same start, with targets from
  the same random actions (added to the start posture, so the arm visits similar states);
- ``env_overhead_ratio``: env step time / bare MuJoCo time (1.0 = no overhead);
- ``cacla_update_us`` / ``cacla_act_us``: one CACLA update / one greedy actor call, microseconds;
- ``train_steps_per_s``: environment steps per second while CACLA explores and learns;
- ``render_dataset_s``, ``localizer_train_s``, ``namer_fit_s``: the data set, 600 localizer epochs,
  one namer readout fit on 1000 episodes x 40 steps;
- with ``--train``: ``train_seconds`` and each stage's seconds of a default ``actionwords train``
  run in a child process, and ``peak_rss_mb`` of that process.
"""

from __future__ import annotations

import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np


def _timeit(fn, n: int) -> float:
    t = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t) / n


def bench_env(n_steps: int = 2000) -> dict:
    import mujoco

    from actionwords.world.env import ICubTableEnv

    env = ICubTableEnv()
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (n_steps, 4))
    env.reset(seed=0)
    state0 = env.world.data.qpos.copy(), env.world.data.ctrl.copy()

    t = time.perf_counter()
    for i in range(n_steps):
        _, _, terminated, truncated, _ = env.step(actions[i])
        if terminated or truncated:
            env.steps = 0  # keep stepping the same episode: reset cost is not a step
    env_s = (time.perf_counter() - t) / n_steps

    # the same number of bare physics steps, on the same model, from the same state
    m, d = env.world.model, env.world.data
    d.qpos[:], d.ctrl[:] = state0
    d.qvel[:] = 0
    mujoco.mj_forward(m, d)
    targets = env.world.arm_angles() + np.radians(env.config.max_joint_delta_deg) * actions
    t = time.perf_counter()
    for i in range(n_steps):
        d.ctrl[:] = targets[i]
        mujoco.mj_step(m, d, nstep=env.config.frame_skip)
    bare_s = (time.perf_counter() - t) / n_steps
    return {"env_steps_per_s": 1.0 / env_s, "env_step_us": env_s * 1e6,
            "mujoco_steps_per_env_step_s": bare_s, "mujoco_us_per_env_step": bare_s * 1e6,
            "env_overhead_ratio": env_s / bare_s, "frame_skip": env.config.frame_skip}


def bench_cacla(n: int = 5000, episodes: int = 20) -> dict:
    from actionwords.cacla import CaclaAgent, CaclaConfig, run_episode
    from actionwords.world.env import ICubTableEnv

    rng = np.random.default_rng(0)
    agent = CaclaAgent(11, 4, CaclaConfig(), rng)
    obs = rng.uniform(-1, 1, (n, 11))
    act = rng.uniform(-1, 1, (n, 4))
    i = iter(range(n))
    update_s = _timeit(lambda: (lambda k: agent.update(obs[k], act[k], -0.5, obs[(k + 1) % n], False))(next(i)), n - 1)
    act_s = _timeit(lambda: agent.act(obs[0]), n)
    env = ICubTableEnv()
    t = time.perf_counter()
    steps = 0
    for ep in range(episodes):
        steps += run_episode(env, agent, {}, rng=rng, learn=True, seed=ep)["steps"]
    return {"cacla_update_us": update_s * 1e6, "cacla_act_us": act_s * 1e6,
            "train_steps_per_s": steps / (time.perf_counter() - t)}


def bench_modules() -> dict:
    from actionwords import dataset
    from actionwords.lexicon import N_SENTENCE_UNITS
    from actionwords.localizer import LocalizerConfig, TargetLocalizer
    from actionwords.namer import ActionNamer, NamerConfig

    t = time.perf_counter()
    data = dataset.build()
    render_s = time.perf_counter() - t
    rng = np.random.default_rng(0)
    train, _ = data.split(rng)
    model = TargetLocalizer(data.X.shape[1], 3, LocalizerConfig(), rng)
    t = time.perf_counter()
    model.fit(data.X[train], data.Y[train], rng)
    loc_s = time.perf_counter() - t
    episodes = [rng.uniform(-1, 1, (40, 90)) for _ in range(1000)]
    targets = [np.eye(N_SENTENCE_UNITS)[k % N_SENTENCE_UNITS] for k in range(1000)]
    namer = ActionNamer(90, NamerConfig(), rng)
    t = time.perf_counter()
    namer.fit(episodes, targets)
    namer_s = time.perf_counter() - t
    return {"render_dataset_s": render_s, "localizer_train_s": loc_s, "namer_fit_s": namer_s}


def bench_train(extra_args: list[str] | None = None) -> dict:
    """A default ``actionwords train`` in a child process: wall time, stage times, peak memory."""
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "run")
        cmd = [sys.executable, "-m", "actionwords", "train", "--out", out, "--seed", "0"] + list(extra_args or [])
        t = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        wall = time.perf_counter() - t
        peak_kb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
        result = {"train_seconds": wall, "peak_rss_mb": peak_kb / 1024.0}
        timings = os.path.join(out, "timings.json")
        if os.path.exists(timings):
            with open(timings) as f:
                for k, v in json.load(f).items():
                    result[f"stage_{k}_s"] = v
    return result


def machine() -> dict:
    return {"machine": platform.machine(), "processor": platform.processor() or platform.machine(),
            "cpus": os.cpu_count(), "python": platform.python_version(), "platform": platform.platform()}


def run(train: bool = False, quick: bool = False) -> dict:
    figures = {}
    figures.update(bench_env(500 if quick else 2000))
    figures.update(bench_cacla(1000 if quick else 5000, 3 if quick else 20))
    figures.update(bench_modules())
    if train:
        figures.update(bench_train(["--quick"] if quick else None))
    figures["machine"] = machine()
    return figures


def main(json_output: bool = False, train: bool = False, quick: bool = False) -> int:
    figures = run(train=train, quick=quick)
    if json_output:
        print(json.dumps(figures, indent=2, sort_keys=True))
    else:
        for k, v in figures.items():
            if k == "machine":
                continue
            print(f"{k:32s} {v:12.4g}" if isinstance(v, float) else f"{k:32s} {v}")
        m = figures["machine"]
        print(f"machine: {m['cpus']} CPUs, {m['processor']}, Python {m['python']}")
    return 0
