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
from actionwords.cacla import CaclaAgent, train, training_plan
from actionwords.config import Config, from_dict
from actionwords.experiment.commands import CommandWords, LocalizerTable, namer_inputs, namer_plan
from actionwords.experiment.evaluate import measure, run_greedy
from actionwords.experiment.folder import COMPLETE
from actionwords.experiment.stream_eval import heldout_pairs, namer_chains
from actionwords.experiment.runs import N_JOINT_CHANGES, Model, other_activation, run_info
from actionwords.fileio import write_npz, write_text
from actionwords.jsonio import dumps
from actionwords.localizer import TargetLocalizer
from actionwords.namer import ActionNamer
from actionwords.progress import Progress
from actionwords.seeding import component_rng
from actionwords.stream import train_stream
from actionwords.world.env import ICubTableEnv, obs_size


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
    """One CACLA actor on its plan; returns (agent, curve, words)."""
    seed, ex, vocab = config.seed, config.experiment, config.vocabulary
    agent = CaclaAgent(obs_size(config.env, vocab), N_JOINT_CHANGES, config.cacla,
                       component_rng(seed, f"{name}.init"))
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


def train_run(config: Config, out_dir: str | os.PathLike | None = None, progress: bool = True) -> Path:
    """Train the three modules for the config's verbs, evaluate, write the run folder atomically; returns its path.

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

        # 2. action learner (and the held-out-pairs actor)
        t0 = time.time()
        env = ICubTableEnv(config.env, vocab=vocab)
        try:
            agent, curve, words = train_actor(env, config, table, scenes, prog, "cacla")
            agent.save(tmp / "actor_critic.npz")
            curves: dict[str, Any] = {"localizer": history, "action": curve_columns(curve, words)}
            agent_heldout = None
            if ex.heldout:
                held = heldout_pairs(config)
                kept = [c for c in vocab.pairs if c not in held]
                agent_heldout, hcurve, hwords = train_actor(env, config, table, scenes, prog, "heldout", combos=kept,
                                                            desc="train held-out actor")
                agent_heldout.save(tmp / "actor_critic_heldout.npz")
                curves["heldout_action"] = curve_columns(hcurve, hwords)
            write_text(tmp / "learning_curve.json", dumps(curves))
            timings["action_s"] = time.time() - t0

            # 3. namer: greedy episodes (or chains) of the trained actor over all commands
            t0 = time.time()
            if config.protocol.name == "stream":
                model = Model(config, localizer, agent, {}, None)
                _, inputs, targets, _ = namer_chains(model, env, table, scenes, ex.namer_train_episodes, seed,
                                                     "namer", prog, "namer chains")
            else:
                nplan, nwords = namer_plan(ex.namer_train_episodes, component_rng(seed, "namer.plan"), scenes,
                                           vocab=vocab)
                with prog.bar(len(nplan), "namer episodes") as bar:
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
            namer.save(tmp / ("namer.npz" if act == config.namer.activation else f"namer_{act}.npz"))
            namers[act] = namer
        timings["namer_s"] = time.time() - t0

        # 4. evaluation
        t0 = time.time()
        model = Model(config, localizer, agent, namers, agent_heldout)
        training = {"episodes_trained": len(curve), "training": training_summary(curve, vocab)}
        metrics, records = measure(model, data, split, seed, prog, training)
        write_text(tmp / "metrics.json", dumps(metrics))
        write_npz(tmp / "trajectories.npz", **records["trajectories"])
        write_npz(tmp / "namer_outputs.npz", **records["namer"])
        timings["evaluation_s"] = time.time() - t0

        # 5. plots and report, from the files just written
        t0 = time.time()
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
