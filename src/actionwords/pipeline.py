"""The whole model end to end: train the three modules in order, evaluate them, keep a run folder.

Order (Farkas 2011):

1. **Target localizer.** Render the 36 scenes once (``dataset.build``), split the
   216 inputs by a seeded permutation (144 train / 72 test), train the MLP
   (600 epochs), measure train and test accuracy and which inputs it gets wrong.
2. **Action learner.** CACLA on ``ICubTableEnv`` from random postures, over
   ``cacla.training_plan``.  Each training episode has a command word, drawn
   (seeded) between the colour word and the shape word of the object in the
   target slot; with ``experiment.target_source = "localizer"`` the actor's
   TGT-POSITION is the one-hot of the trained localizer's answer for (scene
   image, word), the paper's full pipeline; with ``"truth"`` it is the true slot.
   With ``experiment.train_goal = "attended"`` (default) the episode's reward is
   about the object at the position the actor is given (where the localizer's
   answer is wrong, the robot learns to act where it was told, not elsewhere);
   ``"word"`` keeps the word's own object as the goal.
3. **Evaluation** of the greedy actor from unseen initial postures (its own
   random streams): success by action, by slot and overall, with the true target
   position and with the localizer's; the held-out-pairs actor and the
   changed-command experiment when enabled.
4. **Namer.** Greedy episodes of the trained actor over all 18 commands; at every
   step the input is ``[AL-HID (40), TL-HID (50)]`` (TL-HID of (scene, word),
   the same at every step) and the target the command's sentence code; the
   readout is fitted by pseudo-inverse and tested on new episodes.  A namer with
   the other activation (tanh vs linear) is fitted on the same episodes.

Every random stream is ``seeding.component_rng(config.seed, name)``; evaluation
streams use the evaluation seed (default: the run's seed), so ``evaluate DIR``
reproduces ``metrics.json`` and ``evaluate DIR --seed N`` draws new postures.

A run folder is written atomically: everything goes into ``<out>.partial-XXXX``
beside the target, which is renamed to ``<out>`` only once the ``COMPLETE``
marker is in it, so an interrupted run leaves nothing that looks finished.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import platform
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from actionwords import dataset
from actionwords.cacla import CaclaAgent, evaluate, train, training_plan
from actionwords.config import Config, from_dict, load_config
from actionwords.fileio import atomic_path, write_npz, write_text
from actionwords.lexicon import (
    ACTIONS,
    N_SLOTS,
    OBJECT_WORDS,
    SLOTS,
    Command,
    Scene,
    all_commands,
    all_scenes,
    one_hot,
)
from actionwords.localizer import TargetLocalizer, error_breakdown
from actionwords.namer import ActionNamer, NamingTrace, naming_metrics
from actionwords.seeding import component_rng, component_seed
from actionwords.world.env import OBS_SIZE, ICubTableEnv

#: the marker file of a finished run folder (written last, just before the rename)
COMPLETE = "COMPLETE"
N_JOINT_CHANGES = 4

#: the paper's values (Farkas 2011; Farkas, Malik & Rebrova 2012) where it gives one
PAPER = {
    "localizer.test_accuracy": 0.95,
    "action.success_rate": "sufficient for achieving the task",
    "naming.indecisive_rate": 0.15,
    "naming.verb_onset_step": "a few steps after the movement starts",
    "naming.object_onset_step": "a few steps after the movement starts",
    "naming_comparison.linear.sentence_accuracy": "linear reservoir better than tanh",
}

#: headline metrics (dotted paths into metrics.json), in table order
HEADLINE = (
    "localizer.train_accuracy",
    "localizer.test_accuracy",
    "action.success_rate",
    "action.by_action.point",
    "action.by_action.touch",
    "action.by_action.push",
    "action.by_position.left",
    "action.by_position.middle",
    "action.by_position.right",
    "action.with_truth.success_rate",
    "action.with_localizer.success_rate",
    "action.held_to_end.success_rate",
    "action.held_to_end.by_action.point",
    "action.held_to_end.by_action.touch",
    "action.held_to_end.by_action.push",
    "generalisation.heldout.success_rate",
    "generalisation.heldout.trained_pairs_success_rate",
    "generalisation.switch.success_rate",
    "naming.sentence_accuracy",
    "naming.verb_accuracy",
    "naming.object_accuracy",
    "naming.indecisive_rate",
    "naming.verb_onset_step",
    "naming.object_onset_step",
    "naming_comparison.linear.sentence_accuracy",
    "naming_comparison.tanh.sentence_accuracy",
)


# ---------------------------------------------------------------------------
# Small helpers
# ---------------------------------------------------------------------------


def jsonable(value: Any) -> Any:
    """Plain JSON values: numpy scalars and arrays converted, NaN and infinities -> None."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else None
    return value


def dumps(value: Any) -> str:
    """Deterministic JSON text (no NaN: ``allow_nan=False`` checks it)."""
    return json.dumps(jsonable(value), indent=2, allow_nan=False) + "\n"


def read_json(path: Path, what: str) -> Any:
    try:
        with open(path, encoding="utf-8") as fh:
            return json.load(fh)
    except FileNotFoundError:
        raise ValueError(f"{what} {str(path)!r} is missing") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{what} {str(path)!r} is corrupt ({type(exc).__name__})") from None


def dig(metrics: dict, dotted: str) -> Any:
    """``metrics["a"]["b"]`` for ``"a.b"``; None where a key is missing."""
    node: Any = metrics
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


class Progress:
    """tqdm bars per stage, or nothing (``enabled=False``)."""

    def __init__(self, enabled: bool):
        self.enabled = bool(enabled)

    def bar(self, total: int, desc: str):
        if not self.enabled:
            return _NoBar()
        from tqdm import tqdm

        return tqdm(total=total, desc=desc, unit="", file=sys.stderr, dynamic_ncols=True, leave=True)

    def note(self, text: str) -> None:
        if self.enabled:
            print(text, file=sys.stderr, flush=True)


class _NoBar:
    def update(self, n: int = 1) -> None:
        pass

    def set_postfix_str(self, s: str) -> None:
        pass

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        pass


