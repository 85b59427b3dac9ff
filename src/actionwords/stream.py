"""The command-stream protocol: commands one after another, each judged at the end of its window.

The arm is never reset between commands.  Each command gets a window of
``env.episode_steps`` control steps and is judged at the end of its window (``tasks``: the result
must still hold then; no oracle ends the movement).  Between commands the
objects go back to their slots (the scene may change, as a person tidying the
table would leave it) and the arm stays where it ended.  The first command of
a stream starts from a random posture anywhere in the workspace over the
table (``env.init_region = "workspace"``), its rest region included.

Training runs the same stream: each command of the plan continues the stream
(``train_restart_share`` of them start a new one from a random posture), and
``train_switch_share`` of them change to another command at a random step of
the window, after which the new command gets a full window.

Evaluations (all greedy, all judged at the window's end):

- ``chains``: streams of ``chain_length`` random commands from a random
  workspace posture; every command of every chain counts towards the action's
  success rates, and the chain's run of successes from its start towards
  ``chains.mean_completed``;
- ``from_rest``: first commands from a posture in the rest region;
- ``switch``: the command changes at a random step in ``switch_first_step..
  switch_last_step`` (the action, the target or both) and the new one is judged
  a full window after the change;
- ``heldout``: the second actor, trained without one action-slot pair per verb, on
  those pairs, from random workspace postures.
"""

from __future__ import annotations

import functools
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Callable

import numpy as np

from actionwords.analysis.stats import _rate
from actionwords.lexicon import DEFAULT_VOCABULARY, Command, Vocabulary, one_hot
from actionwords.rollout import Switch, rollout

PROTOCOLS = ("stream", "first_success")


@dataclass
class ProtocolConfig:
    """How commands are given and judged."""

    name: str = "stream"
    """"stream": commands in a continuing stream, judged at the end of each window; "first_success": one
    command per episode from the posture box, ended at the first step at which it succeeds."""
    train_restart_share: float = 0.2
    """training: share of commands that start a new stream from a random workspace posture."""
    train_switch_share: float = 0.25
    """training: share of commands that change to another command in mid-window."""
    switch_first_step: int = 5
    switch_last_step: int = 30
    """the changed-command step is drawn uniformly in first..last (training and evaluation)."""
    chain_length: int = 5
    """evaluation and the namer's data: chains of this many commands, each chain from a new posture
    (experiment.eval_episodes_per_combo commands per pair in all: 20 x 9 = 36 chains of the paper's verbs)."""
    rest_episodes_per_combo: int = 5
    """evaluation: first commands started in the rest region, per action-slot pair."""

    def validate(self) -> None:
        if self.name not in PROTOCOLS:
            raise ValueError(f"protocol.name must be one of {', '.join(PROTOCOLS)}, got {self.name!r}")
        for key in ("train_restart_share", "train_switch_share"):
            v = getattr(self, key)
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"protocol.{key} must be in [0, 1], got {v!r}")
        if not 0 <= self.switch_first_step <= self.switch_last_step:
            raise ValueError("protocol.switch_first_step <= protocol.switch_last_step needed, both >= 0")
        for key in ("chain_length", "rest_episodes_per_combo"):
            if getattr(self, key) < 1:
                raise ValueError(f"protocol.{key} must be >= 1, got {getattr(self, key)!r}")


#: a target-code function: (scene, action index, true slot) -> the values the actor sees as the target position
TargetCode = Callable[[object, int, int], np.ndarray]


def heldout_rotation(seed: int, vocab: Vocabulary = DEFAULT_VOCABULARY) -> list[tuple[int, int]]:
    """The held-out pairs of seed ``seed``: one per action, the a-th at slot (r + a) mod n, r = ``seed mod n``
    (n slots)."""
    n = vocab.n_slots
    r = seed % n
    return [(a, (r + a) % n) for a in range(vocab.n_actions)]


