"""CACLA against Stable-Baselines3 SAC and PPO on the same environment.

Every learner trains on ``gym.make("actionwords/ICubTable-v0")``: a random
command (action, slot) and scene per episode, the same reward, 40-step
episodes, the ground-truth target slot as the 3 target inputs.  The episodes
are those the baselines were first measured on (``BASELINE_ENV``): 40 steps,
never ending early, success judged at the last one (the first-success
protocol ends episodes at success, 60 steps at most);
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

``--task stream`` trains and measures every learner under the command-stream
protocol (``actionwords.stream``, docs/protocol.md): commands one after
another, the arm never reset, each command judged at the end of its 60-step
window.  CACLA runs ``stream.train_stream`` over the plan its stored runs were
measured with (200 commands per slot, 600 in all: 36,000 steps and the changed
commands' extra steps, about 38,800; today's default is 400) with the arm at
full speed (no speed governor), with the random streams that
``benchmarks/stream_probe.py`` drew for the same seed at that budget.  SB3 learners train on ``StreamCommands``: one window an episode, each
``reset`` continuing the stream (``options["arm"] = "keep"``) except for the
20% that start a new one, a quarter of the commands changed in mid-window,
the env's reward step by step, episodes truncated, never terminated.  Every
checkpoint runs ``stream_probe.py``'s greedy evaluation with its streams drawn
from ``--eval-seed`` (36 chains of 5 commands, 45 first commands from the rest
region, 90 changed commands at ``--eval-per-pair 20``) and records the CPU
(process time) and wall seconds spent training so far; the last checkpoint,
at the end, is the final result.  ``--defaults`` trains and measures every learner on the default env as it
is (staged goals, the stage offset, the speed governor) and gives CACLA the default plan (400 commands per slot,
about 77,600 steps), as ``actionwords train`` trains its actor, with the true target.

Run one learner::

    nice -n 19 python benchmarks/baselines.py --algo sac --seed 0 --steps 72000 \
        --eval-every 6000 --out benchmarks/results/sac_s0.json

    nice -n 10 python benchmarks/baselines.py --task stream --algo ppo --seed 0 --steps 38800 \
        --eval-every 6600 --out benchmarks/results/stream-baselines/ppo_39k_s0.json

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
                # the starting-posture box the baselines were measured with (an older default than today's box);
                # the objects' lighter mass and lower friction of a8bdca7 are in the shared scene and apply here too
                "init_low_deg": (-60.0, 15.0, 0.0, 40.0), "init_high_deg": (-20.0, 50.0, 50.0, 100.0),
                "stages": False,  # the paper's 11 inputs and single goal, as every stored baseline was measured
                "max_hand_step": 0.0}  # and the arm at full speed (no speed governor)
PAIRS = [(a, s) for a in range(len(ACTIONS)) for s in range(len(SLOTS))]
SUCCESS_GOAL = 0.9
#: CACLA's budget as the stored baselines were measured: 200 episodes per slot (the paper's; today's default is 400)
CACLA_EPISODES_PER_SLOT = 200
#: CACLA's budgets in env steps: 200 episodes per slot (the paper's) and 600 (an earlier default)
CACLA_BUDGETS = (200 * 3 * EPISODE_STEPS, 600 * 3 * EPISODE_STEPS)


#: ``--task``: "fixed40" (the default here) is ``BASELINE_ENV``, the task the stored baselines were measured on;
#: "default" is ``EnvConfig()`` with the paper's 11 inputs and single goal (``stages`` off), as its stored runs were
#: measured
TASKS = {"fixed40": BASELINE_ENV, "default": {"stages": False, "max_hand_step": 0.0}}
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


class ThroughWrappers:
    """A Gymnasium-wrapped env as ``rollout`` reads it: ``step`` goes through the wrappers (they count and
    check the steps as for a learner), everything else (``observe``, ``world``, ``goal``, ``judge`` ...) is
    the env's own (``env.unwrapped``)."""

    def __init__(self, env):
        self._env = env

    def step(self, action):
        return self._env.step(action)

    def __getattr__(self, name):
        return getattr(self._env.unwrapped, name)


class PolicyActor:
    """A greedy policy (obs -> action) as the actor ``rollout`` runs: ``act``; ``config`` and ``hidden`` are read
    only when learning or recording, which an evaluation does not."""

    def __init__(self, policy: Callable[[np.ndarray], np.ndarray]):
        import types

        self.act = policy
        self.config = types.SimpleNamespace(learn_applied_action=False)

    def hidden(self, obs: np.ndarray) -> np.ndarray:
        raise NotImplementedError("a bare policy has no hidden layer to record")


