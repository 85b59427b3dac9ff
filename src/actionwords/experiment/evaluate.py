"""Evaluation of a trained model: every measurement of ``metrics.json``, shared by ``train`` and ``evaluate``.

``measure`` runs, from unseen initial postures (streams of the evaluation seed),
the greedy actor told the true and the localizer's target position, the same
episodes held to the time limit, the held-out-pairs actor, the changed-command
experiment and the namers on new episodes, each part in an env of its own (so the
parts may run side by side, ``jobs``).  ``evaluate_run`` does it again on a
run folder; with the run's own seed it reproduces ``metrics.json``.
"""

from __future__ import annotations

import dataclasses
import os
from typing import Any

import numpy as np

from actionwords import dataset
from actionwords.analysis.stats import PAPER, _rate, summarize
from actionwords.cacla import evaluate
from actionwords.config import Config
from actionwords.experiment.commands import CommandWords, LocalizerTable, combo_plan, namer_inputs, namer_plan
from actionwords.experiment.jobs import Jobs, resolve, worker_progress
from actionwords.experiment.records import trajectory_records
from actionwords.experiment.runs import Model, load_run
from actionwords.experiment.stream_eval import heldout_pairs, measure_stream
from actionwords.jsonio import dig, jsonable
from actionwords.localizer import error_breakdown
from actionwords.namer import ActionNamer, naming_metrics
from actionwords.progress import Progress
from actionwords.seeding import component_rng
from actionwords.verb_split import Learner
from actionwords.world.env import ICubTableEnv


def run_greedy(env, agent: Learner, episodes, scenes, rng, target_code, bar, switch=None,
               record: bool = False, chunk: int = 9) -> list[dict]:
    """``cacla.evaluate`` in chunks (so a bar can move); same numbers as one call."""
    results: list[dict] = []
    for start in range(0, len(episodes), chunk):
        part = episodes[start:start + chunk]
        sw = switch[start:start + chunk] if switch is not None else None
        results.extend(evaluate(env, agent, part, scenes, rng, target_code=target_code, switch=sw, record=record))
        bar.update(len(part))
    return results


def localizer_metrics(model: Model, data: dataset.LocalizerData, split) -> dict:
    tr, te = split
    tl = model.localizer
    return {
        "train_accuracy": tl.accuracy(data.X[tr], data.Y[tr]),
        "test_accuracy": tl.accuracy(data.X[te], data.Y[te]),
        "n_train": int(len(tr)),
        "n_test": int(len(te)),
        "epochs": model.config.localizer.epochs,
        "test_errors": error_breakdown(tl, data.X[te], data.Y[te], data.word_index[te], data.slot[te],
                                       model.vocab),
    }


def measure(model: Model, data: dataset.LocalizerData, split, eval_seed: int, progress: Progress,
            training: dict | None = None, jobs: Jobs | None = None) -> tuple[dict, dict]:
    """Every evaluation of the three modules; returns (metrics, records for the plots).

    Each part runs in a fresh env as a job of ``jobs`` (default: here, one after another); ``model.agent``,
    ``model.agent_heldout``, ``model.namers`` and ``training`` may be jobs still running."""
    cfg, ex = model.config, model.config.experiment
    if cfg.protocol.name == "stream":
        return measure_stream(model, data, split, eval_seed, progress, training, localizer_metrics, jobs)
    jobs = jobs if jobs is not None else Jobs(1)
    scenes = list(data.scenes)
    table = LocalizerTable.build(model.localizer, data)
    wp = worker_progress(progress, jobs)
    common = (table, scenes, eval_seed, wp)
    # the same postures and scenes with the true and with the localizer's target
    plan = combo_plan(model.vocab.pairs, ex.eval_episodes_per_combo, component_rng(eval_seed, "eval.plan"),
                      len(scenes))
    parts = {source: jobs.submit(condition_part, cfg, model.agent, *common, plan, source)
             for source in ("truth", "localizer")}
    if cfg.env.terminate_on_success and cfg.env.terminate_actions:
        parts["held_to_end"] = jobs.submit(held_to_end_part, cfg, model.agent, *common, plan)
    heldout = ex.heldout and model.agent_heldout is not None
    if heldout:
        parts["heldout"] = jobs.submit(heldout_part, cfg, model.agent_heldout, *common)
    if ex.switch:
        parts["switch"] = jobs.submit(switch_part, cfg, model.agent, *common)
    # the namers' test episodes need only the actor; the namers are read here once they are fitted
    parts["namer"] = jobs.submit_here(namer_metrics, cfg, model.namers, scenes,
                                      jobs.submit(namer_test_part, cfg, model.agent, *common))

    records: dict[str, Any] = {}
    metrics: dict[str, Any] = {"seed": cfg.seed, "eval_seed": int(eval_seed), "quick": ex.quick,
                               "target_source": ex.target_source}
    metrics["localizer"] = localizer_metrics(model, data, split)
    conditions = {source: parts[source].result()[0] for source in ("truth", "localizer")}
    records["trajectories"] = parts[ex.target_source].result()[1]
    held_to_end = parts["held_to_end"].result() if "held_to_end" in parts else None
    metrics["action"] = action_metrics(cfg, conditions, held_to_end, resolve(training))

    # -- generalisation
    head = conditions[ex.target_source]
    gen: dict[str, Any] = {"novel_postures": {"success_rate": head["success_rate"],
                                              "eval_episodes": head["eval_episodes"]}}
    if heldout:
        gen["heldout"] = heldout_summary(cfg, *parts["heldout"].result(), head)
    if ex.switch:
        gen["switch"] = parts["switch"].result()
    metrics["generalisation"] = gen

    # -- namer, on new episodes
    metrics["naming"], metrics["naming_comparison"], records["namer"] = parts["namer"].result()
    metrics["paper"] = PAPER
    return jsonable(metrics), records