def _other_command(rng: np.random.Generator, combos: list[tuple[int, int]], a: int, s: int) -> tuple[int, int]:
    others = [c for c in combos if c != (a, s)]
    return others[int(rng.integers(len(others)))]


def _switch(rng, protocol: ProtocolConfig, combos, a, s, scene, target_code) -> Switch:
    step = int(rng.integers(protocol.switch_first_step, protocol.switch_last_step + 1))
    na, ns = _other_command(rng, combos, a, s)
    code = target_code(scene, na, ns) if target_code is not None else None
    return Switch(step, na, ns, code)


def _options(a: int, s: int, scene, target_code: TargetCode | None, arm) -> dict:
    options = {"action": a, "slot": s, "scene": scene, "arm": arm}
    if target_code is not None:
        options["target_code"] = target_code(scene, a, s)
    return options


def _hindsight(rng: np.random.Generator, combos: list[tuple[int, int]], given: tuple[int, int],
               k: int) -> list[tuple[int, int]]:
    """``k`` of the plan's other commands (all of them if there are no more), drawn for one window."""
    pool = [c for c in combos if c != given]
    if k >= len(pool):
        return pool
    return [pool[i] for i in sorted(rng.choice(len(pool), size=k, replace=False))]


def train_stream(env, agent, plan: list[tuple[int, int, int]], scenes: list, rng: np.random.Generator,
                 protocol: ProtocolConfig, target_code: TargetCode | None = None,
                 progress: Callable[[dict], None] | None = None, attend: bool = False) -> list[dict]:
    """CACLA over the plan's commands given as one stream; returns the learning curve (one record a command).

    Exploration and learning rates decay linearly over the plan as in ``cacla.train``.  With ``attend``
    (the localizer's target code), a command's reward is about the object at the slot the code points at.
    """
    n = len(plan)
    combos = sorted({(a, s) for a, s, _ in plan})
    curve = []
    for i, (a, s, si) in enumerate(plan):
        agent.schedule(i / max(1, n - 1))
        restart = i == 0 or rng.random() < protocol.train_restart_share
        if restart:
            scene_index = si  # a stream keeps its scene: the objects are tidied back, not swapped
        si = scene_index
        options = _options(a, s, scenes[si], target_code, None if restart else "keep")
        goal_slot = s
        if attend and target_code is not None:
            goal_slot = int(np.argmax(options["target_code"]))
            if (a, goal_slot) not in combos:  # a pair this actor must never see: the true slot instead
                goal_slot = s
                options["target_code"] = one_hot(s, len(options["target_code"]))
            options["slot"] = goal_slot
        env.reset(seed=int(rng.integers(2**31)), options=options)
        switch = None
        if rng.random() < protocol.train_switch_share:
            switch = _switch(rng, protocol, combos, a, goal_slot, scenes[si], target_code)
            if attend and switch.target_code is not None:
                attended = int(np.argmax(switch.target_code))
                if (switch.action, attended) in combos:
                    switch.slot = attended
                else:
                    switch.target_code = one_hot(switch.slot, len(switch.target_code))
        others, after_switch = (), ()
        k = int(getattr(agent.config, "hindsight", 0))
        if k > 0:
            others = _hindsight(rng, combos, (a, goal_slot), k)
            if switch is not None:
                after_switch = _hindsight(rng, combos, (switch.action, switch.slot), k)
        res = rollout(env, agent, env.config.episode_steps, rng=rng, learn=True, switch=switch, others=others,
                      after_switch=after_switch)
        rec = {"episode": i, "action": a, "slot": s, "scene": si, "return": res["return"],
               "success": res["success"], "final_distance": res["final_distance"], "restart": restart}
        if goal_slot != s:
            rec["goal_slot"] = goal_slot
        if switch is not None:
            rec["switch"] = [switch.action, switch.slot, switch.step]
        curve.append(rec)
        if progress is not None:
            progress(rec)
    agent.sigma, agent.lr_scale = agent.config.sigma_end, agent.config.lr_end_fraction
    return curve