def run_greedy(env, policy, episodes: list[dict]) -> list[dict]:
    """Each episode with ``policy`` (obs -> action, or an actor with ``act``) run by ``rollout.rollout``;
    success = ``info["is_success"]`` at the end (the rollout's ``met_now``)."""
    from actionwords.rollout import rollout

    scenes = all_scenes()
    actor = policy if hasattr(policy, "act") else PolicyActor(policy)
    stepped = ThroughWrappers(env)
    results = []
    for ep in episodes:
        env.reset(seed=ep["seed"], options={"action": ep["action"], "slot": ep["slot"], "scene": scenes[ep["scene"]]})
        # the env truncates itself after episode_steps steps (no TimeLimit wrapper): the rollout's window
        res = rollout(stepped, actor, env.unwrapped.config.episode_steps)
        results.append({"action": ep["action"], "slot": ep["slot"], "success": res["met_now"],
                        "return": res["return"], "final_distance": res["final_distance"]})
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


def _learn_sb3(algo: str, env, seed: int, steps: int, threads: int, overrides: dict | None, make_checkpoints,
               trained) -> tuple:
    """Build an SB3 learner with the library's defaults on ``env``, evaluate it at its checkpoints while it
    learns (``make_checkpoints(model)``; ``trained()`` is what each checkpoint logs as trained) and once more
    at the end; returns (checkpoints, model, hyper-parameters)."""
    import torch
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.callbacks import BaseCallback

    torch.set_num_threads(threads)
    cls = {"sac": SAC, "ppo": PPO}[algo]
    model = cls("MlpPolicy", env, seed=seed, device="cpu", verbose=0, **(overrides or {}))
    ck = make_checkpoints(model)

    class Eval(BaseCallback):
        def _on_step(self) -> bool:
            if ck.due(self.num_timesteps):
                ck(self.num_timesteps, trained())
            return True

    ck(0, 0)
    model.learn(total_timesteps=steps, callback=Eval(), progress_bar=False)
    if not ck.curve or ck.curve[-1]["env_steps"] != model.num_timesteps:
        ck(model.num_timesteps, trained())
    hyper = {"policy": "MlpPolicy", "defaults": "stable-baselines3 defaults", "net_arch": repr(model.policy_kwargs)}
    for k in ("learning_rate", "gamma", "batch_size", "buffer_size", "n_steps", "n_epochs", "train_freq",
              "gradient_steps", "learning_starts", "ent_coef", "tau"):
        if hasattr(model, k):
            v = getattr(model, k)
            hyper[k] = v if isinstance(v, (int, float, str, bool)) else repr(v)
    return ck, model, hyper


def train_sb3(algo: str, seed: int, steps: int, checkpoints_every: int, episodes: list[dict], threads: int,
              overrides: dict | None = None):
    """An SB3 learner with the library's defaults (``overrides``: for tests only)."""
    env = make_env()
    ck, model, hyper = _learn_sb3(
        algo, env, seed, steps, threads, overrides,
        lambda model: Checkpoints(lambda obs: model.predict(obs, deterministic=True)[0], checkpoints_every, episodes),
        lambda: env.episodes)
    return ck, model.num_timesteps, hyper, lambda obs: model.predict(obs, deterministic=True)[0]


def train_cacla(seed: int, steps: int, checkpoints_every: int, episodes: list[dict]):
    from dataclasses import asdict

    from actionwords.cacla import CaclaAgent, CaclaConfig, train, training_plan
    config = CaclaConfig(episodes_per_slot=CACLA_EPISODES_PER_SLOT)
    default_steps = config.episodes_per_slot * 3 * EPISODE_STEPS
    if TASK["name"] != "fixed40":  # episodes end early: the plan is the default one, whatever its steps
        print(f"cacla: --task {TASK['name']} trains the default plan ({config.episodes_per_slot} episodes per slot); "
              "--steps is not used", file=sys.stderr)
    elif steps != default_steps:
        config.episodes_per_slot = max(1, math.ceil(steps / (3 * EPISODE_STEPS)))
        print(f"cacla: --steps {steps} resizes the plan to episodes_per_slot={config.episodes_per_slot} "
              f"(default {default_steps} steps)", file=sys.stderr)
    env = make_env()
    agent = CaclaAgent(env.observation_space.shape[0], env.action_space.shape[0], config,
                       component_rng(seed, "baselines.cacla.init"))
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


def provenance(algo: str) -> dict:
    """What a results file records of how it was made: the command, the machine, the packages' versions and which
    copy of the package ran (PYTHONPATH pins one)."""
    import importlib.metadata as md

    versions = {p: md.version(p) for p in ("gymnasium", "mujoco", "numpy")}
    if algo != "cacla":
        versions.update({p: md.version(p) for p in ("stable-baselines3", "torch")})
    return {"command": " ".join([os.path.basename(sys.executable), "benchmarks/baselines.py"] + sys.argv[1:]),
            "machine": {"cpus": os.cpu_count(), "python": platform.python_version(), "platform": platform.platform(),
                        "nice": os.nice(0)},
            "versions": versions,
            "actionwords_file": actionwords.__file__}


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
        **provenance(args.algo),
    }


# ---------------------------------------------------------------------------
# --task stream: the command-stream protocol (actionwords.stream)
# ---------------------------------------------------------------------------

