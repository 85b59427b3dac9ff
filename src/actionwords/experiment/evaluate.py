"""Evaluation of a trained model: every measurement of ``metrics.json``, shared by ``train`` and ``evaluate``.

``measure`` runs, from unseen initial postures (streams of the evaluation seed),
the greedy actor told the true and the localizer's target position, the same
episodes held to the time limit, the held-out-pairs actor, the changed-command
experiment and the namers on new episodes.  ``evaluate_run`` does it again on a
run folder; with the run's own seed it reproduces ``metrics.json``.
"""

from __future__ import annotations

import dataclasses
import os
from typing import Any

import numpy as np

from actionwords import dataset
from actionwords.analysis.stats import PAPER, _rate, summarize
from actionwords.cacla import CaclaAgent, evaluate
from actionwords.config import Config
from actionwords.experiment.commands import CommandWords, LocalizerTable, combo_plan, namer_inputs, namer_plan
from actionwords.experiment.records import trajectory_records
from actionwords.experiment.runs import Model, load_run
from actionwords.experiment.stream_eval import heldout_pairs, measure_stream
from actionwords.jsonio import dig, jsonable
from actionwords.localizer import error_breakdown
from actionwords.namer import ActionNamer, naming_metrics
from actionwords.progress import Progress
from actionwords.seeding import component_rng
from actionwords.world.env import ICubTableEnv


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
            training: dict | None = None) -> tuple[dict, dict]:
    """Every evaluation of the three modules; returns (metrics, records for the plots)."""
    cfg, ex = model.config, model.config.experiment
    if cfg.protocol.name == "stream":
        return measure_stream(model, data, split, eval_seed, progress, training, localizer_metrics)
    scenes = list(data.scenes)
    table = LocalizerTable.build(model.localizer, data)
    env = ICubTableEnv(cfg.env, vocab=model.vocab)
    records: dict[str, Any] = {}
    try:
        metrics: dict[str, Any] = {"seed": cfg.seed, "eval_seed": int(eval_seed), "quick": ex.quick,
                                   "target_source": ex.target_source}
        metrics["localizer"] = localizer_metrics(model, data, split)

        # -- action learner: the same postures and scenes with the true and with the localizer's target
        plan = combo_plan(model.vocab.pairs, ex.eval_episodes_per_combo, component_rng(eval_seed, "eval.plan"),
                          len(scenes))
        conditions, records["trajectories"] = measure_conditions(model, env, table, scenes, plan, eval_seed, progress)
        held_to_end = measure_held_to_end(model, table, scenes, plan, eval_seed, progress)
        metrics["action"] = action_metrics(cfg, conditions, held_to_end, training)

        # -- generalisation
        head = conditions[ex.target_source]
        gen: dict[str, Any] = {"novel_postures": {"success_rate": head["success_rate"],
                                                  "eval_episodes": head["eval_episodes"]}}
        if ex.heldout and model.agent_heldout is not None:
            gen["heldout"] = measure_heldout(model, env, table, scenes, head, eval_seed, progress)
        if ex.switch:
            gen["switch"] = measure_switch(model, env, table, scenes, eval_seed, progress)
        metrics["generalisation"] = gen

        # -- namer, on new episodes
        metrics["naming"], metrics["naming_comparison"], records["namer"] = measure_namer(
            model, env, table, scenes, eval_seed, progress)
        metrics["paper"] = PAPER
    finally:
        env.close()
    return jsonable(metrics), records


def measure_conditions(model: Model, env, table: LocalizerTable, scenes, plan, eval_seed: int,
                       progress: Progress) -> tuple[dict, dict]:
    """The actor on ``plan`` told the true and the localizer's target position (the same postures, scenes and
    words); returns (the summary of each, the trajectories of the headline one for the plots)."""
    ex = model.config.experiment
    conditions, trajectories = {}, {}
    for source in ("truth", "localizer"):
        words = CommandWords(table, source, component_rng(eval_seed, "eval.words"))
        headline = source == ex.target_source
        with progress.bar(len(plan), f"evaluate actor ({source} target)") as bar:
            results = run_greedy(env, model.agent, plan, scenes, component_rng(eval_seed, "eval.postures"),
                                 words, bar, record=headline)
        conditions[source] = summarize(results, model.vocab)
        conditions[source]["localizer_correct_rate"] = _rate(words.correct)
        if headline:
            trajectories = trajectory_records(results, words.words, ex.trajectories_per_action, env, scenes)
    return conditions, trajectories


