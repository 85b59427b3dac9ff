"""The video of ``actionwords act``: the table over the robot's shoulder, with what the robot is told and says.

``act`` records the world's state (``qpos``) after every control step;
``render_frames`` replays the states through the ``shoulder`` camera (the
robot's left on the viewer's left) and draws on each frame: the command in
force with its step and the hand's distance to the goal, the namer's
output units (nine for the paper's verbs) as labelled bars, each slot labelled with the object standing in
it (the command's target in yellow), and at each window's end the verdict:
SUCCESS in green, or FAILED in red with the reason.  ``write_video`` writes
the frames as an MP4 (imageio-ffmpeg) or a GIF, atomically.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from actionwords.fileio import atomic_path
from actionwords.lexicon import ACTIONS, OBJECT_WORDS, RGBA

#: the camera of the videos (scene.xml): behind and above the robot's right shoulder
VIDEO_CAMERA = "shoulder"
#: frames a verdict (or a command change) stays on screen, at 10 frames/s
HOLD_FRAMES = 12

GREEN, RED, AMBER, YELLOW = (60, 200, 90), (235, 70, 60), (245, 170, 40), (255, 225, 60)


@dataclass
class Marker:
    """What to draw on one frame."""

    qpos: np.ndarray
    window: int  # index of the command in force
    step: int  # control steps done in this window
    row: int  # the namer's last output row at this frame (-1: none yet)
    hand_to_goal: float | None = None  # metres
    stage: str | None = None  # the stage of a staged goal (env.stages), e.g. "over"
    banner: tuple[str, tuple[int, int, int]] | None = None  # (text, colour) held over the frame
    hold: int = 1  # how many times the frame is shown


@dataclass
class Script:
    """The whole sequence to render: one entry per command, the markers, the namer's outputs."""

    commands: list[str]
    targets: list[str]  # the target object of each command, e.g. "red ball"
    windows: list[int]  # each command's window length (steps)
    markers: list[Marker] = field(default_factory=list)
    outputs: np.ndarray | None = None  # (T, units) the namer's outputs over the whole sequence
    verbs: tuple[str, ...] = ACTIONS  # the namer's verb units (its other units are the object words)
    words: tuple[str, ...] = OBJECT_WORDS  # the namer's object-word units
    colours: dict = field(default_factory=lambda: dict(RGBA))  # colour word -> RGBA (the table's colours)


@lru_cache(maxsize=16)
def _font(size: int, bold: bool = False):
    import matplotlib
    from PIL import ImageFont

    name = "DejaVuSans-Bold.ttf" if bold else "DejaVuSans.ttf"
    return ImageFont.truetype(os.path.join(matplotlib.get_data_path(), "fonts", "ttf", name), size)


def _unit_colour(word: str, verbs: tuple[str, ...] = ACTIONS, colours: dict | None = None) -> tuple[int, int, int]:
    colours = RGBA if colours is None else colours
    if word in colours:
        r, g, b, _ = colours[word]
        return int(255 * r), int(255 * g), int(255 * b)
    return (200, 200, 200) if word in verbs else (150, 190, 235)


def render_frames(world, script: Script, object_names: list[str], size: tuple[int, int],
                  tick=None) -> list[np.ndarray]:
    """Replay the markers' states through the video camera; every frame annotated (a held frame repeated).

    ``world``: the ``TableWorld`` the states come from (its model holds the scene's colours);
    ``object_names``: the object in each slot, left to right, e.g. ``["red ball", ...]``; ``tick(1)`` is
    called after each marker.
    """
    import mujoco

    from actionwords.world.camera import Camera, project

    width, height = size
    model = world.model
    data = mujoco.MjData(model)
    camera = Camera(model, width=width, height=height)
    try:
        frames = []
        label_points = [(x + 0.065, y, world.table_height) for x, y in world.slot_xy]
        for m in script.markers:
            data.qpos[:] = m.qpos
            mujoco.mj_forward(model, data)
            img = camera.render(data, VIDEO_CAMERA)
            labels = project(model, data, VIDEO_CAMERA, label_points, width, height)
            out = annotate(img, script, m, object_names, labels)
            frames.extend([out] * max(1, m.hold))
            if tick is not None:
                tick(1)
        return frames
    finally:
        camera.close()