#: the stream's checkpoint evaluation, per action-slot pair: commands in chains, first commands from the rest
#: region, changed commands (benchmarks/stream_probe.py's 20 / 5 / 10 at ``--eval-per-pair 20``)
STREAM_EVAL_DEFAULT = 20
STREAM_GOALS = (0.8, 0.9)
#: about the env steps CACLA's default plan takes on the stream: 200 commands per slot x 3 slots x 60 steps, and
#: the changed commands' extra steps (a quarter of them, 17.5 steps on average); sets the default ``--eval-every``
STREAM_PLAN_STEPS = 38_800


def stream_eval_sizes(per_pair: int) -> dict:
    """Commands per pair of each evaluation: chains ``per_pair``, rest ``per_pair / 4``, switches ``per_pair / 2``."""
    return {"chains": per_pair, "rest": max(1, math.ceil(per_pair / 4)), "switches": max(1, math.ceil(per_pair / 2))}


#: ``--stages``: the stream's env with staged goals (16 inputs) instead of the paper's 11 inputs; ``--stage-offset``
#: also the stage offset, as the default (19 inputs)
STREAM = {"stages": False, "stage_offset": False, "defaults": False}


def stream_env():
    """The stream's env, ``Config().env`` with the paper's 11 inputs and single goal (``stages`` off, as the stored
    runs of ``stream-baselines/`` were measured; with ``--stages`` staged goals, as the runs of
    ``stream-baselines-staged/``, with ``--stage-offset`` the default's stage offset too): 60-step windows
    judged at their end, never terminated at success, first postures from the whole workspace."""
    from actionwords.config import Config
    from actionwords.world.env import ICubTableEnv

    env = Config().env
    if STREAM["defaults"]:  # --defaults: the default env as it is (staged goals, stage offset, speed governor)
        return ICubTableEnv(env)
    env.stages = STREAM["stages"]
    env.observe_stage_offset = STREAM["stage_offset"]
    env.max_hand_step = 0.0  # the arm at full speed, as the stored runs were measured
    return ICubTableEnv(env)


class CountSteps:
    """The env with its ``step`` calls counted; everything else is the env's own (``stream.train_stream`` and
    ``rollout`` read ``config``, ``world``, ``observe``, ``judge`` ... from it)."""

    def __init__(self, env):
        self._env = env
        self.steps = 0

    def step(self, action):
        self.steps += 1
        return self._env.step(action)

    def __getattr__(self, name):
        return getattr(self._env, name)


class StreamCommands(gym.Wrapper):
    """The command stream as Gymnasium episodes: one command's window an episode, for an SB3 learner.

    Commands come as ``stream.train_stream`` gives them to CACLA: the 9 action-slot pairs in shuffled rounds
    (``cacla.training_plan``), a scene drawn for each command, kept while a stream lasts.  The first ``reset``
    starts a stream from a random workspace posture; each later one continues it (``options["arm"] = "keep"``:
    the arm where the last window left it, the objects tidied back) except for the ``train_restart_share``
    that start a new stream (posture and scene anew).  ``train_switch_share`` of the commands change to another
    command at a step drawn in ``switch_first_step..switch_last_step`` (``env.set_command``; the observation
    returned by that step already shows the new command), and the new command gets a full window, as
    ``rollout`` runs it.  The reward is the env's, step by step, as CACLA gets it.  An episode is never
    terminated; it is truncated at its window's end, where ``info["is_success"]`` is the command in force
    judged there (``env.judge``).
    """

    def __init__(self, env, seed: int, protocol=None):
        from actionwords.analysis.stats import ALL_COMBOS
        from actionwords.stream import ProtocolConfig

        super().__init__(env)
        self.protocol = protocol or ProtocolConfig()
        self.rng = component_rng(seed, "baselines.stream.commands")
        self.scenes = all_scenes()
        self.combos = list(ALL_COMBOS)
        self.window = env.unwrapped.config.episode_steps
        self._round: list[tuple[int, int]] = []
        self.scene_index = 0
        self.switch = None
        self.t = 0
        self.length = self.window
        self.steps = self.commands = self.restarts = self.switches = 0

    def _next_pair(self) -> tuple[int, int]:
        if not self._round:
            self._round = [self.combos[k] for k in self.rng.permutation(len(self.combos))]
        return self._round.pop(0)

    def reset(self, *, seed=None, options=None):  # noqa: ARG002 - the stream chooses its own commands
        from actionwords.stream import _switch

        p, rng = self.protocol, self.rng
        a, s = self._next_pair()
        si = int(rng.integers(len(self.scenes)))
        restart = self.commands == 0 or rng.random() < p.train_restart_share
        if restart:
            self.scene_index = si  # a stream keeps its scene: the objects are tidied back, not swapped
        scene = self.scenes[self.scene_index]
        obs, info = self.env.reset(seed=int(rng.integers(2**31)),
                                   options={"action": a, "slot": s, "scene": scene, "arm": None if restart else "keep"})
        self.switch = _switch(rng, p, self.combos, a, s, scene, None) if rng.random() < p.train_switch_share else None
        self.t = 0
        self.length = self.window + (self.switch.step if self.switch is not None else 0)
        self.commands += 1
        self.restarts += int(restart)
        self.switches += int(self.switch is not None)
        return obs, info

    def step(self, action):
        obs, reward, terminated, _, info = self.env.step(action)
        self.t += 1
        self.steps += 1
        info.pop("window_success", None)  # the env's own window is counted from reset, not from a switch
        info.pop("reason", None)
        env = self.env.unwrapped
        if self.switch is not None and self.t == self.switch.step:
            env.set_command(self.switch.action, self.switch.slot, self.switch.target_code)
            obs = env.observe()
        truncated = self.t >= self.length and not terminated
        if truncated:
            verdict = env.judge()
            info["is_success"] = info["window_success"] = bool(verdict.success)
            info["reason"] = verdict.reason
        return obs, reward, terminated, truncated, info


