"""Commands given to the trained robot in one scene; the namer names what it does step by step.

``act`` is what ``actionwords act`` runs.  Under the command-stream protocol
(the default) the commands form one stream: the first starts from a posture
drawn by the seed, each gets a window of ``env.episode_steps`` control steps
and is judged at the window's end (``env.judge``: success and, on a failure,
the reason); between commands the arm stays where it is and the objects are
tidied back into their slots (same scene).  With ``switch_at`` the second
command replaces the first at that step of the first window, and gets a full
window of its own (``rollout.Switch``).  The namer runs through the whole
sequence without reset; its input at each step is the actor's hidden layer
(AL-HID) and the localizer's hidden layer (TL-HID) for (scene, the word of the
command in force).

Under the first-success protocol (``configs/first_success.toml``) ``act``
runs one command, ended at the step at which it succeeds, as it always has.

``video``: an MP4 (or GIF) over the robot's shoulder with the command, the
namer's output units and each window's verdict drawn on the frames
(``experiment.video``).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from actionwords import dataset
from actionwords.experiment.runs import Run
from actionwords.experiment.video import HOLD_FRAMES, AMBER, GREEN, RED, Marker, Script, render_frames, write_video
from actionwords.jsonio import jsonable
from actionwords.lexicon import Command, Scene, one_hot
from actionwords.progress import Progress
from actionwords.rollout import Switch, rollout
from actionwords.seeding import component_rng, component_seed
from actionwords.world.env import ICubTableEnv

__all__ = ["act", "write_video"]

#: the default size of ``--video`` (at least 640 x 480)
VIDEO_SIZE = (800, 600)


@dataclass
class _Given:
    """One command as the robot is given it: the word's slot, the localizer's answer, what the actor sees."""

    command: Command
    slot: int  # the true slot of the word's object
    seen_slot: int  # the localizer's answer
    code: np.ndarray  # TGT-POSITION the actor sees
    tl_out: np.ndarray
    tl_hid: np.ndarray


class _Recorder:
    """Per step of the sequence: the hand's distance to the goal and the contacts; the states for a video."""

    def __init__(self, env, video: bool):
        self.env, self.video = env, video
        self.steps: list[dict] = []
        self.markers: list[Marker] = []

    def start(self, window: int, row: int) -> None:
        if self.video:
            stages = self.env.goal.stages
            self.markers.append(Marker(self.env.world.data.qpos.copy(), window, 0, row,
                                       float(self.env.memory.last_distance),
                                       stage=None if stages is None else stages.name))

    def step(self, window: int, step_in_window: int, info: dict) -> None:
        snap = self.env.snapshot()
        names = self.env.object_names()
        self.steps.append({
            "hand_to_goal": float(info["hand_to_goal"]),
            "contacts": [names[i] for i in np.flatnonzero(snap.arm_contacts)],
            "touch": bool(snap.touch),
            **({"stage": info["stage"]} if "stage" in info else {}),  # staged goals (env.stages)
        })
        if self.video:
            self.markers.append(Marker(self.env.world.data.qpos.copy(), window, step_in_window,
                                       len(self.steps) - 1, float(info["hand_to_goal"]), stage=info.get("stage")))


def _check_video(video) -> Path | None:
    if video is None:
        return None
    video = Path(video)
    if video.suffix.lower() not in (".mp4", ".gif"):
        raise ValueError(f"argument --video: invalid value {str(video)!r}: a file name ending in .mp4 or .gif "
                         "is needed")
    if not video.parent.is_dir():
        raise ValueError(f"argument --video: invalid value {str(video)!r}: its folder {str(video.parent)!r} "
                         "does not exist")
    return video