def stream_plan(combos: list[tuple[int, int]], per_combo: int, rng: np.random.Generator, n_scenes: int,
                chain_length: int = 1) -> list[tuple[int, int, int]]:
    """``per_combo`` commands (action, slot, scene index) of each pair in a shuffled order, one scene for
    each run of ``chain_length`` commands (a chain keeps its table)."""
    cmds = [(a, s) for a, s in combos for _ in range(per_combo)]
    plan = []
    for i, k in enumerate(rng.permutation(len(cmds))):
        if i % chain_length == 0:
            si = int(rng.integers(n_scenes))
        plan.append((cmds[k][0], cmds[k][1], si))
    return plan


def run_chains(env, agent, plan: Iterable[tuple[int, int, int]], chain_length: int, scenes: list,
               rng: np.random.Generator, protocol: ProtocolConfig, target_code: TargetCode | None = None,
               record: bool = False, start: str | None = None, tick: Callable[[int], None] | None = None,
               on_step: Callable[[int, int, np.ndarray, np.ndarray, dict], None] | None = None) -> list[dict]:
    """Greedy streams: the plan cut into chains of ``chain_length`` commands, each chain from a new posture
    (``start``: a posture region, default the env's ``init_region``), the arm kept between commands (with
    the same scene, the objects are tidied back: plan a chain's commands on one scene, ``stream_plan``).

    ``plan`` is read one command at a time, each just before its ``reset`` (a generator may draw it from
    ``rng`` as it goes).  ``on_step(i, t, obs, action, info)`` is ``rollout``'s per-step hook with the
    command's index ``i`` in the plan (its chain is ``i // chain_length``).  Each result is ``rollout``'s
    with the command, its place in its chain and how it started: ``from_rest``, ``start_contact`` (the arm
    touching an object) and the fingertip's position ``start_hand``."""
    results = []
    for i, (a, s, si) in enumerate(plan):
        position = i % chain_length
        arm = start if position == 0 else "keep"
        options = _options(a, s, scenes[si], target_code, arm)
        env.reset(seed=int(rng.integers(2**31)), options=options)
        start_hand = env.world.hand_position()
        from_rest = env.in_rest_region(start_hand)
        start_contact = bool(env.snapshot().arm_contacts.any())
        hook = None if on_step is None else functools.partial(on_step, i)
        res = rollout(env, agent, env.config.episode_steps, record=record, on_step=hook)
        res.update(action=a, slot=s, scene=si, chain=i // chain_length, position=position, from_rest=from_rest,
                   start_contact=start_contact, start_hand=start_hand)
        results.append(res)
        if tick is not None:
            tick(1)
    return results


def run_switches(env, agent, plan: list[tuple[int, int, int]], combos, scenes: list, rng: np.random.Generator,
                 protocol: ProtocolConfig, target_code: TargetCode | None = None,
                 tick: Callable[[int], None] | None = None) -> list[dict]:
    """First commands from random workspace postures, each changed in mid-window to another command."""
    results = []
    for a, s, si in plan:
        env.reset(seed=int(rng.integers(2**31)), options=_options(a, s, scenes[si], target_code, None))
        switch = _switch(rng, protocol, combos, a, s, scenes[si], target_code)
        res = rollout(env, agent, env.config.episode_steps, switch=switch)
        res.update(action=switch.action, slot=switch.slot, scene=si, old_action=a, old_slot=s,
                   switch_step=switch.step)
        results.append(res)
        if tick is not None:
            tick(1)
    return results


