"""CACLA against Stable-Baselines3 SAC and PPO on the same environment.

Every learner trains on ``gym.make("actionwords/ICubTable-v0")``: a random
command (action, slot) and scene per episode, the same reward, 40-step
episodes, the ground-truth target slot as the 3 target inputs.  The episodes
are those the baselines were first measured on (``BASELINE_ENV``): 40 steps,
never ending early, success judged at the last one.  ``actionwords train``
has ended episodes at success since the third session (60 steps at most);
the fixed-length task is the harder one, and the SAC and PPO runs of
docs/PERFORMANCE.md (hours of CPU) were measured on it.  At every
checkpoint (each ``--eval-every`` environment steps, and at the end) the greedy
policy (SB3: ``deterministic=True``; CACLA: the actor's output) runs a fixed
set of evaluation episodes: ``--eval-per-pair`` episodes of each of the 9
action-slot pairs, with scenes and initial postures drawn from ``--eval-seed``
only, so every learner and every training seed sees the very same episodes.
Success is the environment's own ``info["is_success"]`` at the episode's end.
After training a larger final evaluation (``--final-per-pair``) gives success
by action, by slot and by pair.

``--task default`` trains and evaluates on today's task instead (``EnvConfig()``:
episodes end at success, 60 steps at most, the reaching starting box); there
CACLA runs its default plan (600 episodes, however many steps they take), and
steps are counted as they are taken.

Run one learner::

    nice -n 19 python benchmarks/baselines.py --algo sac --seed 0 --steps 72000 \
        --eval-every 6000 --out benchmarks/results/sac_s0.json

Table and plot from result files::

    python benchmarks/baselines.py --report benchmarks/results/*.json --png docs/img/baselines.png

SB3 learners use the library's defaults (what a user would pick first); only
``--threads`` (torch threads, default 1) and the seed are set.  CACLA uses
``CaclaConfig()`` and ``training_plan``/``train`` from ``actionwords.cacla``;
its budget is its own plan (``episodes_per_slot`` x 3 episodes x 40 steps:
24,000 steps at today's default of 200 per slot), and ``--steps`` other than
that resizes the plan to ``ceil(steps / 120)`` episodes per slot.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from typing import Callable

import gymnasium as gym
import numpy as np

import actionwords
from actionwords.lexicon import ACTIONS, SLOTS, all_scenes
from actionwords.seeding import component_rng

EPISODE_STEPS = 40
#: the environment every learner here trains and is evaluated on (``EnvConfig`` keys)
BASELINE_ENV = {"episode_steps": EPISODE_STEPS, "terminate_on_success": False,
                # the starting-posture box the baselines were measured with (the default until the fourth session);
                # the objects' lighter mass and lower friction of a8bdca7 are in the shared scene and apply here too
                "init_low_deg": (-60.0, 15.0, 0.0, 40.0), "init_high_deg": (-20.0, 50.0, 50.0, 100.0)}
PAIRS = [(a, s) for a in range(len(ACTIONS)) for s in range(len(SLOTS))]
SUCCESS_GOAL = 0.9
#: CACLA's budgets in env steps: 200 episodes per slot (the paper's, today's default) and 600 (the earlier default)
CACLA_BUDGETS = (200 * 3 * EPISODE_STEPS, 600 * 3 * EPISODE_STEPS)


#: ``--task``: "fixed40" (the default here) is ``BASELINE_ENV``, the task the stored baselines were measured on;
#: "default" is ``EnvConfig()``, the task ``actionwords train`` learns today (episodes end at success, 60 steps
#: at most, the reaching starting box)
TASKS = {"fixed40": BASELINE_ENV, "default": {}}
TASK = {"name": "fixed40"}  # set by main() from --task


def make_env():
    from actionwords.world.env import EnvConfig

    return StepCounter(gym.make(actionwords.ENV_ID, config=EnvConfig(**TASKS[TASK["name"]])))


class StepCounter(gym.Wrapper):
    """Counts the environment steps and finished episodes it has seen (episodes may end early)."""

    def __init__(self, env):
        super().__init__(env)
        self.steps = 0
        self.episodes = 0

    def step(self, action):
        out = self.env.step(action)
        self.steps += 1
        self.episodes += int(out[2] or out[3])
        return out


# ---------------------------------------------------------------------------
# Evaluation: one fixed set of greedy episodes, the same for every learner
# ---------------------------------------------------------------------------


def eval_episodes(per_pair: int, eval_seed: int, name: str = "baselines.eval") -> list[dict]:
    """``per_pair`` episodes of each (action, slot) pair: scene index and reset seed from ``eval_seed`` alone."""
    rng = component_rng(eval_seed, name)
    n_scenes = len(all_scenes())
    return [{"action": a, "slot": s, "scene": int(rng.integers(n_scenes)), "seed": int(rng.integers(2**31))}
            for a, s in PAIRS for _ in range(per_pair)]


def run_greedy(env, policy: Callable[[np.ndarray], np.ndarray], episodes: list[dict]) -> list[dict]:
    """Each episode with ``policy`` (obs -> action); success = ``info["is_success"]`` at the end."""
    scenes = all_scenes()
    results = []
    for ep in episodes:
        obs, info = env.reset(seed=ep["seed"], options={"action": ep["action"], "slot": ep["slot"],
                                                        "scene": scenes[ep["scene"]]})
        total = 0.0
        while True:
            obs, r, terminated, truncated, info = env.step(policy(obs))
            total += float(r)
            if terminated or truncated:
                break
        results.append({"action": ep["action"], "slot": ep["slot"], "success": bool(info["is_success"]),
                        "return": total, "final_distance": float(info["hand_to_goal"])})
    return results


def summarize(results: list[dict]) -> dict:
    def rate(rs):
        return float(np.mean([r["success"] for r in rs])) if rs else None

    return {
        "success_rate": rate(results),
        "by_action": {w: rate([r for r in results if r["action"] == a]) for a, w in enumerate(ACTIONS)},
        "by_slot": {w: rate([r for r in results if r["slot"] == s]) for s, w in enumerate(SLOTS)},
        "by_pair": {f"{ACTIONS[a]} {SLOTS[s]}": rate([r for r in results if (r["action"], r["slot"]) == (a, s)])
                    for a, s in PAIRS},
        "mean_return": float(np.mean([r["return"] for r in results])),
        "mean_final_distance_m": float(np.mean([r["final_distance"] for r in results])),
        "episodes": len(results),
    }


class Checkpoints:
    """Greedy evaluation at every ``every`` steps; keeps the curve and the time spent evaluating."""

    partial_path: str | None = None  # where each checkpoint also writes the curve so far
    meta: dict = {}  # algo, seed and planned steps, written with it

    def __init__(self, policy: Callable[[np.ndarray], np.ndarray], every: int, episodes: list[dict], log=print):
        self.env = make_env()
        self.policy = policy
        self.every = int(every)
        self.episodes = episodes
        self.curve: list[dict] = []
        self.eval_s = 0.0
        self.t0 = time.perf_counter()
        self.log = log
        self.partial: str | None = Checkpoints.partial_path

    def __call__(self, steps: int, episodes_trained: int) -> None:
        t = time.perf_counter()
        s = summarize(run_greedy(self.env, self.policy, self.episodes))
        self.eval_s += time.perf_counter() - t
        rec = {"env_steps": int(steps), "episodes": int(episodes_trained), "success_rate": s["success_rate"],
               "by_action": s["by_action"], "mean_return": s["mean_return"],
               "train_wall_s": time.perf_counter() - self.t0 - self.eval_s}
        self.curve.append(rec)
        acts = " ".join(f"{k}={v:.2f}" for k, v in s["by_action"].items())
        if self.partial:  # the curve so far, in case a long run is stopped
            with open(self.partial, "w") as f:
                json.dump({"curve": self.curve, "eval_s": self.eval_s, **Checkpoints.meta}, f)
        self.log(f"  steps={steps:>8d} episodes={episodes_trained:>6d} success={s['success_rate']:.3f} ({acts}) "
                 f"train {rec['train_wall_s']:.0f}s", flush=True)

    def due(self, steps: int) -> bool:
        """Whether ``steps`` has reached the next multiple of ``every`` since the last checkpoint."""
        last = self.curve[-1]["env_steps"] if self.curve else 0
        return steps // self.every > last // self.every


# ---------------------------------------------------------------------------
# Learners
# ---------------------------------------------------------------------------


def train_sb3(algo: str, seed: int, steps: int, checkpoints_every: int, episodes: list[dict], threads: int,
              overrides: dict | None = None):
    """An SB3 learner with the library's defaults (``overrides``: for tests only)."""
    import torch
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.callbacks import BaseCallback

    torch.set_num_threads(threads)
    env = make_env()
    cls = {"sac": SAC, "ppo": PPO}[algo]
    model = cls("MlpPolicy", env, seed=seed, device="cpu", verbose=0, **(overrides or {}))
    ck = Checkpoints(lambda obs: model.predict(obs, deterministic=True)[0], checkpoints_every, episodes)

    class Eval(BaseCallback):
        def _on_step(self) -> bool:
            if ck.due(self.num_timesteps):
                ck(self.num_timesteps, env.episodes)
            return True

    ck(0, 0)
    model.learn(total_timesteps=steps, callback=Eval())
    if not ck.curve or ck.curve[-1]["env_steps"] != model.num_timesteps:
        ck(model.num_timesteps, env.episodes)
    hyper = {"policy": "MlpPolicy", "defaults": "stable-baselines3 defaults", "net_arch": repr(model.policy_kwargs)}
    for k in ("learning_rate", "gamma", "batch_size", "buffer_size", "n_steps", "n_epochs", "train_freq",
              "gradient_steps", "learning_starts", "ent_coef", "tau"):
        if hasattr(model, k):
            v = getattr(model, k)
            hyper[k] = v if isinstance(v, (int, float, str, bool)) else repr(v)
    return ck, model.num_timesteps, hyper, lambda obs: model.predict(obs, deterministic=True)[0]