# ---------------------------------------------------------------------------
# The localizer's answers, looked up by (scene, word)
# ---------------------------------------------------------------------------


@dataclass
class LocalizerTable:
    """What the trained localizer says for every (scene, word): one-hot answer, outputs, TL-HID."""

    scenes: list[Scene]
    codes: np.ndarray  # (n_scenes, 6, 3) one-hot of the winning slot
    outputs: np.ndarray  # (n_scenes, 6, 3)
    hidden: np.ndarray  # (n_scenes, 6, H) TL-HID

    @classmethod
    def build(cls, localizer: TargetLocalizer, data: dataset.LocalizerData) -> "LocalizerTable":
        n = len(data.scenes)
        out = localizer.forward(data.X)
        hid = localizer.hidden(data.X)
        outputs = np.zeros((n, len(OBJECT_WORDS), out.shape[1]))
        hidden = np.zeros((n, len(OBJECT_WORDS), hid.shape[1]))
        outputs[data.scene_index, data.word_index] = out
        hidden[data.scene_index, data.word_index] = hid
        codes = np.eye(out.shape[1])[np.argmax(outputs, axis=2)]
        return cls(list(data.scenes), codes, outputs, hidden)

    def index(self, scene: Scene) -> int:
        return self._index[scene]

    def __post_init__(self) -> None:
        self._index = {s: i for i, s in enumerate(self.scenes)}


class CommandWords:
    """The ``target_code`` callback of ``cacla.train``/``evaluate`` that also gives each episode its word.

    Called once per episode (and once more where the command changes) with
    (scene, action, true slot).  The word is the next of ``planned`` words if
    given, otherwise drawn by ``rng`` between the colour word and the shape word
    of the object in the slot.  Returns the TGT-POSITION the actor sees: the
    localizer's one-hot answer for (scene, word), or the true slot
    (``source="truth"``).  ``words`` logs the words in call order.
    """

    def __init__(self, table: LocalizerTable, source: str, rng: np.random.Generator | None = None,
                 planned: Iterable[str] | None = None):
        self.table, self.source, self.rng = table, source, rng
        self._planned = iter(planned) if planned is not None else None
        self.words: list[str] = []
        self.correct: list[bool] = []  # whether the localizer's answer was the true slot

    def __call__(self, scene: Scene, action: int, slot: int) -> np.ndarray:
        if self._planned is not None:
            word = next(self._planned)
            if scene.slot_of(word) != slot:
                raise RuntimeError(f"planned word {word!r} is not the object in slot {slot} of {scene}")
        else:
            word = scene.colors[slot] if self.rng.random() < 0.5 else scene.shapes[slot]
        self.words.append(word)
        code = self.table.codes[self.table.index(scene), OBJECT_WORDS.index(word)]
        self.correct.append(bool(np.argmax(code) == slot))
        if self.source == "truth":
            return one_hot(slot, N_SLOTS)
        return code.copy()


# ---------------------------------------------------------------------------
# Episodes and their summaries
# ---------------------------------------------------------------------------


def combo_plan(combos: list[tuple[int, int]], per_combo: int, rng: np.random.Generator,
               n_scenes: int) -> list[tuple[int, int, int]]:
    """``per_combo`` episodes (action, slot, scene index) of each pair, scenes drawn by ``rng``."""
    return [(a, s, int(rng.integers(n_scenes))) for a, s in combos for _ in range(per_combo)]


ALL_COMBOS = [(a, s) for a in range(len(ACTIONS)) for s in range(len(SLOTS))]


def run_greedy(env, agent: CaclaAgent, episodes, scenes, rng, target_code, bar, switch=None,
               record: bool = False, chunk: int = 9) -> list[dict]:
    """``cacla.evaluate`` in chunks (so a bar can move); same numbers as one call."""
    results: list[dict] = []
    for start in range(0, len(episodes), chunk):
        part = episodes[start:start + chunk]
        sw = switch[start:start + chunk] if switch is not None else None
        results.extend(evaluate(env, agent, part, scenes, rng, target_code=target_code, switch=sw, record=record))
        bar.update(len(part))
    return results


def _rate(flags: list[bool]) -> float | None:
    return float(np.mean(flags)) if flags else None


def summarize(results: list[dict]) -> dict:
    """Success overall, by action, by (true) slot and by pair; mean final distance and return."""
    ok = [r["success"] for r in results]
    return {
        "success_rate": _rate(ok),
        "by_action": {name: _rate([r["success"] for r in results if r["action"] == a])
                      for a, name in enumerate(ACTIONS)},
        "by_position": {name: _rate([r["success"] for r in results if r["slot"] == s])
                        for s, name in enumerate(SLOTS)},
        "by_pair": {f"{ACTIONS[a]} {SLOTS[s]}": _rate([r["success"] for r in results
                                                        if r["action"] == a and r["slot"] == s])
                    for a, s in ALL_COMBOS if any(r["action"] == a and r["slot"] == s for r in results)},
        "mean_final_distance": float(np.mean([r["final_distance"] for r in results])) if results else None,
        "mean_return": float(np.mean([r["return"] for r in results])) if results else None,
        "eval_episodes": len(results),
    }


