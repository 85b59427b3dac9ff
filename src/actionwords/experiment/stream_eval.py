"""Evaluation under the command-stream protocol: every measurement of ``metrics.json``, judged at window end.

``measure_stream`` runs, from unseen postures (streams of the evaluation seed):

- chains of ``protocol.chain_length`` commands with the localizer's and with the
  true target position (the same postures, scenes and words): ``action``
  (every command of every chain) and ``chains``;
- first commands from the rest region: ``action.from_rest``;
- the changed command: ``generalisation.switch``;
- the held-out-pairs actor on its held-out pairs and on the pairs it trained on:
  ``generalisation.heldout``;
- the namer through whole chains without reset: ``naming`` (end of each window,
  latency after each change) and ``naming_comparison`` (both activations).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from actionwords import dataset, stream
from actionwords.analysis.stats import PAPER, _rate
from actionwords.experiment.commands import CommandWords, LocalizerTable, namer_plan
from actionwords.experiment.records import trajectory_records
from actionwords.experiment.runs import Model
from actionwords.jsonio import jsonable
from actionwords.progress import Progress
from actionwords.seeding import component_rng
from actionwords.world.env import ICubTableEnv


def heldout_pairs(model_config) -> list[tuple[int, int]]:
    """The pairs the held-out actor never trains on: the seed's rotation, or the configured list."""
    ex, vocab = model_config.experiment, model_config.vocabulary
    return stream.heldout_rotation(model_config.seed, vocab) if ex.heldout_rotation else ex.heldout_pair_indices(vocab)


def tl_hidden_of(table: LocalizerTable, scenes):
    return lambda si, word: table.hidden[table.index(scenes[si]), table.word(word)]


def measure_stream(model: Model, data: dataset.LocalizerData, split, eval_seed: int, progress: Progress,
                   training: dict | None = None, localizer_metrics=None) -> tuple[dict, dict]:
    """Every evaluation of the three modules under the stream protocol; returns (metrics, plot records)."""
    cfg, ex, pr, vocab = model.config, model.config.experiment, model.config.protocol, model.vocab
    scenes = list(data.scenes)
    table = LocalizerTable.build(model.localizer, data)
    env = ICubTableEnv(cfg.env, vocab=vocab)
    records: dict[str, Any] = {}
    try:
        metrics: dict[str, Any] = {
            "seed": cfg.seed, "eval_seed": int(eval_seed), "quick": ex.quick, "target_source": ex.target_source,
            "protocol": {"name": pr.name, "judged": "window_end", "window_steps": cfg.env.episode_steps,
                         "chain_length": pr.chain_length, "start": cfg.env.init_region},
        }
        metrics["localizer"] = localizer_metrics(model, data, split)
        plan = stream.stream_plan(vocab.pairs, ex.eval_episodes_per_combo, component_rng(eval_seed, "eval.plan"),
                                  len(scenes), pr.chain_length)
        conditions, head_results, words = {}, None, None
        for source in ("truth", "localizer"):
            cw = CommandWords(table, source, component_rng(eval_seed, "eval.words"))
            headline = source == ex.target_source
            with progress.bar(len(plan), f"evaluate chains ({source} target)") as bar:
                res = stream.run_chains(env, model.agent, plan, pr.chain_length, scenes,
                                        component_rng(eval_seed, "eval.postures"), pr, cw, record=headline,
                                        tick=bar.update)
            conditions[source] = stream.summarize_commands(res, vocab)
            conditions[source]["localizer_correct_rate"] = _rate(cw.correct)
            if headline:
                head_results, words = res, cw.words
        head = conditions[ex.target_source]
        action = {k: head[k] for k in ("success_rate", "by_action", "by_position", "by_pair",
                                        "push_toward_robot_rate", "failures_by_reason", "mean_final_distance",
                                        "eval_episodes")}
        action["target_source"] = ex.target_source
        action["episodes_trained"] = (training or {}).get("episodes_trained",
                                                          cfg.cacla.episodes_per_slot * vocab.n_slots)
        action["with_truth"] = conditions["truth"]
        action["with_localizer"] = conditions["localizer"]
        action["from_rest"] = measure_from_rest(model, env, table, scenes, eval_seed, progress)
        if training and "training" in training:
            action["training"] = training["training"]
        metrics["action"] = action
        metrics["chains"] = stream.chain_summary(head_results, pr.chain_length)
        records["trajectories"] = trajectory_records(head_results, words, ex.trajectories_per_action, env, scenes)

        gen: dict[str, Any] = {}
        if ex.switch:
            splan = stream.stream_plan(vocab.pairs, ex.eval_episodes_per_combo,
                                       component_rng(eval_seed, "eval.switch.plan"), len(scenes))
            with progress.bar(len(splan), "evaluate changed commands") as bar:
                sres = stream.run_switches(env, model.agent, splan, vocab.pairs, scenes,
                                           component_rng(eval_seed, "eval.switch.postures"), pr,
                                           CommandWords(table, ex.target_source,
                                                        component_rng(eval_seed, "eval.switch.words")),
                                           tick=bar.update)
            gen["switch"] = stream.switch_summary(sres, vocab)
        if ex.heldout and model.agent_heldout is not None:
            gen["heldout"] = measure_heldout_stream(model, env, table, scenes, head, eval_seed, progress)
        metrics["generalisation"] = gen

        metrics["naming"], metrics["naming_comparison"], records["namer"] = measure_namer_stream(
            model, env, table, scenes, eval_seed, progress)
        metrics["paper"] = PAPER
    finally:
        env.close()
    return jsonable(metrics), records