def measure_held_to_end(model: Model, table: LocalizerTable, scenes, plan, eval_seed: int,
                        progress: Progress) -> dict | None:
    """Where episodes end at success, the same episodes run to the time limit (else None)."""
    cfg, ex = model.config, model.config.experiment
    if not (cfg.env.terminate_on_success and cfg.env.terminate_actions):
        return None
    hold_env = ICubTableEnv(dataclasses.replace(cfg.env, terminate_on_success=False), vocab=model.vocab)
    words = CommandWords(table, ex.target_source, component_rng(eval_seed, "eval.words"))
    with progress.bar(len(plan), "evaluate actor (held to the time limit)") as bar:
        hres = summarize(run_greedy(hold_env, model.agent, plan, scenes,
                                    component_rng(eval_seed, "eval.postures"), words, bar), model.vocab)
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


def measure_heldout(model: Model, env, table: LocalizerTable, scenes, head: dict, eval_seed: int,
                    progress: Progress) -> dict:
    """The held-out-pairs actor on the pairs it never trained on and on those it did (``head``: the full
    actor's summary, for comparison)."""
    ex, vocab = model.config.experiment, model.vocab
    held = heldout_pairs(model.config)
    kept = [c for c in vocab.pairs if c not in held]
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
    hs = summarize(hres, vocab)
    full = [head["by_pair"].get(f"{vocab.actions[a]} {vocab.slots[s]}") for a, s in held]
    return {
        "pairs": [f"{vocab.actions[a]} {vocab.slots[s]}" for a, s in held],
        "success_rate": hs["success_rate"],
        "by_pair": hs["by_pair"],
        "trained_pairs_success_rate": summarize(kres, vocab)["success_rate"],
        "full_actor_success_rate": _rate([f for f in full if f is not None]) if all(
            f is not None for f in full) else None,
        "eval_episodes": hs["eval_episodes"],
    }


def measure_switch(model: Model, env, table: LocalizerTable, scenes, eval_seed: int, progress: Progress) -> dict:
    """The changed-command experiment: half way through an episode the command becomes another pair's."""
    ex, vocab = model.config.experiment, model.vocab
    srng = component_rng(eval_seed, "eval.switch.plan")
    splan = combo_plan(vocab.pairs, ex.eval_episodes_per_combo, srng, len(scenes))
    switch = []
    for a, s, _ in splan:
        others = [c for c in vocab.pairs if c != (a, s)]
        switch.append(others[int(srng.integers(len(others)))])
    with progress.bar(len(splan), "evaluate changed commands") as bar:
        sres = run_greedy(env, model.agent, splan, scenes, component_rng(eval_seed, "eval.switch.postures"),
                          CommandWords(table, ex.target_source, component_rng(eval_seed, "eval.switch.words")),
                          bar, switch=switch)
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


def measure_namer(model: Model, env, table: LocalizerTable, scenes, eval_seed: int,
                  progress: Progress) -> tuple[dict, dict, dict]:
    """The namers on new episodes of the trained actor; returns (naming, the comparison of the namers'
    activations, records for the plots)."""
    cfg, ex = model.config, model.config.experiment
    nplan, nwords = namer_plan(ex.namer_test_episodes, component_rng(eval_seed, "eval.namer.plan"), scenes,
                               vocab=model.vocab)
    with progress.bar(len(nplan), "evaluate namer") as bar:
        nres = run_greedy(env, model.agent, nplan, scenes, component_rng(eval_seed, "eval.namer.postures"),
                          CommandWords(table, ex.target_source, planned=nwords), bar, record=True)
    inputs, commands = namer_inputs(nres, nwords, table, scenes, model.vocab)
    naming = naming_metrics(model.namer, inputs, commands)
    naming["n_train_episodes"] = ex.namer_train_episodes
    naming["n_test_episodes"] = len(inputs)
    naming["actor_success_rate"] = _rate([r["success"] for r in nres])
    naming["activation"] = cfg.namer.activation
    comparison = {}
    for act, namer in model.namers.items():
        m = naming if act == cfg.namer.activation else naming_metrics(namer, inputs, commands)
        comparison[act] = {k: m[k] for k in ("sentence_accuracy", "verb_accuracy", "object_accuracy",
                                             "indecisive_rate", "verb_onset_step", "object_onset_step")}
    return naming, comparison, namer_records(model.namers, nres, inputs, commands, scenes)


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


def evaluate_run(run_dir: str | os.PathLike, seed: int | None = None, progress: bool = False) -> dict:
    """Every evaluation again on a trained run (postures from ``seed``; default the run's, which reproduces
    ``metrics.json``).  Writes nothing."""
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
    metrics, _ = measure(run.model, data, split, eval_seed, prog, training)
    return metrics
