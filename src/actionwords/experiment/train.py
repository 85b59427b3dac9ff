"""Training a run: the localizer, the actor (and the held-out-pairs actor), the namers, then the evaluation.

``train_run`` writes the run folder atomically: everything goes into
``<out>.partial-XXXX`` beside the target, renamed to ``<out>`` only once the
``COMPLETE`` marker is in it; on any exception (Ctrl-C included) the partial
folder is removed.
"""

from __future__ import annotations

import dataclasses
import os
import shutil
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from actionwords import dataset, report
from actionwords.analysis.stats import training_summary
from actionwords.cacla import train, training_plan
from actionwords.config import Config, from_dict
from actionwords.experiment.commands import CommandWords, LocalizerTable, namer_inputs, namer_plan
from actionwords.experiment.evaluate import measure, run_greedy
from actionwords.experiment.folder import COMPLETE
from actionwords.experiment.jobs import Jobs, worker_progress
from actionwords.experiment.stream_eval import heldout_pairs, namer_chains
from actionwords.experiment.runs import N_JOINT_CHANGES, Model, other_activation, run_info
from actionwords.fileio import write_npz, write_text
from actionwords.jsonio import dumps
from actionwords.localizer import TargetLocalizer
from actionwords.namer import ActionNamer
from actionwords.progress import Progress
from actionwords.seeding import component_rng
from actionwords.stream import train_stream
from actionwords.verb_split import Learner, make_learner
from actionwords.world.env import ICubTableEnv
from actionwords.world.env_config import action_block, obs_size


def curve_columns(curve: list[dict], words: list[str]) -> dict:
    """A learning curve as columns (compact JSON)."""
    cols = {k: [r[k] for r in curve] for k in ("episode", "action", "slot", "scene", "return", "success",
                                                 "final_distance")}
    cols["word"] = list(words[:len(curve)])
    cols["goal_slot"] = [r.get("goal_slot", r["slot"]) for r in curve]  # the slot the reward was about
    return cols


def default_run_dir(seed: int, root: str | os.PathLike = "runs") -> Path:
    return Path(root) / f"seed{seed}-{time.strftime('%Y%m%d-%H%M%S')}"


def _check_target(out: Path) -> None:
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise ValueError(f"output folder {str(out)!r} already exists and is not empty; choose another --out")


def train_actor(env, config: Config, table: LocalizerTable, scenes, progress: Progress, name: str,
                combos=None, desc: str = "train actor (CACLA)"):
    """One action learner (CACLA: one actor-critic, or one per verb) on its plan; returns (agent, curve, words)."""
    seed, ex, vocab = config.seed, config.experiment, config.vocabulary
    agent = make_learner(obs_size(config.env, vocab), N_JOINT_CHANGES, config.cacla,
                         component_rng(seed, f"{name}.init"), action_block(config.env, vocab))
    plan = training_plan(config.cacla.episodes_per_slot, component_rng(seed, f"{name}.plan"), n_scenes=len(scenes),
                         combos=combos, shares=config.cacla.action_shares, n_actions=vocab.n_actions,
                         n_slots=vocab.n_slots)
    words = CommandWords(table, ex.target_source, component_rng(seed, f"{name}.words"))
    with progress.bar(len(plan), desc) as bar:
        window: list[bool] = []

        def tick(rec: dict) -> None:
            window.append(bool(rec["success"]))
            del window[:-50]
            bar.update(1)
            bar.set_postfix_str(f"success(last 50)={np.mean(window):.2f}")

        rng, attend = component_rng(seed, f"{name}.train"), ex.train_goal == "attended"
        if config.protocol.name == "stream":
            curve = train_stream(env, agent, plan, scenes, rng, config.protocol, target_code=words, progress=tick,
                                 attend=attend)
        else:
            curve = train(env, agent, plan, scenes, rng, target_code=words, progress=tick, attend=attend)
    return agent, curve, words.words


def train_actor_job(config: Config, table: LocalizerTable, scenes, progress: Progress, name: str, combos=None,
                    desc: str = "train actor (CACLA)"):
    """``train_actor`` in an env of its own (a job: here or in a worker process)."""
    env = ICubTableEnv(config.env, vocab=config.vocabulary)
    try:
        return train_actor(env, config, table, scenes, progress, name, combos=combos, desc=desc)
    finally:
        env.close()


def namer_job(config: Config, agent: Learner, table: LocalizerTable, scenes, progress: Progress
              ) -> dict[str, ActionNamer]:
    """Greedy episodes (or chains) of the trained actor over all commands in an env of its own, and the
    namers fitted on them: activation -> namer, the config's activation first."""
    seed, ex, vocab = config.seed, config.experiment, config.vocabulary
    env = ICubTableEnv(config.env, vocab=vocab)
    try:
        if config.protocol.name == "stream":
            _, inputs, targets, _ = namer_chains(config, agent, env, table, scenes, ex.namer_train_episodes, seed,
                                                 "namer", progress, "namer chains")
        else:
            nplan, nwords = namer_plan(ex.namer_train_episodes, component_rng(seed, "namer.plan"), scenes,
                                       vocab=vocab)
            with progress.bar(len(nplan), "namer episodes") as bar:
                nres = run_greedy(env, agent, nplan, scenes, component_rng(seed, "namer.postures"),
                                  CommandWords(table, ex.target_source, planned=nwords), bar, record=True)
            inputs, commands = namer_inputs(nres, nwords, table, scenes, vocab)
            targets = [c.sentence_code() for c in commands]
    finally:
        env.close()
    namers = {}
    for act in (config.namer.activation, other_activation(config.namer.activation)):
        ncfg = dataclasses.replace(config.namer, activation=act)
        namer = ActionNamer(inputs[0].shape[1], ncfg, component_rng(seed, "namer"), vocab)
        namer.fit(inputs, targets)
        namers[act] = namer
    return namers