def train_cacla(seed: int, steps: int, checkpoints_every: int, episodes: list[dict]):
    from dataclasses import asdict

    from actionwords.cacla import CaclaAgent, CaclaConfig, train, training_plan
    from actionwords.world.env import OBS_SIZE

    config = CaclaConfig()
    default_steps = config.episodes_per_slot * 3 * EPISODE_STEPS
    if TASK["name"] != "fixed40":  # episodes end early: the plan is the default one, whatever its steps
        print(f"cacla: --task {TASK['name']} trains the default plan ({config.episodes_per_slot} episodes per slot); "
              "--steps is not used", file=sys.stderr)
    elif steps != default_steps:
        config.episodes_per_slot = max(1, math.ceil(steps / (3 * EPISODE_STEPS)))
        print(f"cacla: --steps {steps} resizes the plan to episodes_per_slot={config.episodes_per_slot} "
              f"(default {default_steps} steps)", file=sys.stderr)
    env = make_env()
    agent = CaclaAgent(OBS_SIZE, env.action_space.shape[0], config, component_rng(seed, "baselines.cacla.init"))
    plan = training_plan(config.episodes_per_slot, component_rng(seed, "baselines.cacla.plan"),
                         shares=config.action_shares)
    ck = Checkpoints(agent.act, checkpoints_every, episodes)

    def tick(rec: dict) -> None:  # after each training episode; the env has counted its steps and itself
        if ck.due(env.steps):
            ck(env.steps, env.episodes)

    ck(0, 0)
    # evaluation runs on its own env and never touches the agent: the schedule is train()'s own
    train(env, agent, plan, all_scenes(), component_rng(seed, "baselines.cacla.train"), progress=tick)
    total = env.steps
    if ck.curve[-1]["env_steps"] != total:
        ck(total, env.episodes)
    return ck, total, asdict(config), agent.act