def act(run: Run, command: str, scene: str | None = None, seed: int | None = None,
        video: str | os.PathLike | None = None, video_size: tuple[int, int] = VIDEO_SIZE,
        then: list[str] | tuple[str, ...] = (), switch_at: int | None = None,
        progress: Progress | None = None) -> dict:
    """Give the trained robot ``command`` (then each of ``then``) in one scene; what the namer says at each step.

    The localizer reads the rendered scene and each command's object word; the actor acts greedily from a
    posture drawn by ``seed``.  ``then``: commands that follow, each with a full window, the arm kept
    (a chain); with ``switch_at`` = K the first of them replaces ``command`` at step K of its window.
    Returns, for the first command, ``command``, ``success``, ``reason``, ``steps``, ``sentence`` and the
    per-step ``trace`` (plus the localizer's answer and the final distance), and the same per command
    under ``commands``.  ``progress``: shows the video's rendering.
    """
    cfg, vocab = run.config, run.model.vocab
    stream = cfg.protocol.name == "stream"
    commands = [vocab.parse(command)] + [vocab.parse(c) for c in then]
    seed = cfg.seed if seed is None else int(seed)
    if not 0 <= seed < 2**32:
        raise ValueError(f"argument --seed: invalid value {str(seed)!r}: an integer in [0, 2**32) is needed")
    window = cfg.env.episode_steps
    if not stream and len(commands) > 1:
        raise ValueError("argument --then: this run uses the first-success protocol (one command per episode); "
                         "--then and --switch-at need a run of the command-stream protocol")
    if switch_at is not None:
        if len(commands) < 2:
            raise ValueError("argument --switch-at: needs a --then command to change to")
        if not 1 <= int(switch_at) < window:
            raise ValueError(f"argument --switch-at: invalid value {str(switch_at)!r}: a step in [1, {window - 1}] "
                             "is needed")
        switch_at = int(switch_at)
    if scene is None:
        the_scene = vocab.scene_at(int(component_rng(seed, "act.scene").integers(vocab.n_scenes)))
    else:
        the_scene = vocab.parse_scene(scene)
    video = _check_video(video)

    data = dataset.build(cfg.vision, scenes=[the_scene])
    given = []
    for cmd in commands:
        x = dataset.localizer_input(data.images[0], the_scene, cmd.word)
        tl_out = run.model.localizer.forward(x)
        true_slot = the_scene.slot_of(cmd.word)
        seen_slot = int(np.argmax(tl_out))
        code = one_hot(true_slot if cfg.experiment.target_source == "truth" else seen_slot, vocab.n_slots)
        given.append(_Given(cmd, true_slot, seen_slot, code, tl_out, run.model.localizer.hidden(x)))

    env = ICubTableEnv(cfg.env, vocab=vocab)
    rec = _Recorder(env, video is not None)
    agent = run.model.agent
    try:
        g = given[0]
        obs, info = env.reset(seed=component_seed(seed, "act.posture"),
                              options={"scene": the_scene, "action": g.command.action_index, "slot": g.slot,
                                       "target_code": g.code})
        rec.start(0, -1)
        if stream:
            windows = _stream(env, agent, given, window, switch_at, the_scene, rec)
        else:
            windows = [_first_success(env, agent, window, obs, rec)]
        object_names = [f"{c} {s}" for c, s in zip(the_scene.colors, the_scene.shapes)]
        inputs = np.vstack([np.hstack([w["al_hid"], np.tile(given[w["index"]].tl_hid, (len(w["al_hid"]), 1))])
                            for w in windows])
        trace = run.model.namer.name(inputs)
        steps = trace.to_json()
        for k, s in enumerate(steps):
            s.update(rec.steps[k])
        per_command = []
        t0 = 0
        for w in windows:
            g = given[w["index"]]
            n = len(w["al_hid"])
            part = [dict(s, step=s["step"] - t0, t=s["step"]) for s in steps[t0:t0 + n]]
            entry = {
                "command": str(g.command),
                "success": w["success"],
                "reason": w["reason"],
                "steps": n,
                "sentence": f"{part[-1]['verb']} {part[-1]['object']}",
                "start_step": t0,
                "target_slot": vocab.slots[g.slot],
                "localizer_slot": vocab.slots[g.seen_slot],
                "localizer_output": [float(v) for v in g.tl_out],
                "final_distance": w["final_distance"],
                "target_displacement": w["target_displacement"],
                "trace": part,
            }
            if "replaced_at" in w:
                entry["replaced_at"] = w["replaced_at"]
            per_command.append(entry)
            t0 += n
        if video is not None:
            script = Script([str(g.command) for g in given], [_target_name(the_scene, g.slot) for g in given],
                            [window] * len(given), rec.markers, trace.outputs, vocab.actions, vocab.object_words,
                            {c.name: c.rgba for c in vocab.layout.colors})
            _mark_verdicts(script, per_command)
            with (progress or Progress(False)).bar(len(script.markers), "render video") as bar:
                frames = render_frames(env.world, script, object_names, video_size, tick=bar.update)
    finally:
        env.close()
    first = per_command[0]
    result = {
        "command": first["command"],
        "scene": str(the_scene),
        "seed": seed,
        "protocol": cfg.protocol.name,
        "success": first["success"],
        "reason": first["reason"],
        "steps": first["steps"],
        "sentence": first["sentence"],
        "trace": first["trace"],
        "target_slot": first["target_slot"],
        "localizer_slot": first["localizer_slot"],
        "localizer_output": first["localizer_output"],
        "target_source": cfg.experiment.target_source,
        "final_distance": first["final_distance"],
        "target_displacement": first["target_displacement"],
        "switch_at": switch_at,
        "commands": per_command,
    }
    if video is not None:
        result["video"] = str(write_video(video, frames))
    return jsonable(result)