def summarize_commands(results: list[dict], vocab: Vocabulary = DEFAULT_VOCABULARY) -> dict:
    """Success overall, by action, by slot and by pair; failure reasons by kind; pushes pulled towards the robot."""
    actions = vocab.actions
    pushes = [r for r in results if actions[r["action"]] == "push"]
    reasons: dict[str, int] = {}
    for r in results:
        if not r["success"]:
            kind = _reason_kind(r["reason"], actions[r["action"]])
            reasons[kind] = reasons.get(kind, 0) + 1
    return {
        "success_rate": _rate(r["success"] for r in results),
        "by_action": {name: _rate(r["success"] for r in results if r["action"] == a)
                      for a, name in enumerate(actions)},
        "by_position": {name: _rate(r["success"] for r in results if r["slot"] == s)
                        for s, name in enumerate(vocab.slots)},
        "by_pair": {f"{actions[a]} {vocab.slots[s]}": _rate(r["success"] for r in results
                                                       if r["action"] == a and r["slot"] == s)
                    for a, s in vocab.pairs if any(r["action"] == a and r["slot"] == s for r in results)},
        "push_toward_robot_rate": _rate(r["target_outward"] <= -0.05 for r in pushes),
        "failures_by_reason": dict(sorted(reasons.items(), key=lambda kv: -kv[1])),
        "mean_final_distance": float(np.mean([r["final_distance"] for r in results])) if results else None,
        "eval_episodes": len(results),
    }


def _reason_kind(reason: str, verb: str = "push") -> str:
    """A failure reason without its numbers and object names, e.g. "fingertip from the spot"; ``verb``
    names the slide (push or pull) whose target moved too little."""
    for key, kind in (("from the spot", "point: fingertip off the spot"),
                      ("touches the", "point: arm touching an object at the end"),
                      ("does not touch", "touch: no contact with the target at the end"),
                      ("a touch must move it", "touch: target moved"),
                      ("not pulled", "pull: target pushed away from the robot"),
                      ("pulled", "push: target pulled towards the robot"),
                      (" of ", f"{verb}: target moved too little"),
                      ("fell", "an object fell"),
                      ("allowed", "another object moved")):
        if key in reason:
            return kind
    return "other"


def chain_summary(results: list[dict], chain_length: int) -> dict:
    """Mean number of commands completed in a row from a chain's start, and success by position."""
    chains: dict[int, list[bool]] = {}
    for r in results:
        chains.setdefault(r["chain"], []).append(bool(r["success"]))
    whole = {c for c, flags in chains.items() if len(flags) == chain_length}  # a short last chain is left out
    chains = {c: chains[c] for c in whole}
    results = [r for r in results if r["chain"] in whole]
    runs = []
    for flags in chains.values():
        n = 0
        while n < len(flags) and flags[n]:
            n += 1
        runs.append(n)
    return {
        "length": chain_length,
        "n_chains": len(chains),
        "mean_completed": float(np.mean(runs)) if runs else None,
        "by_position": [_rate(r["success"] for r in results if r["position"] == p) for p in range(chain_length)],
    }


def switch_summary(results: list[dict], vocab: Vocabulary = DEFAULT_VOCABULARY) -> dict:
    kinds: dict[str, list[bool]] = {"action": [], "slot": [], "both": []}
    for r in results:
        same_a, same_s = r["action"] == r["old_action"], r["slot"] == r["old_slot"]
        kinds["slot" if same_a else "action" if same_s else "both"].append(r["success"])
    return {
        "success_rate": _rate(r["success"] for r in results),
        "by_change": {k: _rate(v) for k, v in kinds.items()},
        "by_new_action": {name: _rate(r["success"] for r in results if r["action"] == a)
                          for a, name in enumerate(vocab.actions)},
        "eval_episodes": len(results),
    }


# ---------------------------------------------------------------------------
# The namer in the stream: it runs through a whole chain without reset
# ---------------------------------------------------------------------------