def fresh_env(config: Config, **changes) -> ICubTableEnv:
    """A new env for one part of an evaluation (each episode starts from ``mj_resetData``, so a part gives
    the same numbers in its own env as after another part)."""
    env_config = dataclasses.replace(config.env, **changes) if changes else config.env
    return ICubTableEnv(env_config, vocab=config.vocabulary)


def condition_part(cfg: Config, agent: Learner, table: LocalizerTable, scenes, eval_seed: int,
                   progress: Progress, plan, source: str) -> tuple[dict, dict | None]:
    """The actor on ``plan`` told the ``source`` target position; returns (the summary, and for the headline
    source the trajectories for the plots, else None)."""
    ex = cfg.experiment
    words = CommandWords(table, source, component_rng(eval_seed, "eval.words"))
    headline = source == ex.target_source
    env = fresh_env(cfg)
    try:
        with progress.bar(len(plan), f"evaluate actor ({source} target)") as bar:
            results = run_greedy(env, agent, plan, scenes, component_rng(eval_seed, "eval.postures"),
                                 words, bar, record=headline)
        summary = summarize(results, cfg.vocabulary)
        summary["localizer_correct_rate"] = _rate(words.correct)
        trajectories = (trajectory_records(results, words.words, ex.trajectories_per_action, env, scenes)
                        if headline else None)
    finally:
        env.close()
    return summary, trajectories


def held_to_end_part(cfg: Config, agent: Learner, table: LocalizerTable, scenes, eval_seed: int,
                     progress: Progress, plan) -> dict:
    """Where episodes end at success, the same episodes run to the time limit."""
    ex = cfg.experiment
    hold_env = fresh_env(cfg, terminate_on_success=False)
    words = CommandWords(table, ex.target_source, component_rng(eval_seed, "eval.words"))
    try:
        with progress.bar(len(plan), "evaluate actor (held to the time limit)") as bar:
            hres = summarize(run_greedy(hold_env, agent, plan, scenes,
                                        component_rng(eval_seed, "eval.postures"), words, bar), cfg.vocabulary)
    finally:
        hold_env.close()
    return {key: hres[key] for key in ("success_rate", "by_action", "by_position")}


def action_metrics(cfg: Config, conditions: dict, held_to_end: dict | None, training: dict | None) -> dict:
    """``metrics["action"]``: the headline condition, both conditions, held to the end, the training's tail."""
    ex = cfg.experiment
    head = conditions[ex.target_source]
    action = {key: head[key] for key in ("success_rate", "by_action", "by_position")}
    action["episodes_trained"] = (training or {}).get("episodes_trained",
                                                      cfg.cacla.episodes_per_slot * cfg.vocabulary.n_slots)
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
    return action


