"""``actionwords bench``: how fast the pieces are, measured in one run on one machine.

Figures (keys carry their units):

- ``env_steps_per_s`` / ``env_step_us``: Gymnasium steps of ``ICubTableEnv`` (random actions, no rendering);
- ``mujoco_steps_per_env_step_s`` / ``mujoco_us_per_env_step``: the bare ``mj_step`` calls of the same
  substeps: the targets the env sent, replayed on the scene file's model from the same state
  (``bench_env``);
- ``env_overhead_ratio``: env step time / bare MuJoCo time (1.0 = no overhead); these env figures are
  the medians of 3 runs, ``env_overhead_ratio_runs`` each run's ratio;
- ``cacla_update_us`` / ``cacla_act_us``: one CACLA update / one greedy actor call, microseconds;
- ``train_steps_per_s``: environment steps per second while CACLA explores and learns;
- ``render_dataset_s``, ``localizer_train_s``, ``namer_fit_s``: the data set, 600 localizer epochs,
  one namer readout fit on 1000 episodes x 40 steps;
- with ``--train``: ``train_seconds``, ``train_cpu_s`` (user + system, its worker processes included) and
  each stage's seconds of a default ``actionwords train`` run in a child process (``train_jobs``: its
  ``--jobs``), and ``peak_rss_mb``, the largest resident set of that process and its workers;
- ``loadavg_1min_start`` / ``loadavg_1min_end``: the machine's load when the benchmark began and ended
  (on a shared machine wall-clock figures move with it).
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


def replay_data(world, model):
    """A new ``MjData`` of ``model`` in ``world``'s state, warm start and controls: stepping it with the targets
    the world is sent replays the world's substeps (``model`` the world's own, or the scene file's)."""
    import mujoco

    full = int(mujoco.mjtState.mjSTATE_FULLPHYSICS)
    state = np.empty(mujoco.mj_stateSize(world.model, full))
    mujoco.mj_getState(world.model, world.data, state, full)
    d = mujoco.MjData(model)
    mujoco.mj_setState(model, d, state, full)
    d.qacc_warmstart[:] = world.data.qacc_warmstart
    d.ctrl[:] = world.data.ctrl
    return d


def bare_model(env_config=None, layout=None):
    """What ``bench_env`` replays the env's substeps on: the scene file's own model (``layout``'s, built from it,
    where a layout other than the paper's is given), without the world's contact sensors, with the physics
    settings of ``env_config`` (its timestep, sleeping)."""
    import mujoco

    from actionwords.world.build import build_spec
    from actionwords.world.layout import DEFAULT_LAYOUT
    from actionwords.world.physics import scene_xml_path, set_physics

    if layout is None or layout == DEFAULT_LAYOUT:
        model = mujoco.MjModel.from_xml_path(scene_xml_path())
    else:
        model = build_spec(layout).compile()
    if env_config is None:
        return model
    return set_physics(model, env_config.timestep, env_config.sleep)


def bench_env(n_steps: int = 2000, block: int = 50, env_config=None, vocab=None) -> dict:
    """One timing of the environment step against the bare physics of the same substeps.

    The env takes ``n_steps`` steps of random actions (an episode's step count is reset instead of the
    episode, so the arm wanders on); the targets it sent are replayed with ``mj_step(nstep=frame_skip)`` on a
    second ``MjData`` of the scene file's own model (``bare_model``: the world of ``vocab``, ``env_config``'s
    timestep and sleeping, the default's without them), from the same state and warm start, so the bare physics
    computes the very same substeps (checked: the final positions are bit-identical).  The two alternate in
    blocks of ``block`` steps, so that a load change on a shared machine falls on both.
    """
    import mujoco

    from actionwords.world.env import ICubTableEnv

    env = ICubTableEnv(env_config, vocab=vocab)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (n_steps, env.action_space.shape[0]))
    env.reset(seed=0)
    w = env.world
    bare_m = bare_model(env.config, env.vocab.layout)
    bare_d = replay_data(w, bare_m)
    frame_skip = env.config.frame_skip
    sent = np.empty((n_steps, w.model.nu))
    ctrl = w.data.ctrl
    env_s = bare_s = 0.0
    for start in range(0, n_steps, block):
        stop = min(start + block, n_steps)
        t = time.perf_counter()
        for i in range(start, stop):
            _, _, terminated, truncated, _ = env.step(actions[i])
            sent[i] = ctrl
            if terminated or truncated:
                env.steps = 0  # keep stepping the same episode: reset cost is not a step
        env_s += time.perf_counter() - t
        t = time.perf_counter()
        for i in range(start, stop):
            bare_d.ctrl[:] = sent[i]
            mujoco.mj_step(bare_m, bare_d, nstep=frame_skip)
        bare_s += time.perf_counter() - t
    if not np.array_equal(bare_d.qpos, w.data.qpos):
        raise RuntimeError("the bare replay left the environment's trajectory")
    env_s /= n_steps
    bare_s /= n_steps
    return {"env_steps_per_s": 1.0 / env_s, "env_step_us": env_s * 1e6,
            "mujoco_steps_per_env_step_s": bare_s, "mujoco_us_per_env_step": bare_s * 1e6,
            "env_overhead_ratio": env_s / bare_s, "frame_skip": frame_skip}