class SB3Actor:
    """An SB3 model as the actor ``rollout`` runs: ``act`` (greedy), ``hidden`` and ``config``."""

    def __init__(self, model):
        import types

        self.model = model
        self.config = types.SimpleNamespace(learn_applied_action=False)  # read only when learning

    def act(self, obs: np.ndarray) -> np.ndarray:
        """``model.predict(obs, deterministic=True)`` without its per-call overhead (the tests hold the two
        equal): SAC ``tanh(mu(latent_pi(obs)))``, PPO ``clip(action_net(policy_net(obs)), -1, 1)``."""
        import torch

        policy = self.model.policy
        with torch.no_grad():
            x = torch.as_tensor(np.asarray(obs, dtype=np.float32)).reshape(1, -1)
            if hasattr(policy, "actor"):  # SAC: a squashed Gaussian's mean, rescaled to the action box
                a = policy.unscale_action(torch.tanh(policy.actor.mu(policy.actor.latent_pi(x))).numpy())
            else:  # PPO: the Gaussian's mean, clipped to the action box
                a = np.clip(policy.action_net(policy.mlp_extractor.policy_net(x)).numpy(),
                            policy.action_space.low, policy.action_space.high)
        return a[0]

    def hidden(self, obs: np.ndarray) -> np.ndarray:
        """The actor network's last hidden layer (PPO: ``mlp_extractor.policy_net``, SAC: ``actor.latent_pi``)."""
        import torch

        policy = self.model.policy
        net = policy.actor.latent_pi if hasattr(policy, "actor") else policy.mlp_extractor.policy_net
        with torch.no_grad():
            x = torch.as_tensor(np.asarray(obs, dtype=np.float32)).reshape(1, -1)
            return net(x).numpy()[0].astype(float)


def stream_evaluation(env, agent, eval_seed: int, per_pair: int = STREAM_EVAL_DEFAULT) -> dict:
    """``benchmarks/stream_probe.py``'s greedy evaluation with its random streams drawn from ``eval_seed``:
    chains of 5 commands from random workspace postures, first commands from the rest region, changed commands."""
    from actionwords import stream as S
    from actionwords.analysis.stats import ALL_COMBOS

    pr, scenes = S.ProtocolConfig(), all_scenes()
    n = stream_eval_sizes(per_pair)
    steps0 = env.steps
    chains = S.run_chains(env, agent, S.stream_plan(ALL_COMBOS, n["chains"], component_rng(eval_seed, "e1"),
                                                    len(scenes), pr.chain_length),
                          pr.chain_length, scenes, component_rng(eval_seed, "e2"), pr)
    rest = S.run_chains(env, agent, S.stream_plan(ALL_COMBOS, n["rest"], component_rng(eval_seed, "e3"), len(scenes)),
                        1, scenes, component_rng(eval_seed, "e4"), pr, start="rest")
    switches = S.run_switches(env, agent, S.stream_plan(ALL_COMBOS, n["switches"], component_rng(eval_seed, "e5"),
                                                        len(scenes)), ALL_COMBOS, scenes, component_rng(eval_seed, "e6"), pr)
    m = S.summarize_commands(chains)
    return {"overall": m["success_rate"], **{a: m["by_action"][a] for a in ACTIONS},
            "rest": S.summarize_commands(rest)["success_rate"],
            "rest_started_in_rest": float(np.mean([r["from_rest"] for r in rest])),
            "switch": S.switch_summary(switches)["success_rate"],
            "chains": S.chain_summary(chains, pr.chain_length)["mean_completed"],
            "toward": m["push_toward_robot_rate"], "by_pair": m["by_pair"], "fails": m["failures_by_reason"],
            "eval_commands": {"chains": len(chains), "rest": len(rest), "switches": len(switches)},
            "eval_env_steps": env.steps - steps0}