def first_reaching(curve: list[dict], goal: float = SUCCESS_GOAL) -> dict | None:
    for rec in curve:
        if rec["success_rate"] >= goal:
            return {"env_steps": rec["env_steps"], "episodes": rec["episodes"]}
    return None


def run(args) -> dict:
    episodes = eval_episodes(args.eval_per_pair, args.eval_seed)
    Checkpoints.partial_path = args.out + ".partial" if args.out else None
    Checkpoints.meta = {"algo": args.algo, "seed": args.seed, "task": args.task, "planned_steps": args.steps}
    t = time.perf_counter()
    if args.algo == "cacla":
        ck, total, hyper, policy = train_cacla(args.seed, args.steps, args.eval_every, episodes)
    else:
        ck, total, hyper, policy = train_sb3(args.algo, args.seed, args.steps, args.eval_every, episodes,
                                             args.threads)
    wall = time.perf_counter() - t
    final = summarize(run_greedy(ck.env, policy, eval_episodes(args.final_per_pair, args.eval_seed,
                                                               "baselines.final")))
    best = max(ck.curve, key=lambda r: r["success_rate"])
    import importlib.metadata as md

    versions = {p: md.version(p) for p in ("gymnasium", "mujoco", "numpy")}
    if args.algo != "cacla":
        versions.update({p: md.version(p) for p in ("stable-baselines3", "torch")})
    return {
        "algo": args.algo, "seed": args.seed, "task": args.task, "env_steps": total, "episodes": ck.curve[-1]["episodes"],
        "eval_every": args.eval_every, "eval_per_pair": args.eval_per_pair, "final_per_pair": args.final_per_pair,
        "eval_seed": args.eval_seed, "threads": args.threads,
        "wall_s": wall, "train_wall_s": wall - ck.eval_s, "eval_wall_s": ck.eval_s,
        "train_steps_per_s": total / max(1e-9, wall - ck.eval_s),
        "reached_90": first_reaching(ck.curve),
        "best": {"success_rate": best["success_rate"], "env_steps": best["env_steps"]},
        "final": final,
        "curve": ck.curve,
        "hyperparameters": hyper,
        "command": " ".join([os.path.basename(sys.executable), "benchmarks/baselines.py"] + sys.argv[1:]),
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version(), "platform": platform.platform(),
                    "nice": os.nice(0)},
        "versions": versions,
        "actionwords_file": actionwords.__file__,  # which copy of the package ran (PYTHONPATH pins one)
    }