def measure_from_rest(model: Model, env, table, scenes, eval_seed: int, progress: Progress) -> dict:
    """First commands started with the hand in the rest region, nearer the body than the objects."""
    ex, pr = model.config.experiment, model.config.protocol
    plan = stream.stream_plan(model.vocab.pairs, pr.rest_episodes_per_combo,
                              component_rng(eval_seed, "eval.rest.plan"),
                              len(scenes))
    with progress.bar(len(plan), "evaluate starts from rest") as bar:
        res = stream.run_chains(env, model.agent, plan, 1, scenes, component_rng(eval_seed, "eval.rest.postures"),
                                pr, CommandWords(table, ex.target_source, component_rng(eval_seed, "eval.rest.words")),
                                start="rest", tick=bar.update)
    m = stream.summarize_commands(res, model.vocab)
    return {k: m[k] for k in ("success_rate", "by_action", "eval_episodes")}


def measure_heldout_stream(model: Model, env, table, scenes, head: dict, eval_seed: int, progress: Progress) -> dict:
    """The held-out-pairs actor from random workspace postures, on the pairs it never trained on and the rest;
    the full actor on the same held-out commands (the same postures, scenes and words) for comparison."""
    ex, pr, vocab = model.config.experiment, model.config.protocol, model.vocab
    held = heldout_pairs(model.config)
    kept = [c for c in vocab.pairs if c not in held]
    out = {}
    runs = (("held", held, model.agent_heldout), ("kept", kept, model.agent_heldout), ("full", held, model.agent))
    with progress.bar((len(vocab.pairs) + len(held)) * ex.eval_episodes_per_combo, "evaluate held-out actor") as bar:
        for key, pairs, agent in runs:
            name = "held" if key == "full" else key  # the full actor meets the held-out actor's very commands
            plan = stream.stream_plan(pairs, ex.eval_episodes_per_combo,
                                      component_rng(eval_seed, f"eval.heldout.{name}.plan"), len(scenes))
            words = CommandWords(table, ex.target_source, component_rng(eval_seed, f"eval.heldout.{name}.words"))
            out[key] = stream.summarize_commands(stream.run_chains(
                env, agent, plan, 1, scenes, component_rng(eval_seed, f"eval.heldout.{name}.postures"),
                pr, words, tick=bar.update), vocab)
    return {
        "pairs": [f"{vocab.actions[a]} {vocab.slots[s]}" for a, s in held],
        "success_rate": out["held"]["success_rate"],
        "by_pair": out["held"]["by_pair"],
        "trained_pairs_success_rate": out["kept"]["success_rate"],
        "full_actor_success_rate": out["full"]["success_rate"],
        "eval_episodes": out["held"]["eval_episodes"],
    }


def namer_chains(model: Model, env, table, scenes, n: int, rng_seed: int, name: str, progress: Progress, desc: str):
    """Greedy chains of the trained actor over every command, recorded; returns the namer's sequences."""
    pr, ex = model.config.protocol, model.config.experiment
    plan, words = namer_plan(n, component_rng(rng_seed, f"{name}.plan"), scenes, pr.chain_length, model.vocab)
    with progress.bar(len(plan), desc) as bar:
        res = stream.run_chains(env, model.agent, plan, pr.chain_length, scenes,
                                component_rng(rng_seed, f"{name}.postures"), pr,
                                CommandWords(table, ex.target_source, planned=words), record=True, tick=bar.update)
    inputs, targets, windows = stream.chain_sequences(res, words, tl_hidden_of(table, scenes), model.vocab)
    return res, inputs, targets, windows


def measure_namer_stream(model: Model, env, table, scenes, eval_seed: int, progress: Progress):
    cfg, ex = model.config, model.config.experiment
    res, inputs, _, windows = namer_chains(model, env, table, scenes, ex.namer_test_episodes, eval_seed,
                                           "eval.namer", progress, "evaluate namer (chains)")
    naming = stream.stream_naming_metrics(model.namer, inputs, windows)
    naming["n_train_commands"] = ex.namer_train_episodes
    naming["actor_success_rate"] = _rate([r["success"] for r in res])
    naming["activation"] = cfg.namer.activation
    comparison = {}
    for act, namer in model.namers.items():
        m = naming if act == cfg.namer.activation else stream.stream_naming_metrics(namer, inputs, windows)
        comparison[act] = {k: m[k] for k in ("sentence_accuracy", "verb_accuracy", "object_accuracy",
                                             "indecisive_rate", "switch_latency_steps")}
    return naming, comparison, stream_namer_records(model.namers, inputs, windows, scenes, res)


def stream_namer_records(namers, inputs, windows, scenes, results) -> dict:
    """The namers' outputs through the first chain (every window of it, the commands changing between)."""
    vocab = next(iter(namers.values())).vocab
    rec: dict[str, Any] = {
        "command": np.array([str(cmd) for _, cmd in windows[0]], dtype=str),
        "window_start": np.array([t for t, _ in windows[0]], dtype=int),
        "scene": np.array([str(scenes[results[0]["scene"]])], dtype=str),
        "success": np.array([r["success"] for r in results[:len(windows[0])]], dtype=bool),
        "units": np.array(vocab.sentence_units, dtype=str),
    }
    for act, namer in namers.items():
        rec[f"outputs_{act}"] = namer.outputs(inputs[0])[None]
    return rec