def _target_name(scene: Scene, slot: int) -> str:
    return f"{scene.colors[slot]} {scene.shapes[slot]}"


def _stream(env, agent, given: list[_Given], window: int, switch_at: int | None, scene: Scene,
            rec: _Recorder) -> list[dict]:
    """The commands as one stream: windows judged at their end, the arm kept, the objects tidied between."""
    out: list[dict] = []
    k = 0
    if switch_at is not None:
        new = given[1]

        def on_step(t, obs, action, info):
            rec.step(0 if t < switch_at else 1, t + 1 if t < switch_at else t + 1 - switch_at, info)

        res = rollout(env, agent, window, switch=Switch(switch_at, new.command.action_index, new.slot, new.code),
                      record=True, on_step=on_step)
        before = res["command"] == 0
        out.append({"index": 0, "al_hid": res["al_hid"][before], "success": None,
                    "reason": f'changed to "{new.command}" at step {switch_at} (not judged)',
                    "replaced_at": switch_at, "final_distance": None, "target_displacement": None})
        out.append(_window(1, res, res["al_hid"][~before]))
        k = 2
    for i in range(k, len(given)):
        if i > 0:
            g = given[i]
            env.reset(options={"arm": "keep", "scene": scene, "action": g.command.action_index, "slot": g.slot,
                               "target_code": g.code})
            rec.start(i, len(rec.steps) - 1)
        res = rollout(env, agent, window, record=True,
                      on_step=lambda t, obs, action, info, i=i: rec.step(i, t + 1, info))
        out.append(_window(i, res, res["al_hid"]))
    return out


def _window(index: int, res: dict, al_hid: np.ndarray) -> dict:
    return {"index": index, "al_hid": al_hid, "success": bool(res["success"]),
            "reason": res["reason"], "final_distance": float(res["final_distance"]),
            "target_displacement": float(res["target_moved"])}


def _first_success(env, agent, window: int, obs, rec: _Recorder) -> dict:
    """One episode ended at the first step at which the command succeeds (the first-success protocol)."""
    al_hid = []
    info: dict = {}
    for t in range(window):
        al_hid.append(agent.hidden(obs))
        obs, _, terminated, truncated, info = env.step(agent.act(obs))
        rec.step(0, t + 1, info)
        if terminated or truncated:
            break
    success = bool(info["is_success"])
    return {"index": 0, "al_hid": np.array(al_hid), "success": success,
            "reason": "" if success else env.judge().reason,
            "final_distance": float(info["hand_to_goal"]),
            "target_displacement": float(info.get("target_displacement", float("nan")))}


def _mark_verdicts(script: Script, per_command: list[dict]) -> None:
    """Each window's last frame held with its verdict; a changed command's frame held with the change."""
    last: dict[int, int] = {}
    for k, m in enumerate(script.markers):
        last[m.window] = k
    for i, entry in enumerate(per_command):
        if i not in last:
            continue
        m = script.markers[last[i]]
        if entry["success"] is None:
            m.banner = (entry["reason"].replace(" (not judged)", ""), AMBER)
        elif entry["success"]:
            m.banner = (f'SUCCESS: "{entry["command"]}"', GREEN)
        else:
            m.banner = (f'FAILED: {entry["reason"]}', RED)
        m.hold = HOLD_FRAMES