# ---------------------------------------------------------------------------
# Report: table and plot from result files
# ---------------------------------------------------------------------------


def load_result(path: str) -> dict:
    """A result file, or the ``.partial`` curve of a run stopped before its end.

    A stopped run has no final evaluation: its "final" figures are those of its
    last checkpoint (the 36 fixed episodes), and ``stopped_at`` says where it stopped.
    """
    with open(path) as fh:
        r = json.load(fh)
    if not path.endswith(".partial"):
        return r
    base = os.path.basename(path)[: -len(".json.partial")]  # "<algo>_s<seed>"
    algo, seed = base.rsplit("_s", 1)
    last = r["curve"][-1]
    train_s = last["train_wall_s"]
    best = max(r["curve"], key=lambda c: c["success_rate"])
    return {"algo": r.get("algo", algo), "seed": int(r.get("seed", seed)), "env_steps": r.get("planned_steps", 72000),
            "stopped_at": last["env_steps"], "curve": r["curve"], "reached_90": first_reaching(r["curve"]),
            "best": {"success_rate": best["success_rate"], "env_steps": best["env_steps"]},
            "final": {"success_rate": last["success_rate"], "by_action": last["by_action"]},
            "train_wall_s": train_s, "train_steps_per_s": last["env_steps"] / max(1e-9, train_s)}