def chain_sequences(results: list[dict], words: list[str], tl_hidden: Callable[[int, str], np.ndarray],
                    vocab: Vocabulary = DEFAULT_VOCABULARY):
    """Recorded chains as the namer's sequences.

    ``tl_hidden(scene index, word)`` is the localizer's hidden layer for that scene and word.  Returns
    per chain: the inputs ``[AL-HID | TL-HID]`` (T, 90) over all its windows, the per-step sentence
    targets (T, sentence units of ``vocab``), and the commands with the step at which each window starts.
    """
    chains: dict[int, list[int]] = {}
    for i, r in enumerate(results):
        chains.setdefault(r["chain"], []).append(i)
    inputs, targets, windows = [], [], []
    for idx in chains.values():
        rows, goals, starts = [], [], []
        t = 0
        for i in idx:
            r = results[i]
            cmd = Command(vocab.actions[r["action"]], words[i], vocab)
            tl = tl_hidden(r["scene"], words[i])
            rows.append(np.hstack([r["al_hid"], np.tile(tl, (len(r["al_hid"]), 1))]))
            goals.append(np.tile(cmd.sentence_code(), (len(r["al_hid"]), 1)))
            starts.append((t, cmd))
            t += len(r["al_hid"])
        inputs.append(np.vstack(rows))
        targets.append(np.vstack(goals))
        windows.append(starts)
    return inputs, targets, windows


def stream_naming_metrics(namer, inputs: list[np.ndarray], windows: list[list]) -> dict:
    """The namer through whole chains: the sentence at the end of each window, and how fast it follows a change.

    ``sentence_accuracy`` (and verb / object): share of windows whose last step names the window's
    command.  ``switch_latency_steps``: over the windows after the first of a chain (a command change)
    that end named right, the mean number of steps from the change until the sentence is the new one
    and stays so to the window's end.  ``verb_onset_step`` / ``object_onset_step``: the same for the verb
    and the object word alone, over the windows that end with it right and whose word differs from the
    last window's (or start a chain).  ``indecisive_rate``: share of
    window ends with two or more object units above 0.5.
    """
    from actionwords.namer import ACTIVE_THRESHOLD

    verbs, objects = namer.vocab.verb_slice, namer.vocab.object_slice
    outputs = namer.outputs_batch(inputs)
    verb_ok, obj_ok, sent_ok, indecisive, latency, never = [], [], [], [], [], 0
    onsets: dict[str, list[int]] = {"verb": [], "object": []}

    def onset(flags: np.ndarray) -> int:
        wrong = np.flatnonzero(~flags)
        return int(wrong[-1] + 1) if wrong.size else 0

    for y, starts in zip(outputs, windows):
        bounds = [t for t, _ in starts] + [len(y)]
        for k, (t0, cmd) in enumerate(starts):
            seg = y[t0:bounds[k + 1]]
            v = np.argmax(seg[:, verbs], axis=1) == cmd.action_index
            o = np.argmax(seg[:, objects], axis=1) == cmd.word_index
            ok = v & o
            verb_ok.append(bool(v[-1]))
            obj_ok.append(bool(o[-1]))
            sent_ok.append(bool(ok[-1]))
            indecisive.append(bool((seg[-1, objects] > ACTIVE_THRESHOLD).sum() >= 2))
            prev = starts[k - 1][1] if k > 0 else None
            for key, flags, changed in (("verb", v, prev is None or prev.action_index != cmd.action_index),
                                        ("object", o, prev is None or prev.word_index != cmd.word_index)):
                if flags[-1] and changed:  # a word that stays from the last window has no onset to measure
                    onsets[key].append(onset(flags))
            if k > 0:
                if ok[-1]:
                    latency.append(onset(ok))
                else:
                    never += 1
    changes = len(latency) + never
    return {
        "sentence_accuracy": _rate(sent_ok),
        "verb_accuracy": _rate(verb_ok),
        "object_accuracy": _rate(obj_ok),
        "indecisive_rate": _rate(indecisive),
        "verb_onset_step": float(np.mean(onsets["verb"])) if onsets["verb"] else None,
        "object_onset_step": float(np.mean(onsets["object"])) if onsets["object"] else None,
        "switch_latency_steps": float(np.mean(latency)) if latency else None,
        "switch_never_named_rate": never / changes if changes else None,
        "n_windows": len(sent_ok),
        "n_chains": len(outputs),
    }