def heldout_part(cfg: Config, agent_heldout: Learner, table: LocalizerTable, scenes, eval_seed: int,
                 progress: Progress) -> tuple[dict, dict]:
    """The held-out-pairs actor on the pairs it never trained on and on those it did; returns the summary of
    each."""
    ex, vocab = cfg.experiment, cfg.vocabulary
    held = heldout_pairs(cfg)
    kept = [c for c in vocab.pairs if c not in held]
    hplan = combo_plan(held, ex.eval_episodes_per_combo, component_rng(eval_seed, "eval.heldout.plan"),
                       len(scenes))
    kplan = combo_plan(kept, ex.eval_episodes_per_combo, component_rng(eval_seed, "eval.heldout.kept"),
                       len(scenes))
    env = fresh_env(cfg)
    try:
        with progress.bar(len(hplan) + len(kplan), "evaluate held-out actor") as bar:
            hres = run_greedy(env, agent_heldout, hplan, scenes,
                              component_rng(eval_seed, "eval.heldout.postures"),
                              CommandWords(table, ex.target_source, component_rng(eval_seed, "eval.heldout.words")),
                              bar)
            kres = run_greedy(env, agent_heldout, kplan, scenes,
                              component_rng(eval_seed, "eval.heldout.kept_postures"),
                              CommandWords(table, ex.target_source, component_rng(eval_seed, "eval.heldout.kwords")),
                              bar)
    finally:
        env.close()
    return summarize(hres, vocab), summarize(kres, vocab)


def heldout_summary(cfg: Config, hs: dict, ks: dict, head: dict) -> dict:
    """``generalisation.heldout`` from ``heldout_part``'s summaries (``head``: the full actor's, for
    comparison)."""
    vocab = cfg.vocabulary
    held = heldout_pairs(cfg)
    full = [head["by_pair"].get(f"{vocab.actions[a]} {vocab.slots[s]}") for a, s in held]
    return {
        "pairs": [f"{vocab.actions[a]} {vocab.slots[s]}" for a, s in held],
        "success_rate": hs["success_rate"],
        "by_pair": hs["by_pair"],
        "trained_pairs_success_rate": ks["success_rate"],
        "full_actor_success_rate": _rate([f for f in full if f is not None]) if all(
            f is not None for f in full) else None,
        "eval_episodes": hs["eval_episodes"],
    }


def switch_part(cfg: Config, agent: Learner, table: LocalizerTable, scenes, eval_seed: int,
                progress: Progress) -> dict:
    """The changed-command experiment: half way through an episode the command becomes another pair's."""
    ex, vocab = cfg.experiment, cfg.vocabulary
    srng = component_rng(eval_seed, "eval.switch.plan")
    splan = combo_plan(vocab.pairs, ex.eval_episodes_per_combo, srng, len(scenes))
    switch = []
    for a, s, _ in splan:
        others = [c for c in vocab.pairs if c != (a, s)]
        switch.append(others[int(srng.integers(len(others)))])
    env = fresh_env(cfg)
    try:
        with progress.bar(len(splan), "evaluate changed commands") as bar:
            sres = run_greedy(env, agent, splan, scenes, component_rng(eval_seed, "eval.switch.postures"),
                              CommandWords(table, ex.target_source, component_rng(eval_seed, "eval.switch.words")),
                              bar, switch=switch)
    finally:
        env.close()
    kinds = {"action": [], "slot": [], "both": []}
    for r in sres:
        same_a, same_s = r["new_action"] == r["action"], r["new_slot"] == r["slot"]
        kinds["slot" if same_a else "action" if same_s else "both"].append(r["success"])
    return {
        "success_rate": _rate([r["success"] for r in sres]),
        "by_change": {k: _rate(v) for k, v in kinds.items()},
        "by_new_action": {name: _rate([r["success"] for r in sres if r["new_action"] == a])
                          for a, name in enumerate(vocab.actions)},
        "eval_episodes": len(sres),
    }