def train_run(config: Config, out_dir: str | os.PathLike | None = None, progress: bool | str = True,
              jobs: int = 1) -> Path:
    """Train the three modules for the config's verbs, evaluate, write the run folder atomically; returns its path.

    Everything is built in ``<out>.partial-XXXX`` beside ``out``; on any exception
    (Ctrl-C included) that folder is removed, so only finished runs ever carry
    the name ``out`` (and the ``COMPLETE`` marker).

    ``jobs > 1`` runs what does not wait on each other (the two actors; the parts of the evaluation, the
    namer's training beside them) in that many worker processes (``experiment.jobs``); the files are the
    same, byte for byte, as with ``jobs = 1``, where everything runs here, one stage after another.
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
        # the workers start now, importing while the localizer trains (the run's task modules too)
        with Jobs(jobs, imports=config.world.task_modules) as pool:
            if pool.parallel:
                prog.note(f"{jobs} worker processes (--jobs {jobs}): a line for each stage a worker ends")
            seed, ex, vocab = config.seed, config.experiment, config.vocabulary
            write_text(tmp / "config.json", config.to_json())

            # 1. target localizer
            t0 = time.time()
            run_scenes = config.scenes()
            with prog.bar(len(run_scenes), "render scenes") as bar:
                data = dataset.build(config.vision, scenes=run_scenes, progress=lambda: bar.update(1))
            split = data.split(component_rng(seed, "localizer.split"), n_train=ex.n_train)
            tr, te = split
            localizer = TargetLocalizer(dataset.input_size(vocab), vocab.n_slots, config.localizer,
                                        component_rng(seed, "localizer.init"))
            with prog.bar(config.localizer.epochs, "train localizer") as bar:
                history = localizer.fit(data.X[tr], data.Y[tr], component_rng(seed, "localizer.train"),
                                        X_test=data.X[te], Y_test=data.Y[te], progress=lambda epoch: bar.update(1))
            localizer.save(tmp / "localizer.npz")
            table = LocalizerTable.build(localizer, data)
            scenes = list(data.scenes)
            timings["localizer_s"] = time.time() - t0

            # 2. action learner (and the held-out-pairs actor), 3. the namer on greedy episodes (or chains) of
            # the trained actor, 4. the evaluation: jobs, each started once what it needs is done
            t0 = time.time()
            done: dict[str, float] = {}
            wprog = worker_progress(prog, pool)
            actor = pool.submit(train_actor_job, config, table, scenes, wprog, "cacla")
            held = None
            if ex.heldout:
                kept = [c for c in vocab.pairs if c not in heldout_pairs(config)]
                held = pool.submit(train_actor_job, config, table, scenes, wprog, "heldout", kept,
                                   "train held-out actor")
            stamps = [j.then(_stamp(done, key)) for key, j in (("cacla", actor), ("heldout", held)) if j is not None]
            agent = actor.then(lambda r: r[0])
            namers = pool.submit(namer_job, config, agent, table, scenes, wprog)
            stamps.append(namers.then(_stamp(done, "namer")))
            model = Model(config, localizer, agent, namers, held.then(lambda r: r[0]) if held is not None else None)
            training = actor.then(lambda r: {"episodes_trained": len(r[1]), "training": training_summary(r[1], vocab)})
            metrics, records = measure(model, data, split, seed, prog, training, jobs=pool)
            t_end = time.time()
            for j in stamps:
                j.result()

            agent_, curve, words = actor.result()
            agent_.save(tmp / "actor_critic.npz")
            curves: dict[str, Any] = {"localizer": history, "action": curve_columns(curve, words)}
            if held is not None:
                agent_heldout, hcurve, hwords = held.result()
                agent_heldout.save(tmp / "actor_critic_heldout.npz")
                curves["heldout_action"] = curve_columns(hcurve, hwords)
            write_text(tmp / "learning_curve.json", dumps(curves))
            for act, namer in namers.result().items():
                namer.save(tmp / ("namer.npz" if act == config.namer.activation else f"namer_{act}.npz"))
            write_text(tmp / "metrics.json", dumps(metrics))
            write_npz(tmp / "trajectories.npz", **records["trajectories"])
            write_npz(tmp / "namer_outputs.npz", **records["namer"])
            # stages end one after another in time: the actors, then the namer, then the evaluation (with
            # jobs, parts of the evaluation ran while the namer trained)
            action_end = max(done["cacla"], done.get("heldout", done["cacla"]))
            namer_end = max(done["namer"], action_end)
            timings["action_s"] = action_end - t0
            timings["namer_s"] = namer_end - action_end
            timings["evaluation_s"] = max(t_end, namer_end) - namer_end

        # 5. plots and report, from the files just written
        t0 = time.time()
        report.build(tmp, require_complete=False, name=out.name)
        timings["report_s"] = time.time() - t0
        timings["total_s"] = time.time() - t_start
        write_text(tmp / "timings.json", dumps({**{k[:-2]: round(v, 3) for k, v in timings.items()}, "jobs": jobs}))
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


def _stamp(done: dict[str, float], key: str):
    """A ``then`` function that notes when a job was done."""
    def note(result) -> None:
        done[key] = time.time()

    return note


def _usual_permissions(folder: Path) -> None:
    """Temporary files and folders are private (0600/0700); a run folder gets the umask's usual modes."""
    mask = os.umask(0)
    os.umask(mask)
    for root, dirs, files in os.walk(folder):
        os.chmod(root, 0o777 & ~mask)
        for f in files:
            os.chmod(os.path.join(root, f), 0o666 & ~mask)