def report(files: list[str], png: str | None) -> str:
    runs = [load_result(f) for f in files]
    by_algo: dict[str, list[dict]] = {}
    for r in runs:
        name = f"{r['algo']} ({r['env_steps'] // 1000}k steps)"
        if r.get("task", "fixed40") != "fixed40":  # steps vary with early ends: CACLA's budget is its plan
            name = (f"{r['algo']} (today's task, default plan)" if r["algo"] == "cacla"
                    else f"{r['algo']} (today's task, {r['env_steps'] // 1000}k steps)")
        if r.get("stopped_at") is not None:
            name = f"{r['algo']} (stopped at {r['stopped_at'] // 1000}k of {r['env_steps'] // 1000}k steps)"
        by_algo.setdefault(name, []).append(r)

    def ms(values):
        values = [v for v in values if v is not None]
        if not values:
            return "-"
        if len(values) == 1:
            return f"{values[0]:.2f}"
        return f"{np.mean(values):.2f} ± {np.std(values, ddof=1):.2f}"

    def at(r: dict, steps: int):
        hits = [c["success_rate"] for c in r["curve"] if c["env_steps"] == steps]
        return hits[0] if hits else None

    def ms0(values):
        return f"{values[0]:.0f}" if len(values) == 1 else f"{np.mean(values):.0f} ± {np.std(values, ddof=1):.0f}"

    lines = ["| learner (budget) | seeds | steps to 90% (episodes) | best checkpoint (at steps) "
             + "".join(f"| checkpoint at {b // 1000}k " for b in CACLA_BUDGETS)
             + "| final success | point | touch | push | train wall s | steps/s |",
             "|---|---|---|---|" + "---|" * len(CACLA_BUDGETS) + "---|---|---|---|---|---|"]
    for name, rs in sorted(by_algo.items()):
        reach = [r["reached_90"] for r in rs]
        reach_txt = ", ".join(f"{x['env_steps']} ({x['episodes']})" if x else "not reached" for x in reach)
        best_txt = ", ".join(f"{r['best']['success_rate']:.2f} ({r['best']['env_steps']})" for r in rs)
        fin = [r["final"] for r in rs]
        lines.append(
            f"| {name} | {','.join(str(r['seed']) for r in rs)} | {reach_txt} | {best_txt} "
            + "".join(f"| {ms([at(r, b) for r in rs])} " for b in CACLA_BUDGETS)
            + f"| {ms([f['success_rate'] for f in fin])} "
            + " ".join(f"| {ms([f['by_action'][a] for f in fin])}" for a in ACTIONS)
            + f" | {ms0([r['train_wall_s'] for r in rs])} | {ms0([r['train_steps_per_s'] for r in rs])} |")
    text = "\n".join(lines)
    if png:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(8, 4.5))
        colours = {"cacla": "tab:red", "sac": "tab:blue", "ppo": "tab:green"}
        seen = set()
        today = all(r.get("task", "fixed40") != "fixed40" for r in runs)
        for r in sorted(runs, key=lambda r: (r["algo"], r["seed"])):
            x = [c["env_steps"] for c in r["curve"]]
            y = [c["success_rate"] for c in r["curve"]]
            key = r["algo"] if r["algo"] != "cacla" else f"cacla {r['env_steps'] // 1000}k"
            label = r["algo"].upper() if r["algo"] != "cacla" else f"CACLA ({r['env_steps'] // 1000}k-step plan)"
            if today and r["algo"] == "cacla":
                key, label = "cacla", "CACLA (default plan, 600 episodes)"
            label = label if key not in seen else None
            seen.add(key)
            colour = "tab:orange" if key == "cacla 24k" else colours.get(r["algo"], "k")
            ls = "--" if r.get("stopped_at") is not None else "-"
            ax.plot(x, y, color=colour, alpha=0.8, lw=1.5, ls=ls, label=label)
        for b, label in zip(() if today else CACLA_BUDGETS, ("CACLA 200/slot", "CACLA 600/slot")):
            ax.axvline(b, color="grey", ls=":", lw=1)
            ax.text(b, 1.02, " " + label, color="grey", fontsize=8, va="bottom")
        ax.axhline(SUCCESS_GOAL, color="grey", ls="--", lw=0.8)
        ax.set_xlabel("environment steps")
        ax.set_ylabel("greedy success (36 fixed episodes)")
        ax.set_ylim(-0.02, 1.08)
        stopped = any(r.get("stopped_at") is not None for r in runs)
        ax.set_title("ICubTable-v0" + (", today's task" if today else "") + ": greedy success vs environment steps (one line per seed"
                     + ("; dashed: stopped early)" if stopped else ")"), fontsize=10)
        ax.legend(loc="upper right", fontsize=8)
        ax.grid(alpha=0.3)
        fig.tight_layout()
        os.makedirs(os.path.dirname(os.path.abspath(png)), exist_ok=True)
        fig.savefig(png, dpi=110)
    return text


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--algo", choices=["sac", "ppo", "cacla"])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--steps", type=int, default=72000, help="environment steps of training")
    p.add_argument("--eval-every", type=int, default=6000, help="environment steps between greedy evaluations")
    p.add_argument("--eval-per-pair", type=int, default=4, help="episodes per action-slot pair at each checkpoint")
    p.add_argument("--final-per-pair", type=int, default=20, help="episodes per pair in the final evaluation")
    p.add_argument("--eval-seed", type=int, default=0, help="seed of the evaluation episodes (same for all learners)")
    p.add_argument("--threads", type=int, default=1, help="torch threads (SB3 learners)")
    p.add_argument("--task", choices=tuple(TASKS), default="fixed40",
                   help="fixed40: 40 steps, judged at the last (the stored baselines); default: today's task")
    p.add_argument("--out", help="result JSON file")
    p.add_argument("--report", nargs="+", metavar="FILE", help="print the table of these result files (and plot)")
    p.add_argument("--png", help="with --report: write the success-vs-steps plot here")
    args = p.parse_args(argv)
    if args.report:
        print(report(args.report, args.png))
        return 0
    if args.algo is None or args.out is None:
        p.error("--algo and --out are required (or --report FILE...)")
    if args.task == "fixed40" and args.eval_every % EPISODE_STEPS:
        p.error(f"--eval-every must be a multiple of the episode length ({EPISODE_STEPS})")
    if args.eval_every < 1:
        p.error("--eval-every must be at least 1")
    TASK["name"] = args.task
    if args.algo != "cacla":
        try:
            import stable_baselines3  # noqa: F401
        except ImportError:
            p.error("stable-baselines3 is not installed: pip install -e '.[baselines]'")
    result = run(args)
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    tmp = args.out + ".tmp"
    with open(tmp, "w") as f:
        json.dump(result, f, indent=1)
    os.replace(tmp, args.out)
    if os.path.exists(args.out + ".partial"):
        os.remove(args.out + ".partial")
    fin = result["final"]
    print(f"{args.algo} seed {args.seed}: {result['env_steps']} steps in {result['train_wall_s']:.0f} s "
          f"(+{result['eval_wall_s']:.0f} s eval); final success {fin['success_rate']:.3f} "
          f"{fin['by_action']}; reached 90%: {result['reached_90']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