def annotate(img: np.ndarray, script: Script, m: Marker, object_names: list[str], labels: np.ndarray) -> np.ndarray:
    """One frame with the command, the namer's bars, the slot labels and the banner drawn on it."""
    from PIL import Image, ImageDraw

    height, width = img.shape[:2]
    s = height / 600.0
    base = Image.fromarray(img).convert("RGBA")
    layer = Image.new("RGBA", base.size, (0, 0, 0, 0))
    draw = ImageDraw.Draw(layer)
    pad = int(10 * s)

    # slot labels, the command's target in yellow
    target = script.targets[m.window]
    f_label = _font(max(10, int(17 * s)), bold=True)
    for (u, v), name in zip(labels, object_names):
        if not np.isfinite(u):
            continue
        box = draw.textbbox((0, 0), name, font=f_label)
        w, h = box[2] - box[0], box[3] - box[1]
        x0, y0 = int(u - w / 2), int(v - h / 2)
        draw.rounded_rectangle((x0 - pad // 2, y0 - pad // 2, x0 + w + pad // 2, y0 + h + pad // 2),
                               radius=int(5 * s), fill=(0, 0, 0, 150))
        draw.text((x0 - box[0], y0 - box[1]), name, font=f_label, fill=YELLOW if name == target else (255, 255, 255))

    # the command in force, its step and the hand's distance to the goal
    f_cmd, f_small = _font(max(12, int(30 * s)), bold=True), _font(max(9, int(15 * s)))
    n = len(script.commands)
    lines = [(f'"{script.commands[m.window]}"', f_cmd, (255, 255, 255)),
             (f"command {m.window + 1} of {n}  ·  step {m.step} of {script.windows[m.window]}", f_small,
              (220, 220, 220))]
    reading = []
    if m.hand_to_goal is not None and np.isfinite(m.hand_to_goal):
        reading.append(f"hand to goal {100 * m.hand_to_goal:.1f} cm")
    if m.stage is not None:
        reading.append(f"stage: {m.stage}")
    if reading:
        lines.append(("  ·  ".join(reading), f_small, (220, 220, 220)))
    _panel(draw, (pad, pad), lines, pad)

    # the namer's output units
    _namer_bars(draw, script, m, width, pad, s)

    # the verdict, or a change of command
    if m.banner is not None:
        text, colour = m.banner
        f_ban = _font(max(11, int(24 * s)), bold=True)
        wrapped = _wrap(draw, text, f_ban, width - 6 * pad)
        line_h = int(1.3 * (draw.textbbox((0, 0), "Ag", font=f_ban)[3]))
        total = line_h * len(wrapped) + 2 * pad
        draw.rectangle((0, height - total - pad, width, height - pad), fill=(0, 0, 0, 185))
        draw.rectangle((0, height - total - pad, int(8 * s), height - pad), fill=colour + (255,))
        for i, line in enumerate(wrapped):
            draw.text((3 * pad, height - total + i * line_h), line, font=f_ban, fill=colour + (255,))
    return np.asarray(Image.alpha_composite(base, layer).convert("RGB"))


def _panel(draw, origin, lines, pad) -> None:
    x, y = origin
    boxes = [draw.textbbox((0, 0), text, font=font) for text, font, _ in lines]
    w = max(b[2] - b[0] for b in boxes)
    heights = [int(1.25 * (b[3])) for b in boxes]
    draw.rounded_rectangle((x, y, x + w + 2 * pad, y + sum(heights) + 2 * pad), radius=pad, fill=(0, 0, 0, 165))
    yy = y + pad
    for (text, font, colour), h in zip(lines, heights):
        draw.text((x + pad, yy), text, font=font, fill=colour)
        yy += h


def _namer_bars(draw, script: Script, m: Marker, width: int, pad: int, s: float) -> None:
    f_title, f_unit = _font(max(9, int(15 * s)), bold=True), _font(max(8, int(14 * s)))
    verbs = tuple(script.verbs)
    n_verbs = len(verbs)
    units = list(verbs) + list(script.words)
    row_h, label_w, bar_w, value_w = int(21 * s), int(70 * s), int(120 * s), int(52 * s)
    gap = int(8 * s)
    panel_w = label_w + bar_w + value_w + 2 * pad
    panel_h = int(26 * s) + row_h * len(units) + gap + 2 * pad
    x0, y0 = width - panel_w - pad, pad
    draw.rounded_rectangle((x0, y0, x0 + panel_w, y0 + panel_h), radius=pad, fill=(0, 0, 0, 165))
    y = None if script.outputs is None or m.row < 0 else script.outputs[m.row]
    draw.text((x0 + pad, y0 + pad), "the namer says" if y is not None else "the namer: (no input yet)",
              font=f_title, fill=(255, 255, 255))
    best = set()
    if y is not None:
        best = {int(np.argmax(y[:n_verbs])), n_verbs + int(np.argmax(y[n_verbs:]))}
    top = y0 + pad + int(26 * s)
    for u, name in enumerate(units):
        yy = top + u * row_h + (gap if u >= n_verbs else 0)
        bold = u in best
        font = _font(max(8, int(14 * s)), bold=True) if bold else f_unit
        colour = (255, 255, 255) if bold else (185, 185, 185)
        draw.text((x0 + pad, yy), name, font=font, fill=colour)
        bx = x0 + pad + label_w
        draw.rectangle((bx, yy + int(3 * s), bx + bar_w, yy + row_h - int(5 * s)), outline=(110, 110, 110))
        if y is not None:
            v = float(y[u])
            filled = int(bar_w * min(max(v, 0.0), 1.0))
            if filled > 0:
                draw.rectangle((bx, yy + int(3 * s), bx + filled, yy + row_h - int(5 * s)),
                               fill=_unit_colour(name, verbs, script.colours) + (255 if bold else 150,))
            draw.text((bx + bar_w + int(6 * s), yy), f"{v:+.2f}", font=font, fill=colour)


def _wrap(draw, text: str, font, max_width: int) -> list[str]:
    words, lines, line = text.split(), [], ""
    for word in words:
        trial = f"{line} {word}".strip()
        if line and draw.textlength(trial, font=font) > max_width:
            lines.append(line)
            line = word
        else:
            line = trial
    return lines + ([line] if line else [])


def write_video(path: str | os.PathLike, frames: list[np.ndarray], fps: int = 10) -> Path:
    """Frames as an MP4 (imageio-ffmpeg; a GIF without it, the returned path saying so) or a GIF. Atomic."""
    import imageio.v2 as imageio

    path = Path(path)
    if path.suffix.lower() == ".mp4":
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError:
            path = path.with_suffix(".gif")  # no ffmpeg: a GIF instead, said in the result
    with atomic_path(path) as tmp:
        if path.suffix.lower() == ".mp4":
            with imageio.get_writer(tmp, format="FFMPEG", fps=fps, macro_block_size=8) as writer:
                for img in frames:
                    writer.append_data(img)
        else:
            imageio.mimsave(tmp, frames, format="GIF", duration=1000.0 / fps, loop=0)
    return path