class StreamCheckpoints:
    """The stream evaluation every ``every`` training steps, on an env of its own; CPU and wall seconds kept."""

    partial_path: str | None = None
    meta: dict = {}

    def __init__(self, agent, every: int, eval_seed: int, per_pair: int, log=print):
        self.env = CountSteps(stream_env())
        self.agent = agent
        self.every = int(every)
        self.eval_seed, self.per_pair = int(eval_seed), int(per_pair)
        self.curve: list[dict] = []
        self.eval_s = self.eval_cpu_s = 0.0
        self.t0, self.c0 = time.perf_counter(), time.process_time()
        self.log = log
        self.partial = StreamCheckpoints.partial_path

    def __call__(self, steps: int, commands: int) -> None:
        t, c = time.perf_counter(), time.process_time()
        m = stream_evaluation(self.env, self.agent, self.eval_seed, self.per_pair)
        self.eval_s += time.perf_counter() - t
        self.eval_cpu_s += time.process_time() - c
        wall, cpu = time.perf_counter() - self.t0, time.process_time() - self.c0
        rec = {"env_steps": int(steps), "commands": int(commands), **m,
               "wall_s": wall, "cpu_s": cpu, "train_wall_s": wall - self.eval_s, "train_cpu_s": cpu - self.eval_cpu_s}
        self.curve.append(rec)
        if self.partial:
            with open(self.partial, "w") as f:
                json.dump({"curve": self.curve, **StreamCheckpoints.meta}, f)
        self.log(f"  steps={steps:>8d} commands={commands:>6d} overall={m['overall']:.3f} point={m['point']:.2f} "
                 f"touch={m['touch']:.2f} push={m['push']:.2f} rest={m['rest']:.2f} switch={m['switch']:.2f} "
                 f"train cpu {rec['train_cpu_s']:.0f}s wall {rec['train_wall_s']:.0f}s", flush=True)

    def due(self, steps: int) -> bool:
        last = self.curve[-1]["env_steps"] if self.curve else 0
        return steps // self.every > last // self.every


def train_stream_cacla(seed: int, steps: int | None, every: int, eval_seed: int, per_pair: int):
    """``stream.train_stream`` over CACLA's plan of the stored runs (``CACLA_EPISODES_PER_SLOT`` x 3 commands), as
    ``benchmarks/stream_probe.py`` trained it at that budget (the same random streams for a seed); ``steps`` other than
    None resizes the plan to ``ceil(steps / 180)`` commands per slot."""
    from dataclasses import asdict

    from actionwords import stream as S
    from actionwords.cacla import CaclaAgent, training_plan
    from actionwords.config import Config

    cfg = Config()
    if not STREAM["defaults"]:  # --defaults keeps the default plan (``Config().cacla.episodes_per_slot``)
        cfg.cacla.episodes_per_slot = CACLA_EPISODES_PER_SLOT  # as the stored runs were measured
    if steps is not None:
        cfg.cacla.episodes_per_slot = max(1, math.ceil(steps / (3 * cfg.env.episode_steps)))
        print(f"cacla: --steps {steps} resizes the plan to episodes_per_slot={cfg.cacla.episodes_per_slot}",
              file=sys.stderr)
    env = CountSteps(stream_env())
    scenes = all_scenes()
    agent = CaclaAgent(env.observation_space.shape[0], env.action_space.shape[0], cfg.cacla,
                       component_rng(seed, "cacla.init"))
    plan = training_plan(cfg.cacla.episodes_per_slot, component_rng(seed, "cacla.plan"), n_scenes=len(scenes))
    ck = StreamCheckpoints(agent, every, eval_seed, per_pair)
    counts = {"commands": 0, "restarts": 0, "switches": 0}

    def tick(rec: dict) -> None:  # after each training command
        counts["commands"] += 1
        counts["restarts"] += int(rec["restart"])
        counts["switches"] += int("switch" in rec)
        if ck.due(env.steps):
            ck(env.steps, counts["commands"])

    ck(0, 0)
    S.train_stream(env, agent, plan, scenes, component_rng(seed, "cacla.train"), cfg.protocol, progress=tick)
    if ck.curve[-1]["env_steps"] != env.steps:
        ck(env.steps, counts["commands"])
    hyper = {"cacla": asdict(cfg.cacla), "protocol": asdict(cfg.protocol)}
    return ck, env.steps, counts, hyper


def train_stream_sb3(algo: str, seed: int, steps: int, every: int, eval_seed: int, per_pair: int, threads: int,
                     overrides: dict | None = None):
    """An SB3 learner with the library's defaults on ``StreamCommands`` (``overrides``: for tests only)."""
    env = StreamCommands(stream_env(), seed)
    ck, model, hyper = _learn_sb3(algo, env, seed, steps, threads, overrides,
                                  lambda model: StreamCheckpoints(SB3Actor(model), every, eval_seed, per_pair),
                                  lambda: env.commands)
    counts = {"commands": env.commands, "restarts": env.restarts, "switches": env.switches}
    return ck, model.num_timesteps, counts, hyper