def bench_env_repeated(n_steps: int = 2000, repeats: int = 3, env_config=None, vocab=None) -> dict:
    """``bench_env`` ``repeats`` times: each figure is the median of the runs; ``env_overhead_ratio_runs`` lists
    every run's ratio."""
    runs = [bench_env(n_steps, env_config=env_config, vocab=vocab) for _ in range(repeats)]
    figures = {k: float(np.median([r[k] for r in runs])) for k in runs[0] if k != "frame_skip"}
    figures["frame_skip"] = runs[0]["frame_skip"]
    figures["env_overhead_ratio_runs"] = [r["env_overhead_ratio"] for r in runs]
    figures["env_bench_repeats"] = repeats
    return figures


def bench_cacla(n: int = 5000, episodes: int = 20) -> dict:
    from actionwords.cacla import CaclaAgent, CaclaConfig, run_episode
    from actionwords.world.env import ICubTableEnv
    from actionwords.world.env_config import N_JOINTS, EnvConfig, obs_size

    rng = np.random.default_rng(0)
    n_obs = obs_size(EnvConfig())  # the default actor's inputs
    agent = CaclaAgent(n_obs, N_JOINTS, CaclaConfig(), rng)
    obs = rng.uniform(-1, 1, (n, n_obs))
    act = rng.uniform(-1, 1, (n, N_JOINTS))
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
    from actionwords.lexicon import N_SENTENCE_UNITS, N_SLOTS
    from actionwords.localizer import LocalizerConfig, TargetLocalizer
    from actionwords.namer import ActionNamer, NamerConfig

    t = time.perf_counter()
    data = dataset.build()
    render_s = time.perf_counter() - t
    rng = np.random.default_rng(0)
    train, _ = data.split(rng)
    model = TargetLocalizer(data.X.shape[1], N_SLOTS, LocalizerConfig(), rng)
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
    """A default ``actionwords train`` in a child process: wall time, CPU time, stage times, peak memory."""
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "run")
        cmd = [sys.executable, "-m", "actionwords", "train", "--out", out, "--seed", "0",
               "--no-progress"] + list(extra_args or [])
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        wall = time.perf_counter() - t
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        result = {"train_seconds": wall,
                  "train_cpu_s": (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime),
                  # the largest resident set of any child so far: this train's, as bench starts no other
                  "peak_rss_mb": after.ru_maxrss / 1024.0}
        timings = os.path.join(out, "timings.json")
        if os.path.exists(timings):
            with open(timings) as f:
                for k, v in json.load(f).items():
                    result["train_jobs" if k == "jobs" else f"stage_{k}_s"] = v
    return result


def loadavg() -> float | None:
    """The 1-minute load average (how busy a shared machine was), where the system tells it."""
    try:
        return os.getloadavg()[0]
    except (AttributeError, OSError):  # pragma: no cover
        return None


def machine() -> dict:
    return {"machine": platform.machine(), "processor": platform.processor() or platform.machine(),
            "cpus": os.cpu_count(), "python": platform.python_version(), "platform": platform.platform()}


def run(train: bool = False, quick: bool = False, config: str | None = None) -> dict:
    """Every figure; ``config``: a config file whose env and world the environment figures use and whose run
    ``--train`` times (the default's without one); the learner and module figures are the default's either way."""
    env_config = vocab = None
    if config is not None:
        from actionwords.config import load_config

        loaded = load_config(config)
        env_config, vocab = loaded.env, loaded.vocabulary
    figures = {"loadavg_1min_start": loadavg()}
    if config is not None:
        figures["config"] = config
    figures.update(bench_env_repeated(500 if quick else 2000, 3, env_config, vocab))
    figures.update(bench_cacla(1000 if quick else 5000, 3 if quick else 20))
    figures.update(bench_modules())
    if train:
        figures.update(bench_train((["--quick"] if quick else []) + (["--config", config] if config else [])))
    figures["loadavg_1min_end"] = loadavg()
    figures["machine"] = machine()
    return figures


def print_figures(figures: dict, json_output: bool = False) -> None:
    """The figures as one JSON object, or as aligned text rows and a line naming the machine."""
    if json_output:
        print(json.dumps(figures, indent=2, sort_keys=True))
        return
    for k, v in figures.items():
        if k == "machine":
            continue
        if isinstance(v, list):
            v = " ".join(f"{x:.3g}" for x in v)
        if isinstance(v, float):
            print(f"{k:32s} {v:12.4g}")
        elif isinstance(v, (int, str)) and not isinstance(v, bool):
            print(f"{k:32s} {v!s:>12}")  # numbers and lists right-aligned as the floats are
        else:
            print(f"{k:32s} {v}")
    m = figures["machine"]
    print(f"machine: {m['cpus']} CPUs, {m['processor']}, Python {m['python']}")


def main(json_output: bool = False, train: bool = False, quick: bool = False, config: str | None = None) -> int:
    print_figures(run(train=train, quick=quick, config=config), json_output)
    return 0