def training_summary(curve: list[dict]) -> dict:
    """Success and return over the last fifth of training, overall and by action."""
    tail = curve[-max(1, len(curve) // 5):]
    return {
        "episodes": len(curve),
        "episodes_goal_moved_to_attended_slot": sum(1 for r in curve if "goal_slot" in r),
        "final_fifth_success_rate": _rate([r["success"] for r in tail]),
        "final_fifth_mean_return": float(np.mean([r["return"] for r in tail])) if tail else None,
        "final_fifth_by_action": {name: _rate([r["success"] for r in tail if r["action"] == a])
                                  for a, name in enumerate(ACTIONS)},
    }


def curve_columns(curve: list[dict], words: list[str]) -> dict:
    """A learning curve as columns (compact JSON)."""
    cols = {k: [r[k] for r in curve] for k in ("episode", "action", "slot", "scene", "return", "success",
                                                 "final_distance")}
    cols["word"] = list(words[:len(curve)])
    cols["goal_slot"] = [r.get("goal_slot", r["slot"]) for r in curve]  # the slot the reward was about
    return cols


def namer_inputs(results: list[dict], words: list[str], table: LocalizerTable, scenes: list[Scene]):
    """Per episode: inputs ``[AL-HID | TL-HID]`` (T, 90) and the command executed."""
    inputs, commands = [], []
    for r, word in zip(results, words):
        al_hid = r["al_hid"]
        tl_hid = table.hidden[table.index(scenes[r["scene"]]), OBJECT_WORDS.index(word)]
        inputs.append(np.hstack([al_hid, np.tile(tl_hid, (len(al_hid), 1))]))
        commands.append(Command(ACTIONS[r["action"]], word))
    return inputs, commands


def namer_plan(n: int, rng: np.random.Generator, scenes: list[Scene]) -> tuple[list[tuple[int, int, int]], list[str]]:
    """``n`` episodes cycling through the 18 commands in shuffled rounds, random scenes."""
    commands = all_commands()
    episodes, words = [], []
    while len(episodes) < n:
        for k in rng.permutation(len(commands)):
            if len(episodes) == n:
                break
            cmd = commands[k]
            si = int(rng.integers(len(scenes)))
            episodes.append((cmd.action_index, scenes[si].slot_of(cmd.word), si))
            words.append(cmd.word)
    return episodes, words


def other_activation(activation: str) -> str:
    return "tanh" if activation == "linear" else "linear"


# ---------------------------------------------------------------------------
# Evaluation of a trained model (shared by train and evaluate)
# ---------------------------------------------------------------------------


@dataclass
class Model:
    """The trained networks of a run."""

    config: Config
    localizer: TargetLocalizer
    agent: CaclaAgent
    namers: dict[str, ActionNamer]  # activation -> namer; config.namer.activation is the main one
    agent_heldout: CaclaAgent | None = None

    @property
    def namer(self) -> ActionNamer:
        return self.namers[self.config.namer.activation]


def localizer_metrics(model: Model, data: dataset.LocalizerData, split) -> dict:
    tr, te = split
    tl = model.localizer
    return {
        "train_accuracy": tl.accuracy(data.X[tr], data.Y[tr]),
        "test_accuracy": tl.accuracy(data.X[te], data.Y[te]),
        "n_train": int(len(tr)),
        "n_test": int(len(te)),
        "epochs": model.config.localizer.epochs,
        "test_errors": error_breakdown(tl, data.X[te], data.Y[te], data.word_index[te], data.slot[te]),
    }


def measure(model: Model, data: dataset.LocalizerData, split, eval_seed: int, progress: Progress,
            training: dict | None = None) -> tuple[dict, dict]:
    """Every evaluation of the three modules; returns (metrics, records for the plots)."""
    cfg, ex = model.config, model.config.experiment
    scenes = list(data.scenes)
    table = LocalizerTable.build(model.localizer, data)
    env = ICubTableEnv(cfg.env)
    records: dict[str, Any] = {}
    try:
        metrics: dict[str, Any] = {"seed": cfg.seed, "eval_seed": int(eval_seed), "quick": ex.quick,
                                   "target_source": ex.target_source}
        metrics["localizer"] = localizer_metrics(model, data, split)

        # -- action learner: the same postures and scenes with the true and with the localizer's target
        plan = combo_plan(ALL_COMBOS, ex.eval_episodes_per_combo, component_rng(eval_seed, "eval.plan"), len(scenes))
        conditions = {}
        for source in ("truth", "localizer"):
            words = CommandWords(table, source, component_rng(eval_seed, "eval.words"))
            headline = source == ex.target_source
            with progress.bar(len(plan), f"evaluate actor ({source} target)") as bar:
                results = run_greedy(env, model.agent, plan, scenes, component_rng(eval_seed, "eval.postures"),
                                     words, bar, record=headline)
            conditions[source] = summarize(results)
            conditions[source]["localizer_correct_rate"] = _rate(words.correct)
            if headline:
                records["trajectories"] = trajectory_records(results, words.words, ex.trajectories_per_action,
                                                             env, scenes)
        head = conditions[ex.target_source]
        held_to_end = None
        if cfg.env.terminate_on_success and cfg.env.terminate_actions:  # the same episodes run to the time limit
            hold_env = ICubTableEnv(dataclasses.replace(cfg.env, terminate_on_success=False))
            words = CommandWords(table, ex.target_source, component_rng(eval_seed, "eval.words"))
            with progress.bar(len(plan), "evaluate actor (held to the time limit)") as bar:
                hres = summarize(run_greedy(hold_env, model.agent, plan, scenes,
                                            component_rng(eval_seed, "eval.postures"), words, bar))
            held_to_end = {key: hres[key] for key in ("success_rate", "by_action", "by_position")}
            hold_env.close()
        action = {key: head[key] for key in ("success_rate", "by_action", "by_position")}
        action["episodes_trained"] = (training or {}).get("episodes_trained",
                                                          cfg.cacla.episodes_per_slot * N_SLOTS)
        action["eval_episodes"] = head["eval_episodes"]
        action["target_source"] = ex.target_source
        action["by_pair"] = head["by_pair"]
        action["mean_final_distance"] = head["mean_final_distance"]
        action["with_truth"] = conditions["truth"]
        action["with_localizer"] = conditions["localizer"]
        if held_to_end is not None:
            action["held_to_end"] = held_to_end
        if training and "training" in training:
            action["training"] = training["training"]
        metrics["action"] = action

        # -- generalisation
        gen: dict[str, Any] = {"novel_postures": {"success_rate": head["success_rate"],
                                                  "eval_episodes": head["eval_episodes"]}}
        if ex.heldout and model.agent_heldout is not None:
            held = ex.heldout_pair_indices()
            kept = [c for c in ALL_COMBOS if c not in held]
            hplan = combo_plan(held, ex.eval_episodes_per_combo, component_rng(eval_seed, "eval.heldout.plan"),
                               len(scenes))
            kplan = combo_plan(kept, ex.eval_episodes_per_combo, component_rng(eval_seed, "eval.heldout.kept"),
                               len(scenes))
            with progress.bar(len(hplan) + len(kplan), "evaluate held-out actor") as bar:
                hres = run_greedy(env, model.agent_heldout, hplan, scenes,
                                  component_rng(eval_seed, "eval.heldout.postures"),
                                  CommandWords(table, ex.target_source, component_rng(eval_seed, "eval.heldout.words")),
                                  bar)
                kres = run_greedy(env, model.agent_heldout, kplan, scenes,
                                  component_rng(eval_seed, "eval.heldout.kept_postures"),
                                  CommandWords(table, ex.target_source, component_rng(eval_seed, "eval.heldout.kwords")),
                                  bar)
            hs = summarize(hres)
            full = [head["by_pair"].get(f"{ACTIONS[a]} {SLOTS[s]}") for a, s in held]
            gen["heldout"] = {
                "pairs": [f"{ACTIONS[a]} {SLOTS[s]}" for a, s in held],
                "success_rate": hs["success_rate"],
                "by_pair": hs["by_pair"],
                "trained_pairs_success_rate": summarize(kres)["success_rate"],
                "full_actor_success_rate": _rate([f for f in full if f is not None]) if all(
                    f is not None for f in full) else None,
                "eval_episodes": hs["eval_episodes"],
            }
        if ex.switch:
            srng = component_rng(eval_seed, "eval.switch.plan")
            splan = combo_plan(ALL_COMBOS, ex.eval_episodes_per_combo, srng, len(scenes))
            switch = []
            for a, s, _ in splan:
                others = [c for c in ALL_COMBOS if c != (a, s)]
                switch.append(others[int(srng.integers(len(others)))])
            with progress.bar(len(splan), "evaluate changed commands") as bar:
                sres = run_greedy(env, model.agent, splan, scenes, component_rng(eval_seed, "eval.switch.postures"),
                                  CommandWords(table, ex.target_source, component_rng(eval_seed, "eval.switch.words")),
                                  bar, switch=switch)
            kinds = {"action": [], "slot": [], "both": []}
            for r in sres:
                same_a, same_s = r["new_action"] == r["action"], r["new_slot"] == r["slot"]
                kinds["slot" if same_a else "action" if same_s else "both"].append(r["success"])
            gen["switch"] = {
                "success_rate": _rate([r["success"] for r in sres]),
                "by_change": {k: _rate(v) for k, v in kinds.items()},
                "by_new_action": {name: _rate([r["success"] for r in sres if r["new_action"] == a])
                                  for a, name in enumerate(ACTIONS)},
                "eval_episodes": len(sres),
            }
        metrics["generalisation"] = gen

        # -- namer, on new episodes
        nplan, nwords = namer_plan(ex.namer_test_episodes, component_rng(eval_seed, "eval.namer.plan"), scenes)
        with progress.bar(len(nplan), "evaluate namer") as bar:
            nres = run_greedy(env, model.agent, nplan, scenes, component_rng(eval_seed, "eval.namer.postures"),
                              CommandWords(table, ex.target_source, planned=nwords), bar, record=True)
        inputs, commands = namer_inputs(nres, nwords, table, scenes)
        naming = naming_metrics(model.namer, inputs, commands)
        naming["n_train_episodes"] = ex.namer_train_episodes
        naming["n_test_episodes"] = len(inputs)
        naming["actor_success_rate"] = _rate([r["success"] for r in nres])
        naming["activation"] = cfg.namer.activation
        metrics["naming"] = naming
        comparison = {}
        for act, namer in model.namers.items():
            m = naming if act == cfg.namer.activation else naming_metrics(namer, inputs, commands)
            comparison[act] = {k: m[k] for k in ("sentence_accuracy", "verb_accuracy", "object_accuracy",
                                                 "indecisive_rate", "verb_onset_step", "object_onset_step")}
        metrics["naming_comparison"] = comparison
        records["namer"] = namer_records(model.namers, nres, inputs, commands, scenes)
        metrics["paper"] = PAPER
    finally:
        env.close()
    return jsonable(metrics), records


def trajectory_records(results: list[dict], words: list[str], per_action: int, env, scenes) -> dict:
    """A few hand trajectories per action (round-robin over slots) for the plots."""
    chosen = []
    for a in range(len(ACTIONS)):
        by_slot = {s: [i for i, r in enumerate(results) if r["action"] == a and r["slot"] == s]
                   for s in range(len(SLOTS))}
        for j in range(per_action):
            pool = by_slot[j % len(SLOTS)]
            if j // len(SLOTS) < len(pool):
                chosen.append(pool[j // len(SLOTS)])
    T = max((len(results[i]["hand"]) for i in chosen), default=1)
    hand = np.full((len(chosen), T, 3), np.nan)
    for k, i in enumerate(chosen):
        hand[k, :len(results[i]["hand"])] = results[i]["hand"]
    return {
        "hand": hand,
        "action": np.array([results[i]["action"] for i in chosen], dtype=int),
        "slot": np.array([results[i]["slot"] for i in chosen], dtype=int),
        "success": np.array([results[i]["success"] for i in chosen], dtype=bool),
        "word": np.array([words[i] for i in chosen], dtype=str),
        "scene": np.array([str(scenes[results[i]["scene"]]) for i in chosen], dtype=str),
        "slot_xy": np.asarray(env.world.slot_xy, dtype=float),
        "table_height": np.array(float(env.world.table_height)),
    }


def namer_records(namers: dict[str, ActionNamer], results, inputs, commands, scenes) -> dict:
    """The namer's outputs over one test episode per action (each namer)."""
    chosen = []
    for a in range(len(ACTIONS)):
        idx = [i for i, r in enumerate(results) if r["action"] == a]
        if idx:
            chosen.append(idx[0])
    rec: dict[str, Any] = {
        "command": np.array([str(commands[i]) for i in chosen], dtype=str),
        "scene": np.array([str(scenes[results[i]["scene"]]) for i in chosen], dtype=str),
        "success": np.array([results[i]["success"] for i in chosen], dtype=bool),
        "units": np.array(ACTIONS + OBJECT_WORDS, dtype=str),
    }
    for act, namer in namers.items():  # episodes end at success, so their lengths differ: NaN after the end
        outs = [namer.outputs(inputs[i]) for i in chosen]
        arr = np.full((len(outs), max((len(y) for y in outs), default=0), len(ACTIONS) + len(OBJECT_WORDS)), np.nan)
        for i, y in enumerate(outs):
            arr[i, : len(y)] = y
        rec[f"outputs_{act}"] = arr
    return rec


# ---------------------------------------------------------------------------
# Training
# ---------------------------------------------------------------------------


def default_run_dir(seed: int, root: str | os.PathLike = "runs") -> Path:
    return Path(root) / f"seed{seed}-{time.strftime('%Y%m%d-%H%M%S')}"


def _check_target(out: Path) -> None:
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise ValueError(f"output folder {str(out)!r} already exists and is not empty; choose another --out")


def train_actor(env, config: Config, table: LocalizerTable, scenes, progress: Progress, name: str,
                combos=None, desc: str = "train actor (CACLA)"):
    """One CACLA actor on its plan; returns (agent, curve, words)."""
    seed, ex = config.seed, config.experiment
    agent = CaclaAgent(OBS_SIZE, N_JOINT_CHANGES, config.cacla, component_rng(seed, f"{name}.init"))
    plan = training_plan(config.cacla.episodes_per_slot, component_rng(seed, f"{name}.plan"), n_scenes=len(scenes),
                         combos=combos, shares=config.cacla.action_shares)
    words = CommandWords(table, ex.target_source, component_rng(seed, f"{name}.words"))
    with progress.bar(len(plan), desc) as bar:
        window: list[bool] = []

        def tick(rec: dict) -> None:
            window.append(bool(rec["success"]))
            del window[:-50]
            bar.update(1)
            bar.set_postfix_str(f"success(last 50)={np.mean(window):.2f}")

        curve = train(env, agent, plan, scenes, component_rng(seed, f"{name}.train"), target_code=words,
                      progress=tick, attend=ex.train_goal == "attended")
    return agent, curve, words.words


def train_run(config: Config, out_dir: str | os.PathLike | None = None, progress: bool = True) -> Path:
    """Train the three modules, evaluate, write the run folder atomically; returns its path.

    Everything is built in ``<out>.partial-XXXX`` beside ``out``; on any exception
    (Ctrl-C included) that folder is removed, so only finished runs ever carry
    the name ``out`` (and the ``COMPLETE`` marker).
    """
    config = from_dict(config.to_dict())  # validated copy
    out = Path(out_dir) if out_dir is not None else default_run_dir(config.seed)
    _check_target(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f"{out.name}.partial-", dir=out.parent))
    prog = Progress(progress)
    t_start = time.time()
    timings: dict[str, float] = {}
    try:
        seed, ex = config.seed, config.experiment
        write_text(tmp / "config.json", config.to_json())

        # 1. target localizer
        t0 = time.time()
        with prog.bar(36, "render scenes") as bar:
            data = dataset.build(config.vision, progress=lambda: bar.update(1))
        split = data.split(component_rng(seed, "localizer.split"), n_train=ex.n_train)
        tr, te = split
        localizer = TargetLocalizer(dataset.N_INPUT, N_SLOTS, config.localizer, component_rng(seed, "localizer.init"))
        with prog.bar(config.localizer.epochs, "train localizer") as bar:
            history = localizer.fit(data.X[tr], data.Y[tr], component_rng(seed, "localizer.train"),
                                    X_test=data.X[te], Y_test=data.Y[te], progress=lambda epoch: bar.update(1))
        localizer.save(tmp / "localizer.npz")
        table = LocalizerTable.build(localizer, data)
        scenes = list(data.scenes)
        timings["localizer_s"] = time.time() - t0

        # 2. action learner (and the held-out-pairs actor)
        t0 = time.time()
        env = ICubTableEnv(config.env)
        try:
            agent, curve, words = train_actor(env, config, table, scenes, prog, "cacla")
            agent.save(tmp / "actor_critic.npz")
            curves: dict[str, Any] = {"localizer": history, "action": curve_columns(curve, words)}
            agent_heldout = None
            if ex.heldout:
                held = ex.heldout_pair_indices()
                kept = [c for c in ALL_COMBOS if c not in held]
                agent_heldout, hcurve, hwords = train_actor(env, config, table, scenes, prog, "heldout", combos=kept,
                                                            desc="train held-out actor")
                agent_heldout.save(tmp / "actor_critic_heldout.npz")
                curves["heldout_action"] = curve_columns(hcurve, hwords)
            write_text(tmp / "learning_curve.json", dumps(curves))
            timings["action_s"] = time.time() - t0

            # 3. namer: greedy episodes of the trained actor over all commands
            t0 = time.time()
            nplan, nwords = namer_plan(ex.namer_train_episodes, component_rng(seed, "namer.plan"), scenes)
            with prog.bar(len(nplan), "namer episodes") as bar:
                nres = run_greedy(env, agent, nplan, scenes, component_rng(seed, "namer.postures"),
                                  CommandWords(table, ex.target_source, planned=nwords), bar, record=True)
        finally:
            env.close()
        inputs, commands = namer_inputs(nres, nwords, table, scenes)
        targets = [c.sentence_code() for c in commands]
        namers = {}
        for act in (config.namer.activation, other_activation(config.namer.activation)):
            ncfg = dataclasses.replace(config.namer, activation=act)
            namer = ActionNamer(inputs[0].shape[1], ncfg, component_rng(seed, "namer"))
            namer.fit(inputs, targets)
            namer.save(tmp / ("namer.npz" if act == config.namer.activation else f"namer_{act}.npz"))
            namers[act] = namer
        timings["namer_s"] = time.time() - t0

        # 4. evaluation
        t0 = time.time()
        model = Model(config, localizer, agent, namers, agent_heldout)
        training = {"episodes_trained": len(curve), "training": training_summary(curve)}
        metrics, records = measure(model, data, split, seed, prog, training)
        write_text(tmp / "metrics.json", dumps(metrics))
        write_npz(tmp / "trajectories.npz", **records["trajectories"])
        write_npz(tmp / "namer_outputs.npz", **records["namer"])
        timings["evaluation_s"] = time.time() - t0

        # 5. plots and report, from the files just written
        t0 = time.time()
        from actionwords import report

        report.build(tmp, require_complete=False, name=out.name)
        timings["report_s"] = time.time() - t0
        timings["total_s"] = time.time() - t_start
        write_text(tmp / "timings.json", dumps({k[:-2]: round(v, 3) for k, v in timings.items()}))
        write_text(tmp / "run.json", dumps(run_info(out)))
        write_text(tmp / COMPLETE, f"finished {time.strftime('%Y-%m-%d %H:%M:%S')}\n")
        _usual_permissions(tmp)
        _check_target(out)
        if out.exists():
            out.rmdir()  # an empty folder given as --out
        os.rename(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out


def _usual_permissions(folder: Path) -> None:
    """Temporary files and folders are private (0600/0700); a run folder gets the umask's usual modes."""
    mask = os.umask(0)
    os.umask(mask)
    for root, dirs, files in os.walk(folder):
        os.chmod(root, 0o777 & ~mask)
        for f in files:
            os.chmod(os.path.join(root, f), 0o666 & ~mask)


def run_info(out: Path) -> dict:
    """What is not deterministic (kept out of metrics.json): when, where, how long, which versions."""
    import mujoco

    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5,
                                cwd=Path(__file__).resolve().parent).stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        commit = None
    return {
        "run_dir": str(out),
        "finished": time.strftime("%Y-%m-%d %H:%M:%S"),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "mujoco": mujoco.__version__,
        "platform": platform.platform(),
        "git_commit": commit,
        "argv": sys.argv,
    }


# ---------------------------------------------------------------------------
# Loading and re-evaluating a run folder
# ---------------------------------------------------------------------------


@dataclass
class Run:
    path: Path
    model: Model
    metrics: dict

    @property
    def config(self) -> Config:
        return self.model.config


def check_run_dir(run_dir: str | os.PathLike, require_complete: bool = True) -> Path:
    path = Path(run_dir)
    if not path.exists():
        raise ValueError(f"run folder {str(path)!r} does not exist")
    if not path.is_dir():
        raise ValueError(f"{str(path)!r} is not a run folder")
    if require_complete and not (path / COMPLETE).is_file():
        raise ValueError(f"{str(path)!r} is not a finished run folder (no {COMPLETE} marker: "
                         "interrupted, still training, or not a run)")
    return path


#: keys added after run folders were first written, with the value that reproduces such an older run:
#: episodes that end at success (third session), the pointing funnel and the attended goal (fifth session),
#: the actor learning the applied action (sixth session; variance_scaled was always written)
LEGACY_DEFAULTS = ((("env", "terminate_on_success"), False),
                   (("env", "reward", "point_cone"), 0.0),
                   (("experiment", "train_goal"), "word"),
                   (("cacla", "learn_applied_action"), False))


def _with_missing(values: dict, path: tuple[str, ...], old) -> dict:
    """``values`` with the key at ``path`` set to ``old`` where it is missing but its section is there."""
    head, *rest = path
    if not rest:
        return values if head in values else {**values, head: old}
    section = values.get(head)
    if not isinstance(section, dict):
        return values
    return {**values, head: _with_missing(section, tuple(rest), old)}


def load_config_file(path: Path) -> Config:
    values = read_json(path, "run config")
    if not isinstance(values, dict):
        raise ValueError(f"run config {str(path)!r} is corrupt (not an object)")
    for key, old in LEGACY_DEFAULTS:
        values = _with_missing(values, key, old)
    try:
        return from_dict(values)
    except ValueError as exc:
        raise ValueError(f"run config {str(path)!r} is invalid: {exc}") from None


def load_run(run_dir: str | os.PathLike) -> Run:
    """A finished run folder's config and networks; ``ValueError`` (one line) if missing or corrupt."""
    path = check_run_dir(run_dir)
    config = load_config_file(path / "config.json")
    localizer = TargetLocalizer.load(path / "localizer.npz", n_in=dataset.N_INPUT, n_out=N_SLOTS)
    agent = _load_agent(path / "actor_critic.npz")
    namers = {config.namer.activation: ActionNamer.load(path / "namer.npz")}
    other = other_activation(config.namer.activation)
    if (path / f"namer_{other}.npz").exists():
        namers[other] = ActionNamer.load(path / f"namer_{other}.npz")
    n_in = localizer.config.hidden + config.cacla.actor_hidden
    for act, namer in namers.items():
        if namer.n_inputs != n_in:
            raise ValueError(f"{str(path)!r}: the {act} namer takes {namer.n_inputs} inputs, expected {n_in}")
    heldout = None
    if config.experiment.heldout:
        heldout = _load_agent(path / "actor_critic_heldout.npz")
    metrics = read_json(path / "metrics.json", "metrics file")
    if not isinstance(metrics, dict):
        raise ValueError(f"metrics file {str(path / 'metrics.json')!r} is corrupt")
    return Run(path, Model(config, localizer, agent, namers, heldout), metrics)


def _load_agent(path: Path) -> CaclaAgent:
    if not path.exists():
        raise ValueError(f"action learner weights {str(path)!r} are missing")
    agent = CaclaAgent.load(path)
    if (agent.n_obs, agent.n_act) != (OBS_SIZE, N_JOINT_CHANGES):
        raise ValueError(f"{str(path)!r}: actor of shape {agent.n_obs}->{agent.n_act}, "
                         f"expected {OBS_SIZE}->{N_JOINT_CHANGES}")
    return agent


def evaluate_run(run_dir: str | os.PathLike, seed: int | None = None, progress: bool = False) -> dict:
    """Every evaluation again on a trained run (postures from ``seed``; default the run's, which reproduces
    ``metrics.json``).  Writes nothing."""
    run = load_run(run_dir)
    cfg = run.config
    eval_seed = cfg.seed if seed is None else int(seed)
    if not 0 <= eval_seed < 2**32:
        raise ValueError(f"--seed must be in [0, 2**32), got {eval_seed}")
    prog = Progress(progress)
    with prog.bar(36, "render scenes") as bar:
        data = dataset.build(cfg.vision, progress=lambda: bar.update(1))
    split = data.split(component_rng(cfg.seed, "localizer.split"), n_train=cfg.experiment.n_train)
    training = {"episodes_trained": dig(run.metrics, "action.episodes_trained")}
    if isinstance(dig(run.metrics, "action.training"), dict):
        training["training"] = run.metrics["action"]["training"]
    metrics, _ = measure(run.model, data, split, eval_seed, prog, training)
    return metrics


# ---------------------------------------------------------------------------
# One episode of one command
# ---------------------------------------------------------------------------


def act(run: Run, command: str, scene: str | None = None, seed: int | None = None,
        video: str | os.PathLike | None = None, video_size: tuple[int, int] = (384, 288)) -> dict:
    """Run the trained robot on one command in one scene; what the namer says at each step.

    The localizer reads the rendered scene and the command's object word; the
    actor runs one greedy episode from a posture drawn by ``seed``; the namer
    names it.  ``video``: an MP4 (or GIF) of the episode from the overview
    camera with the namer's current words on the frames.
    """
    cfg = run.config
    cmd = Command.parse(command)
    seed = cfg.seed if seed is None else int(seed)
    if not 0 <= seed < 2**32:
        raise ValueError(f"--seed must be in [0, 2**32), got {seed}")
    if scene is None:
        scenes = all_scenes()
        the_scene = scenes[int(component_rng(seed, "act.scene").integers(len(scenes)))]
    else:
        the_scene = Scene.parse(scene)
    if video is not None:
        video = Path(video)
        if video.suffix.lower() not in (".mp4", ".gif"):
            raise ValueError(f"--video {str(video)!r} must end in .mp4 or .gif")
        if not video.parent.is_dir():
            raise ValueError(f"--video: folder {str(video.parent)!r} does not exist")
    data = dataset.build(cfg.vision, scenes=[the_scene])
    x = dataset.localizer_input(data.images[0], the_scene, cmd.word)
    tl_out = run.model.localizer.forward(x)
    tl_hid = run.model.localizer.hidden(x)
    true_slot = the_scene.slot_of(cmd.word)
    seen_slot = int(np.argmax(tl_out))
    code = one_hot(true_slot if cfg.experiment.target_source == "truth" else seen_slot, N_SLOTS)

    env = ICubTableEnv(cfg.env)
    frames: list[np.ndarray] = []
    try:
        obs, info = env.reset(seed=component_seed(seed, "act.posture"),
                              options={"scene": the_scene, "action": cmd.action_index, "slot": true_slot,
                                       "target_code": code})
        if video is not None:
            frames.append(env.render_view("overview", *video_size))
        al_hid = []
        for _ in range(cfg.env.episode_steps):
            al_hid.append(run.model.agent.hidden(obs))
            obs, _, terminated, truncated, info = env.step(run.model.agent.act(obs))
            if video is not None:
                frames.append(env.render_view("overview", *video_size))
            if terminated or truncated:
                break
        success = bool(info["is_success"])
        final_distance = float(info["hand_to_goal"])
        target_moved = float(info.get("target_displacement", float("nan")))
    finally:
        env.close()
    inputs = np.hstack([np.array(al_hid), np.tile(tl_hid, (len(al_hid), 1))])
    trace = run.model.namer.name(inputs)
    result = {
        "command": str(cmd),
        "scene": str(the_scene),
        "seed": seed,
        "success": success,
        "steps": len(al_hid),
        "sentence": trace.sentence,
        "trace": trace.to_json(),
        "target_slot": SLOTS[true_slot],
        "localizer_slot": SLOTS[seen_slot],
        "localizer_output": [float(v) for v in tl_out],
        "target_source": cfg.experiment.target_source,
        "final_distance": final_distance,
        "target_displacement": target_moved,
    }
    if video is not None:
        result["video"] = str(write_video(video, frames, trace, str(cmd), success))
    return jsonable(result)


def write_video(path: Path, frames: list[np.ndarray], trace: NamingTrace, command: str, success: bool,
                fps: int = 10) -> Path:
    """Frames with the command and the namer's current words; MP4 (imageio-ffmpeg) or GIF. Atomic."""
    import cv2
    import imageio.v2 as imageio

    annotated = []
    for t, frame in enumerate(frames):
        img = np.ascontiguousarray(frame.copy())
        lines = [f"command: {command}"]
        if t == 0:
            lines.append("namer: ...")
        else:
            k = min(t - 1, len(trace.verbs) - 1)
            lines.append(f"namer: {trace.verbs[k]} ({trace.verb_values[k]:.2f}) "
                         f"{trace.objects[k]} ({trace.object_values[k]:.2f})")
        lines.append(f"step {t}/{len(frames) - 1}")
        if t == len(frames) - 1:
            lines.append("SUCCESS" if success else "FAILED")
        for i, text in enumerate(lines):
            y = 22 + 22 * i
            cv2.putText(img, text, (10, y), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (0, 0, 0), 3, cv2.LINE_AA)
            cv2.putText(img, text, (10, y), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (255, 255, 255), 1, cv2.LINE_AA)
        annotated.append(img)
    if path.suffix.lower() == ".mp4":
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError:
            path = path.with_suffix(".gif")  # no ffmpeg: a GIF instead, said in the result
    with atomic_path(path) as tmp:
        if path.suffix.lower() == ".mp4":
            with imageio.get_writer(tmp, format="FFMPEG", fps=fps, macro_block_size=8) as writer:
                for img in annotated:
                    writer.append_data(img)
        else:
            imageio.mimsave(tmp, annotated, format="GIF", duration=1.0 / fps, loop=0)
    return path


# ---------------------------------------------------------------------------
# Many seeds
# ---------------------------------------------------------------------------

class SweepFailed(Exception):
    """Some seeds of a sweep did not finish (the summary of the others is written)."""


#: two-sided 95% t quantiles t_{0.975, df}, df = 1..30 (beyond: the normal's 1.96 is within 2%)
T_975 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145,
         2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048,
         2.045, 2.042)


def t_quantile(df: int) -> float:
    if df < 1:
        return float("nan")
    return T_975[df - 1] if df <= len(T_975) else 1.96 + 2.4 / df  # close to the exact value for df > 30


def mean_ci(values: list[float]) -> dict:
    """Mean, sample standard deviation and the 95% t confidence interval of the mean."""
    v = np.array([x for x in values if x is not None], dtype=float)
    n = len(v)
    if n == 0:
        return {"n": 0, "mean": None, "std": None, "ci95": [None, None]}
    mean = float(v.mean())
    if n == 1:
        return {"n": 1, "mean": mean, "std": None, "ci95": [None, None]}
    sd = float(v.std(ddof=1))
    half = t_quantile(n - 1) * sd / math.sqrt(n)
    return {"n": n, "mean": mean, "std": sd, "ci95": [mean - half, mean + half]}


def summarize_runs(metrics_list: list[dict], seeds: list[int], keys: tuple[str, ...] = HEADLINE) -> dict:
    table = {}
    for key in keys:
        stats = mean_ci([dig(m, key) for m in metrics_list])
        stats["paper"] = PAPER.get(key)
        stats["values"] = [dig(m, key) for m in metrics_list]
        table[key] = stats
    return {"seeds": seeds, "n_runs": len(metrics_list), "metrics": table}


def summary_markdown(summary: dict, command: str) -> str:
    def fmt(v) -> str:
        return "–" if v is None else f"{v:.3f}"

    lines = [f"# actionwords: {summary['n_runs']} seeds ({', '.join(map(str, summary['seeds']))})", "",
             f"Made by `{command}`.", "",
             "| metric | mean | std | 95% CI | paper |", "|---|---|---|---|---|"]
    for key, s in summary["metrics"].items():
        lo, hi = s["ci95"]
        ci = "–" if lo is None else f"[{lo:.3f}, {hi:.3f}]"
        paper = s["paper"]
        paper = "" if paper is None else (f"{paper:.2f}" if isinstance(paper, float) else str(paper))
        lines.append(f"| {key} | {fmt(s['mean'])} | {fmt(s['std'])} | {ci} | {paper} |")
    failed = summary.get("failed") or []
    if failed:
        lines += ["", f"Failed seeds (not in the table): {', '.join(map(str, failed))}."]
    lines += ["", "Onset steps count from 0 (the first step of the episode); CI: mean +- t(0.975, n-1) sd / sqrt(n).",
              ""]
    return "\n".join(lines)


def sweep(n_seeds: int, jobs: int = 1, out_dir: str | os.PathLike | None = None, quick: bool = False,
          config_file: str | os.PathLike | None = None, first_seed: int = 0, progress: bool = True) -> Path:
    """Train seeds ``first_seed .. first_seed + n_seeds - 1`` in parallel processes, ``jobs`` at a time;
    write ``summary.md`` and ``summary.json``.  Returns the sweep folder."""
    if n_seeds < 1:
        raise ValueError("--seeds must be >= 1")
    if jobs < 1:
        raise ValueError("--jobs must be >= 1")
    if config_file is not None:
        load_config(config_file)  # refuse a bad config before starting anything
    out = Path(out_dir) if out_dir is not None else Path("runs") / f"sweep-{time.strftime('%Y%m%d-%H%M%S')}"
    out.mkdir(parents=True, exist_ok=True)
    seeds = list(range(first_seed, first_seed + n_seeds))
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    for s in seeds:  # a finished seed is reused only if it was trained with this sweep's configuration
        run_dir = out / f"seed{s}"
        if (run_dir / COMPLETE).is_file():
            wanted = json.loads(json.dumps(load_config(config_file, seed=s, quick_budget=quick).to_dict()))
            if read_json(run_dir / "config.json", "config file") != wanted:
                raise ValueError(f"{run_dir} was trained with another configuration than this sweep's; "
                                 "use a new --out folder")
    pending = list(seeds)
    running: dict[int, tuple[subprocess.Popen, Any]] = {}
    failed: list[int] = []
    prog = Progress(progress)
    bar = prog.bar(len(seeds), f"sweep ({jobs} at a time)")
    try:
        while pending or running:
            while pending and len(running) < jobs:
                s = pending.pop(0)
                run_dir = out / f"seed{s}"
                if (run_dir / COMPLETE).is_file():  # done by an earlier sweep with this configuration
                    bar.update(1)
                    continue
                if run_dir.exists():
                    shutil.rmtree(run_dir)
                for stale in out.glob(f"seed{s}.partial-*"):  # left by a killed child
                    shutil.rmtree(stale, ignore_errors=True)
                cmd = [sys.executable, "-m", "actionwords", "train", "--seed", str(s), "--out", str(run_dir),
                       "--no-progress"]
                if quick:
                    cmd.append("--quick")
                if config_file is not None:
                    cmd += ["--config", str(config_file)]
                log = open(out / f"seed{s}.log", "w", encoding="utf-8")
                running[s] = (subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env), log)
            time.sleep(0.2)
            for s, (proc, log) in list(running.items()):
                if proc.poll() is not None:
                    log.close()
                    if proc.returncode != 0:
                        failed.append(s)
                    del running[s]
                    bar.update(1)
    except BaseException:
        for proc, log in running.values():
            proc.send_signal(signal.SIGINT)  # a child cleans up its partial folder on Ctrl-C
        for proc, log in running.values():
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
            log.close()
        raise
    finally:
        bar.close()
    done, metrics_list = [], []
    for s in seeds:
        if s in failed:
            continue
        try:
            metrics_list.append(read_json(out / f"seed{s}" / "metrics.json", "metrics file"))
            done.append(s)
        except ValueError:
            failed.append(s)
    summary = summarize_runs(metrics_list, done)
    summary["failed"] = sorted(failed)
    command = "actionwords sweep --seeds {}{}{}{}{}".format(
        n_seeds, f" --first-seed {first_seed}" if first_seed else "", f" --jobs {jobs}" if jobs != 1 else "",
        " --quick" if quick else "", f" --config {config_file}" if config_file else "")
    summary["command"] = command
    write_text(out / "summary.json", dumps(summary))
    write_text(out / "summary.md", summary_markdown(summary, command))
    if failed:
        raise SweepFailed(f"seeds {', '.join(map(str, sorted(failed)))} failed (see {out}/seed<N>.log); "
                           f"summary of the others in {out}/summary.md")
    return out