def first_reaching_stream(curve: list[dict], goal: float) -> int | None:
    """The env steps of the first checkpoint whose overall chain success is at least ``goal``."""
    for rec in curve:
        if rec["overall"] >= goal:
            return int(rec["env_steps"])
    return None


def run_stream(args, sb3_overrides: dict | None = None) -> dict:
    per_pair = args.eval_per_pair
    StreamCheckpoints.partial_path = args.out + ".partial" if args.out else None
    StreamCheckpoints.meta = {"algo": args.algo, "seed": args.seed, "task": "stream", "planned_steps": args.steps}
    t, c = time.perf_counter(), time.process_time()
    if args.algo == "cacla":
        ck, total, counts, hyper = train_stream_cacla(args.seed, args.steps, args.eval_every, args.eval_seed, per_pair)
    else:
        ck, total, counts, hyper = train_stream_sb3(args.algo, args.seed, args.steps, args.eval_every,
                                                    args.eval_seed, per_pair, args.threads, sb3_overrides)
    wall, cpu = time.perf_counter() - t, time.process_time() - c
    final = ck.curve[-1]
    return {
        "algo": args.algo, "seed": args.seed, "task": "stream", "stages": STREAM["stages"], "stage_offset": STREAM["stage_offset"],
        "defaults": STREAM["defaults"],
        "planned_steps": args.steps, "env_steps": total,
        **{k: v for k, v in counts.items()},
        "eval_every": args.eval_every, "eval_per_pair": per_pair, "eval_sizes": stream_eval_sizes(per_pair),
        "eval_seed": args.eval_seed, "threads": args.threads, "target": "true slot (one-hot)",
        "wall_s": wall, "cpu_s": cpu, "train_wall_s": final["train_wall_s"], "train_cpu_s": final["train_cpu_s"],
        "eval_wall_s": ck.eval_s, "eval_cpu_s": ck.eval_cpu_s,
        "reached": {f"{g:.1f}": first_reaching_stream(ck.curve, g) for g in STREAM_GOALS},
        "final": {k: final[k] for k in ("overall", *ACTIONS, "rest", "switch", "chains", "toward", "by_pair",
                                         "fails", "eval_commands")},
        "curve": ck.curve,
        "hyperparameters": hyper,
        **provenance(args.algo),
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
    streams = [is_stream_file(f) for f in files]
    if any(streams):
        if not all(streams):
            raise SystemExit("--report: stream results (--task stream) and episode results cannot share one table")
        return report_stream([load_stream_result(f) for f in files], png)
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


def stream_name(r: dict, cacla_steps: float | None) -> str:
    """A stream run's learner and budget, e.g. "CACLA (default plan)", "PPO (348k steps, 3.0x CACLA's)"."""
    if r["algo"] == "cacla":
        return "CACLA (default plan)" if r.get("planned_steps") is None else f"CACLA ({r['env_steps'] // 1000}k-step plan)"
    budget = r.get("planned_steps") or r["env_steps"]
    times = f", {budget / cacla_steps:.1f}x CACLA's" if cacla_steps else ""
    name = f"{r['algo'].upper()} ({round(budget / 1000)}k steps{times})"
    if r.get("stopped_at") is not None:
        name += f", stopped at {r['stopped_at'] // 1000}k"
    return name


def load_stream_result(path: str) -> dict:
    """A stream result file, or the checkpoint curve of a stream run stopped before its end (the ``.partial``
    file each checkpoint writes, with no "final"): its last checkpoint stands for its end."""
    with open(path) as fh:
        r = json.load(fh)
    if "final" in r:
        return r
    last = r["curve"][-1]
    return {**r, "env_steps": last["env_steps"], "stopped_at": last["env_steps"],
            "final": {k: last[k] for k in ("overall", *ACTIONS, "rest", "switch", "chains")},
            "reached": {f"{g:.1f}": first_reaching_stream(r["curve"], g) for g in STREAM_GOALS},
            "train_cpu_s": last["train_cpu_s"], "train_wall_s": last["train_wall_s"], "wall_s": last["wall_s"]}


STREAM_COLOURS = {"cacla": "tab:red", "ppo": "tab:green", "sac": "tab:blue"}


def report_stream(runs: list[dict], png: str | None) -> str:
    """The stream table (mean ± sd over seeds) and the success-vs-steps and -vs-CPU-seconds plot."""
    cacla = [r["env_steps"] for r in runs if r["algo"] == "cacla" and r.get("planned_steps") is None]
    cacla_steps = float(np.mean(cacla)) if cacla else None
    groups: dict[str, list[dict]] = {}
    for r in sorted(runs, key=lambda r: (r["algo"] != "cacla", r["algo"], r.get("planned_steps") or 0, r["seed"])):
        groups.setdefault(stream_name(r, cacla_steps), []).append(r)

    def ms(values, fmt="{:.2f}"):
        values = [v for v in values if v is not None]
        if not values:
            return "-"
        if len(values) == 1:
            return fmt.format(values[0])
        return f"{fmt.format(np.mean(values))} ± {fmt.format(np.std(values, ddof=1))}"

    def reach(rs, goal):
        hits = [r["reached"].get(f"{goal:.1f}") for r in rs]
        if all(h is None for h in hits):
            return "not reached"
        return ", ".join(f"{h:,}" if h is not None else "not reached" for h in hits)

    lines = ["| learner (budget) | seeds | env steps | overall | point | touch | push | from rest | changed command "
             "| steps to 0.8 | steps to 0.9 | train CPU s | wall s |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, rs in groups.items():
        f = [r["final"] for r in rs]
        lines.append(
            f"| {name} | {', '.join(str(r['seed']) for r in rs)} | {ms([r['env_steps'] for r in rs], '{:,.0f}')} "
            f"| {ms([x['overall'] for x in f])} | " + " | ".join(ms([x[a] for x in f]) for a in ACTIONS)
            + f" | {ms([x['rest'] for x in f])} | {ms([x['switch'] for x in f])} | {reach(rs, 0.8)} | {reach(rs, 0.9)} "
            f"| {ms([r['train_cpu_s'] for r in rs], '{:,.0f}')} | {ms([r['wall_s'] for r in rs], '{:,.0f}')} |")
    text = "\n".join(lines)
    if png:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(1, 2, figsize=(12, 5.4), sharey=True)
        styles = ["-", "--", ":", "-."]
        seen_algo: dict[str, int] = {}
        top = 0.0
        for name, rs in groups.items():
            algo = rs[0]["algo"]
            ls = styles[seen_algo.get(algo, 0) % len(styles)]
            seen_algo[algo] = seen_algo.get(algo, 0) + 1
            colour = STREAM_COLOURS.get(algo, "k")
            n = min(len(r["curve"]) for r in rs)  # seeds share the checkpoint schedule: mean by checkpoint
            top = max([top] + [c["overall"] for r in rs for c in r["curve"]])
            for ax, key, first in zip(axes, ("env_steps", "train_cpu_s"), (0, 1)):  # log CPU axis: no 0
                for r in rs:
                    ax.plot([c[key] for c in r["curve"][first:]], [c["overall"] for c in r["curve"][first:]],
                            color=colour, ls=ls, lw=0.8, alpha=0.35)
                x = [np.mean([r["curve"][k][key] for r in rs]) for k in range(first, n)]
                y = [np.mean([r["curve"][k]["overall"] for r in rs]) for k in range(first, n)]
                label = f"{name}, " + (f"mean of {len(rs)} seeds" if len(rs) > 1 else f"seed {rs[0]['seed']}")
                ax.plot(x, y, color=colour, ls=ls, lw=2.2, marker="o", ms=3.5, label=label if key == "env_steps" else None)
        ymax = 1.05 if top >= 0.6 else max(0.4, top + 0.08)  # the curves readable; the goals named if off the scale
        for ax, xlabel in zip(axes, ("environment steps of training",
                                     "training CPU seconds, log scale (evaluations left out)")):
            for g in STREAM_GOALS:
                if g < ymax:
                    ax.axhline(g, color="grey", ls="--", lw=0.8)
                    ax.text(1.0, g, f" {g:.1f}", transform=ax.get_yaxis_transform(), color="grey", fontsize=8,
                            va="center")
            if all(g >= ymax for g in STREAM_GOALS):
                ax.text(0.01, 0.98, "the goals 0.8 and 0.9 lie above this scale: no checkpoint reached them",
                        transform=ax.transAxes, color="grey", fontsize=8, va="top")
            ax.set_xlabel(xlabel)
            ax.grid(alpha=0.3, which="both")
        axes[0].set_xlim(left=0)
        axes[1].set_xscale("log")
        if cacla_steps:
            axes[0].axvline(cacla_steps, color="tab:red", ls=":", lw=1)
            axes[0].text(cacla_steps, 0.93, " CACLA's plan", color="tab:red", fontsize=8, va="top",
                         transform=axes[0].get_xaxis_transform())
        axes[0].set_ylabel("greedy success, commands in chains of 5")
        axes[0].set_ylim(-0.01, ymax)
        fig.legend(loc="lower center", ncol=2, fontsize=9, frameon=False)
        fig.suptitle("The command stream (true target slot): success judged at each window's end, "
                     "against training steps and CPU time (thin lines: seeds)", fontsize=10)
        fig.tight_layout(rect=(0, 0.11, 1, 1))
        os.makedirs(os.path.dirname(os.path.abspath(png)), exist_ok=True)
        fig.savefig(png, dpi=110)
        plt.close(fig)
    return text


def is_stream_file(path: str) -> bool:
    with open(path) as fh:
        return json.load(fh).get("task") == "stream"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--algo", choices=["sac", "ppo", "cacla"])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--steps", type=int, default=None,
                   help="environment steps of training (default 72000; --task stream: CACLA's plan, and SB3 "
                        "learners need it)")
    p.add_argument("--eval-every", type=int, default=None,
                   help="environment steps between greedy evaluations (default 6000; --task stream: 1/6 of the "
                        "budget)")
    p.add_argument("--eval-per-pair", type=int, default=None,
                   help="episodes per action-slot pair at each checkpoint (default 4; --task stream: commands in "
                        f"chains per pair, default {STREAM_EVAL_DEFAULT}, with a quarter as many from rest and half "
                        "as many changed)")
    p.add_argument("--final-per-pair", type=int, default=20, help="episodes per pair in the final evaluation")
    p.add_argument("--eval-seed", type=int, default=0, help="seed of the evaluation episodes (same for all learners)")
    p.add_argument("--threads", type=int, default=1, help="torch threads (SB3 learners)")
    p.add_argument("--task", choices=(*TASKS, "stream"), default="fixed40",
                   help="fixed40: 40 steps, judged at the last (the stored baselines); default: today's task; "
                        "stream: the command-stream protocol (actionwords.stream)")
    p.add_argument("--stages", action="store_true",
                   help="--task stream: staged goals without the stage offset (16 inputs, as the runs of "
                        "benchmarks/results/stream-baselines-staged/); without it the paper's 11 inputs and single "
                        "goals, as the runs of benchmarks/results/stream-baselines/")
    p.add_argument("--stage-offset", action="store_true",
                   help="with --stages: the default's stage offset too (19 inputs)")
    p.add_argument("--defaults", action="store_true",
                   help="--task stream: the default env and CACLA's default plan as they are (staged goals, the "
                        "stage offset, the speed governor, 400 commands per slot), as the runs of "
                        "benchmarks/results/stream-baselines-default/")
    p.add_argument("--out", help="result JSON file")
    p.add_argument("--report", nargs="+", metavar="FILE", help="print the table of these result files (and plot)")
    p.add_argument("--png", help="with --report: write the success-vs-steps plot here")
    args = p.parse_args(argv)
    if args.report:
        print(report(args.report, args.png))
        return 0
    if args.algo is None or args.out is None:
        p.error("--algo and --out are required (or --report FILE...)")
    if args.task == "stream":
        if args.algo != "cacla" and args.steps is None:
            p.error("--task stream: SB3 learners need --steps (CACLA's plan takes about 38,800)")
        if args.eval_per_pair is None:
            args.eval_per_pair = STREAM_EVAL_DEFAULT
        if args.eval_every is None:
            args.eval_every = math.ceil((args.steps or STREAM_PLAN_STEPS) / 6)
    else:
        args.steps = 72000 if args.steps is None else args.steps
        args.eval_every = 6000 if args.eval_every is None else args.eval_every
        args.eval_per_pair = 4 if args.eval_per_pair is None else args.eval_per_pair
    if args.task == "fixed40" and args.eval_every % EPISODE_STEPS:
        p.error(f"--eval-every must be a multiple of the episode length ({EPISODE_STEPS})")
    if args.eval_every < 1:
        p.error("--eval-every must be at least 1")
    TASK["name"] = args.task
    if args.stages and args.task != "stream":
        p.error("--stages goes with --task stream")
    STREAM["stages"] = bool(args.stages)
    STREAM["stage_offset"] = bool(args.stage_offset)
    if args.stage_offset and not args.stages:
        p.error("--stage-offset needs --stages")
    if args.defaults and (args.task != "stream" or args.stages):
        p.error("--defaults goes with --task stream, without --stages")
    STREAM["defaults"] = bool(args.defaults)
    if args.algo != "cacla":
        try:
            import stable_baselines3  # noqa: F401
        except ImportError:
            p.error("stable-baselines3 is not installed: pip install -e '.[baselines]'")
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)  # the partial curve goes there too
    result = run_stream(args) if args.task == "stream" else run(args)
    tmp = args.out + ".tmp"
    with open(tmp, "w") as f:
        json.dump(result, f, indent=1)
    os.replace(tmp, args.out)
    if os.path.exists(args.out + ".partial"):
        os.remove(args.out + ".partial")
    fin = result["final"]
    if args.task == "stream":
        print(f"{args.algo} seed {args.seed} (stream): {result['env_steps']} steps, train {result['train_cpu_s']:.0f} "
              f"CPU s ({result['train_wall_s']:.0f} s wall, +{result['eval_wall_s']:.0f} s eval); final overall "
              f"{fin['overall']:.3f} point {fin['point']:.2f} touch {fin['touch']:.2f} push {fin['push']:.2f} "
              f"rest {fin['rest']:.2f} switch {fin['switch']:.2f}; reached {result['reached']}")
        return 0
    print(f"{args.algo} seed {args.seed}: {result['env_steps']} steps in {result['train_wall_s']:.0f} s "
          f"(+{result['eval_wall_s']:.0f} s eval); final success {fin['success_rate']:.3f} "
          f"{fin['by_action']}; reached 90%: {result['reached_90']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