def namer_test_part(cfg: Config, agent: Learner, table: LocalizerTable, scenes, eval_seed: int,
                    progress: Progress) -> tuple[list[dict], list, list]:
    """The new episodes the namers are tested on: they wait only on the actor, so they run while the namers
    train.  Returns (each episode's action, scene and success, the namer's input sequences, the commands)."""
    ex = cfg.experiment
    nplan, nwords = namer_plan(ex.namer_test_episodes, component_rng(eval_seed, "eval.namer.plan"), scenes,
                               vocab=cfg.vocabulary)
    env = fresh_env(cfg)
    try:
        with progress.bar(len(nplan), "evaluate namer") as bar:
            nres = run_greedy(env, agent, nplan, scenes, component_rng(eval_seed, "eval.namer.postures"),
                              CommandWords(table, ex.target_source, planned=nwords), bar, record=True)
    finally:
        env.close()
    inputs, commands = namer_inputs(nres, nwords, table, scenes, cfg.vocabulary)
    return [{k: r[k] for k in ("action", "scene", "success")} for r in nres], inputs, commands


def namer_metrics(cfg: Config, namers: dict[str, ActionNamer], scenes, test) -> tuple[dict, dict, dict]:
    """The namers on the episodes of ``namer_test_part``; returns (naming, the comparison of the namers'
    activations, records for the plots)."""
    ex = cfg.experiment
    nres, inputs, commands = test
    naming = naming_metrics(namers[cfg.namer.activation], inputs, commands)
    naming["n_train_episodes"] = ex.namer_train_episodes
    naming["n_test_episodes"] = len(inputs)
    naming["actor_success_rate"] = _rate([r["success"] for r in nres])
    naming["activation"] = cfg.namer.activation
    comparison = {}
    for act, namer in namers.items():
        m = naming if act == cfg.namer.activation else naming_metrics(namer, inputs, commands)
        comparison[act] = {k: m[k] for k in ("sentence_accuracy", "verb_accuracy", "object_accuracy",
                                             "indecisive_rate", "verb_onset_step", "object_onset_step")}
    return naming, comparison, namer_records(namers, nres, inputs, commands, scenes)


def namer_records(namers: dict[str, ActionNamer], results, inputs, commands, scenes) -> dict:
    """The namer's outputs over one test episode per action (each namer)."""
    vocab = next(iter(namers.values())).vocab
    chosen = []
    for a in range(vocab.n_actions):
        idx = [i for i, r in enumerate(results) if r["action"] == a]
        if idx:
            chosen.append(idx[0])
    rec: dict[str, Any] = {
        "command": np.array([str(commands[i]) for i in chosen], dtype=str),
        "scene": np.array([str(scenes[results[i]["scene"]]) for i in chosen], dtype=str),
        "success": np.array([results[i]["success"] for i in chosen], dtype=bool),
        "units": np.array(vocab.sentence_units, dtype=str),
    }
    for act, namer in namers.items():  # episodes end at success, so their lengths differ: NaN after the end
        outs = [namer.outputs(inputs[i]) for i in chosen]
        arr = np.full((len(outs), max((len(y) for y in outs), default=0), vocab.n_sentence_units), np.nan)
        for i, y in enumerate(outs):
            arr[i, : len(y)] = y
        rec[f"outputs_{act}"] = arr
    return rec


def evaluate_run(run_dir: str | os.PathLike, seed: int | None = None, progress: bool = False, jobs: int = 1) -> dict:
    """Every evaluation again on a trained run (postures from ``seed``; default the run's, which reproduces
    ``metrics.json``), its parts in ``jobs`` processes side by side (the same metrics for any value).  Writes
    nothing."""
    run = load_run(run_dir)
    cfg = run.config
    eval_seed = cfg.seed if seed is None else int(seed)
    if not 0 <= eval_seed < 2**32:
        raise ValueError(f"--seed must be in [0, 2**32), got {eval_seed}")
    prog = Progress(progress)
    run_scenes = cfg.scenes()
    with prog.bar(len(run_scenes), "render scenes") as bar:
        data = dataset.build(cfg.vision, scenes=run_scenes, progress=lambda: bar.update(1))
    split = data.split(component_rng(cfg.seed, "localizer.split"), n_train=cfg.experiment.n_train)
    training = {"episodes_trained": dig(run.metrics, "action.episodes_trained")}
    if isinstance(dig(run.metrics, "action.training"), dict):
        training["training"] = run.metrics["action"]["training"]
    with Jobs(jobs, imports=cfg.world.task_modules) as pool:
        metrics, _ = measure(run.model, data, split, eval_seed, prog, training, jobs=pool)
    return metrics
