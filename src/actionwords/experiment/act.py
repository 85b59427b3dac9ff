"""One episode of one command: the trained robot acts in a scene, the namer names it step by step.

``act`` is what ``actionwords act`` runs; ``write_video`` makes its MP4 (or GIF)
from the overview camera with the namer's current words on the frames.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from actionwords import dataset
from actionwords.experiment.runs import Run
from actionwords.fileio import atomic_path
from actionwords.jsonio import jsonable
from actionwords.lexicon import N_SLOTS, SLOTS, Command, Scene, all_scenes, one_hot
from actionwords.namer import NamingTrace
from actionwords.seeding import component_rng, component_seed
from actionwords.world.env import ICubTableEnv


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
