"""Evaluation under the command-stream protocol: every measurement of ``metrics.json``, judged at window end.

``measure_stream`` runs, from unseen postures (streams of the evaluation seed):

- chains of ``protocol.chain_length`` commands with the localizer's and with the
  true target position (the same postures, scenes and words): ``action``
  (every command of every chain) and ``chains``;
- first commands from the rest region: ``action.from_rest``;
- the changed command: ``generalisation.switch``;
- the held-out-pairs actor on its held-out pairs and on the pairs it trained on,
  and the full actor on the same held-out commands: ``generalisation.heldout``;
- the namer through whole chains without reset: ``naming`` (end of each window,
  latency after each change) and ``naming_comparison`` (both activations).

Each is a part (``*_part``) with an env of its own and streams of its own, so
the parts may run in any order or side by side (``jobs``) with the same
numbers.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from actionwords import dataset, stream
from actionwords.analysis.stats import PAPER, _rate
from actionwords.experiment.commands import CommandWords, LocalizerTable, namer_plan
from actionwords.experiment.jobs import Jobs, resolve, worker_progress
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
                   training: dict | None = None, localizer_metrics=None, jobs: Jobs | None = None) -> tuple[dict, dict]:
    """Every evaluation of the three modules under the stream protocol; returns (metrics, plot records).

    Each part runs in a fresh env as a job of ``jobs`` (default: here, one after another); ``model.agent``,
    ``model.agent_heldout``, ``model.namers`` and ``training`` may be jobs still running."""
    cfg, ex, pr, vocab = model.config, model.config.experiment, model.config.protocol, model.vocab
    jobs = jobs if jobs is not None else Jobs(1)
    scenes = list(data.scenes)
    table = LocalizerTable.build(model.localizer, data)
    wp = worker_progress(progress, jobs)
    common = (table, scenes, eval_seed, wp)
    parts = {source: jobs.submit(chains_part, cfg, model.agent, *common, source) for source in ("truth", "localizer")}
    parts["rest"] = jobs.submit(from_rest_part, cfg, model.agent, *common)
    if ex.switch:
        parts["switch"] = jobs.submit(switch_part, cfg, model.agent, *common)
    heldout = ex.heldout and model.agent_heldout is not None
    if heldout:
        parts["heldout"] = jobs.submit(heldout_part, cfg, model.agent_heldout, *common, "held-out")
        parts["heldout_full"] = jobs.submit(heldout_part, cfg, model.agent, *common, "full")
    # the namers' test chains need only the actor; the namers are read here once they are fitted
    parts["namer"] = jobs.submit_here(namer_metrics, cfg, model.namers, scenes,
                                      jobs.submit(namer_test_part, cfg, model.agent, *common))

    records: dict[str, Any] = {}
    metrics: dict[str, Any] = {
        "seed": cfg.seed, "eval_seed": int(eval_seed), "quick": ex.quick, "target_source": ex.target_source,
        "protocol": {"name": pr.name, "judged": "window_end", "window_steps": cfg.env.episode_steps,
                     "chain_length": pr.chain_length, "start": cfg.env.init_region},
    }
    metrics["localizer"] = localizer_metrics(model, data, split)
    conditions = {source: parts[source].result()[0] for source in ("truth", "localizer")}
    head = conditions[ex.target_source]
    action = {k: head[k] for k in ("success_rate", "by_action", "by_position", "by_pair",
                                    "push_toward_robot_rate", "failures_by_reason", "mean_final_distance",
                                    "eval_episodes")}
    action["target_source"] = ex.target_source
    training = resolve(training)
    action["episodes_trained"] = (training or {}).get("episodes_trained",
                                                      cfg.cacla.episodes_per_slot * vocab.n_slots)
    action["with_truth"] = conditions["truth"]
    action["with_localizer"] = conditions["localizer"]
    action["from_rest"] = parts["rest"].result()
    if training and "training" in training:
        action["training"] = training["training"]
    metrics["action"] = action
    metrics["chains"], records["trajectories"] = parts[ex.target_source].result()[1]

    gen: dict[str, Any] = {}
    if ex.switch:
        gen["switch"] = parts["switch"].result()
    if heldout:
        gen["heldout"] = heldout_summary(cfg, {**parts["heldout"].result(), **parts["heldout_full"].result()})
    metrics["generalisation"] = gen

    metrics["naming"], metrics["naming_comparison"], records["namer"] = parts["namer"].result()
    metrics["paper"] = PAPER
    return jsonable(metrics), records


def fresh_env(config) -> ICubTableEnv:
    """A new env for one part of an evaluation (each reset of a new stream starts from ``mj_resetData``, so
    a part gives the same numbers in its own env as after another part)."""
    return ICubTableEnv(config.env, vocab=config.vocabulary)


def chains_part(cfg, agent, table: LocalizerTable, scenes, eval_seed: int, progress: Progress, source: str):
    """Chains of commands with the ``source`` target; returns (their summary, and for the headline source
    (the chains' summary, the trajectories for the plots), else None)."""
    ex, pr, vocab = cfg.experiment, cfg.protocol, cfg.vocabulary
    plan = stream.stream_plan(vocab.pairs, ex.eval_episodes_per_combo, component_rng(eval_seed, "eval.plan"),
                              len(scenes), pr.chain_length)
    cw = CommandWords(table, source, component_rng(eval_seed, "eval.words"))
    headline = source == ex.target_source
    env = fresh_env(cfg)
    try:
        with progress.bar(len(plan), f"evaluate chains ({source} target)") as bar:
            res = stream.run_chains(env, agent, plan, pr.chain_length, scenes,
                                    component_rng(eval_seed, "eval.postures"), pr, cw, record=headline,
                                    tick=bar.update)
        summary = stream.summarize_commands(res, vocab)
        summary["localizer_correct_rate"] = _rate(cw.correct)
        extra = None
        if headline:
            extra = (stream.chain_summary(res, pr.chain_length),
                     trajectory_records(res, cw.words, ex.trajectories_per_action, env, scenes))
    finally:
        env.close()
    return summary, extra


def from_rest_part(cfg, agent, table, scenes, eval_seed: int, progress: Progress) -> dict:
    """First commands started with the hand in the rest region, nearer the body than the objects."""
    ex, pr = cfg.experiment, cfg.protocol
    plan = stream.stream_plan(cfg.vocabulary.pairs, pr.rest_episodes_per_combo,
                              component_rng(eval_seed, "eval.rest.plan"),
                              len(scenes))
    env = fresh_env(cfg)
    try:
        with progress.bar(len(plan), "evaluate starts from rest") as bar:
            res = stream.run_chains(env, agent, plan, 1, scenes, component_rng(eval_seed, "eval.rest.postures"),
                                    pr, CommandWords(table, ex.target_source,
                                                     component_rng(eval_seed, "eval.rest.words")),
                                    start="rest", tick=bar.update)
    finally:
        env.close()
    m = stream.summarize_commands(res, cfg.vocabulary)
    return {k: m[k] for k in ("success_rate", "by_action", "eval_episodes")}


def switch_part(cfg, agent, table, scenes, eval_seed: int, progress: Progress) -> dict:
    """The changed command: ``generalisation.switch``."""
    ex, pr, vocab = cfg.experiment, cfg.protocol, cfg.vocabulary
    splan = stream.stream_plan(vocab.pairs, ex.eval_episodes_per_combo,
                               component_rng(eval_seed, "eval.switch.plan"), len(scenes))
    env = fresh_env(cfg)
    try:
        with progress.bar(len(splan), "evaluate changed commands") as bar:
            sres = stream.run_switches(env, agent, splan, vocab.pairs, scenes,
                                       component_rng(eval_seed, "eval.switch.postures"), pr,
                                       CommandWords(table, ex.target_source,
                                                    component_rng(eval_seed, "eval.switch.words")),
                                       tick=bar.update)
    finally:
        env.close()
    return stream.switch_summary(sres, vocab)


def heldout_part(cfg, agent, table, scenes, eval_seed: int, progress: Progress, which: str) -> dict:
    """From random workspace postures: ``which = "held-out"``: the held-out-pairs actor (``agent``) on the
    pairs it never trained on (``held``) and on the rest (``kept``); ``"full"``: the full actor (``agent``)
    on the held-out actor's very held-out commands (the same postures, scenes and words), for comparison."""
    ex, pr, vocab = cfg.experiment, cfg.protocol, cfg.vocabulary
    held = heldout_pairs(cfg)
    kept = [c for c in vocab.pairs if c not in held]
    runs = (("held", held), ("kept", kept)) if which == "held-out" else (("full", held),)
    desc = "evaluate held-out actor" if which == "held-out" else "evaluate full actor on the held-out pairs"
    out = {}
    env = fresh_env(cfg)
    try:
        with progress.bar(sum(len(pairs) for _, pairs in runs) * ex.eval_episodes_per_combo, desc) as bar:
            for key, pairs in runs:
                name = "held" if key == "full" else key  # the full actor meets the held-out actor's very commands
                plan = stream.stream_plan(pairs, ex.eval_episodes_per_combo,
                                          component_rng(eval_seed, f"eval.heldout.{name}.plan"), len(scenes))
                words = CommandWords(table, ex.target_source,
                                     component_rng(eval_seed, f"eval.heldout.{name}.words"))
                out[key] = stream.summarize_commands(stream.run_chains(
                    env, agent, plan, 1, scenes, component_rng(eval_seed, f"eval.heldout.{name}.postures"),
                    pr, words, tick=bar.update), vocab)
    finally:
        env.close()
    return out


def heldout_summary(cfg, out: dict) -> dict:
    """``generalisation.heldout`` from ``heldout_part``'s summaries (``held``, ``kept``, ``full``)."""
    vocab = cfg.vocabulary
    return {
        "pairs": [f"{vocab.actions[a]} {vocab.slots[s]}" for a, s in heldout_pairs(cfg)],
        "success_rate": out["held"]["success_rate"],
        "by_pair": out["held"]["by_pair"],
        "trained_pairs_success_rate": out["kept"]["success_rate"],
        "full_actor_success_rate": out["full"]["success_rate"],
        "eval_episodes": out["held"]["eval_episodes"],
    }


def namer_chains(cfg, agent, env, table, scenes, n: int, rng_seed: int, name: str, progress: Progress, desc: str):
    """Greedy chains of the trained actor over every command, recorded; returns the namer's sequences."""
    pr, ex = cfg.protocol, cfg.experiment
    plan, words = namer_plan(n, component_rng(rng_seed, f"{name}.plan"), scenes, pr.chain_length, cfg.vocabulary)
    with progress.bar(len(plan), desc) as bar:
        res = stream.run_chains(env, agent, plan, pr.chain_length, scenes,
                                component_rng(rng_seed, f"{name}.postures"), pr,
                                CommandWords(table, ex.target_source, planned=words), record=True, tick=bar.update)
    inputs, targets, windows = stream.chain_sequences(res, words, tl_hidden_of(table, scenes), cfg.vocabulary)
    return res, inputs, targets, windows


def namer_test_part(cfg, agent, table, scenes, eval_seed: int, progress: Progress):
    """The greedy chains the namers are tested on: they wait only on the actor, so they run while the namers
    train.  Returns (each command's success and scene, the namer's input sequences, their windows)."""
    ex = cfg.experiment
    env = fresh_env(cfg)
    try:
        res, inputs, _, windows = namer_chains(cfg, agent, env, table, scenes, ex.namer_test_episodes, eval_seed,
                                               "eval.namer", progress, "evaluate namer (chains)")
    finally:
        env.close()
    return [{"success": r["success"], "scene": r["scene"]} for r in res], inputs, windows


def namer_metrics(cfg, namers: dict, scenes, test) -> tuple[dict, dict, dict]:
    """The namers on the test chains of ``namer_test_part``; returns (naming, the comparison of the namers'
    activations, records for the plots)."""
    ex = cfg.experiment
    res, inputs, windows = test
    main = namers[cfg.namer.activation]
    naming = stream.stream_naming_metrics(main, inputs, windows)
    naming["n_train_commands"] = ex.namer_train_episodes
    naming["actor_success_rate"] = _rate([r["success"] for r in res])
    naming["activation"] = cfg.namer.activation
    comparison = {}
    for act, namer in namers.items():
        m = naming if act == cfg.namer.activation else stream.stream_naming_metrics(namer, inputs, windows)
        comparison[act] = {k: m[k] for k in ("sentence_accuracy", "verb_accuracy", "object_accuracy",
                                             "indecisive_rate", "switch_latency_steps")}
    return naming, comparison, stream_namer_records(namers, inputs, windows, scenes, res)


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
