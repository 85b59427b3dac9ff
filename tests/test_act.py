"""``act`` on the command stream and its video: chains, a changed command, the shoulder camera, the frames."""

from __future__ import annotations

import numpy as np
import pytest

from actionwords.experiment import act as act_module
from actionwords.experiment.act import VIDEO_SIZE, act
from actionwords.experiment.runs import load_run
from actionwords.experiment.video import VIDEO_CAMERA, Marker, Script, annotate
from actionwords.world.camera import project
from actionwords.world.env import EnvConfig, ICubTableEnv


@pytest.fixture(scope="module")
def run(quick_run):
    return load_run(quick_run)


@pytest.fixture
def short_run(run):
    """The run with 12-step windows: a chain and its video in a few seconds."""
    import copy
    import dataclasses

    short = copy.copy(run)
    short.model = dataclasses.replace(run.model, config=copy.deepcopy(run.config))
    short.model.config.env = dataclasses.replace(run.config.env, episode_steps=12)
    return short


def test_the_video_camera_sees_the_robots_left_on_the_left_and_the_table_in_the_frame():
    env = ICubTableEnv(EnvConfig())
    try:
        env.reset(seed=0, options={"scene": "red ball, green block, blue cylinder"})
        w = env.world
        width, height = VIDEO_SIZE
        assert width >= 640 and height >= 480
        slots = project(w.model, w.data, VIDEO_CAMERA, [(x, y, w.table_height) for x, y in w.slot_xy], width, height)
        assert slots[0, 0] < slots[1, 0] < slots[2, 0]  # left, middle, right slot from the viewer's left
        assert np.all((slots > 0) & (slots < [width, height]))
        # the table top's corners reach the frame's edges: the table fills the frame
        m, d = w.model, w.data
        top = m.geom("table_top")
        centre, half = d.geom_xpos[top.id], m.geom_size[top.id]
        corners = [centre + [sx * half[0], sy * half[1], half[2]] for sx in (-1, 1) for sy in (-1, 1)]
        uv = project(m, d, VIDEO_CAMERA, corners, width, height)
        assert uv[:, 0].min() < 0.1 * width and uv[:, 0].max() > 0.9 * width
        assert uv[:, 1].min() < 0.1 * height and uv[:, 1].max() > 0.9 * height
    finally:
        env.close()


def test_a_chain_and_its_video(short_run, tmp_path):
    run = short_run
    res = act(run, "push red", then=["touch ball"], scene="red ball, green block, blue cylinder", seed=1,
              video=tmp_path / "chain.gif", video_size=(320, 240))
    first, second = res["commands"]
    assert first["steps"] == second["steps"] == run.config.env.episode_steps
    from actionwords.tasks.base import STAGE_KINDS

    stages = [s["stage"] for s in first["trace"]]  # staged goals: the stage of every step
    assert run.config.env.stages and len(stages) == first["steps"] and set(stages) <= set(STAGE_KINDS)
    assert res["video"].endswith("chain.gif")
    import imageio.v2 as imageio

    frames = imageio.mimread(tmp_path / "chain.gif")
    assert frames[0].shape[:2] == (240, 320)
    assert len(frames) >= 2  # identical held frames may be merged by the GIF writer
    # the same commands give the same trace (the video changes nothing)
    again = act(run, "push red", then=["touch ball"], scene="red ball, green block, blue cylinder", seed=1)
    assert [c["trace"] for c in again["commands"]] == [c["trace"] for c in res["commands"]]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # written atomically


def test_the_frame_shows_the_verdict_in_its_colour():
    script = Script(["push red"], ["red ball"], [60], [], np.zeros((1, 9)))
    img = np.full((480, 640, 3), 128, dtype=np.uint8)
    labels = np.array([[160.0, 240.0], [320.0, 240.0], [480.0, 240.0]])
    names = ["red ball", "green block", "blue cylinder"]
    plain = annotate(img, script, Marker(np.zeros(1), 0, 5, 0, 0.1), names, labels)
    for colour, banner in (((235, 70, 60), "FAILED: the red ball moved 1.9 of 5.0 cm"), ((60, 200, 90), "SUCCESS")):
        out = annotate(img, script, Marker(np.zeros(1), 0, 60, 0, 0.1, banner=(banner, colour)), names, labels)
        bottom = out[-80:].reshape(-1, 3)
        assert (np.abs(bottom.astype(int) - colour).sum(axis=1) < 30).sum() > 200  # the banner's colour is drawn
        assert not (np.abs(plain[-80:].reshape(-1, 3).astype(int) - colour).sum(axis=1) < 30).any()
    staged = annotate(img, script, Marker(np.zeros(1), 0, 5, 0, 0.1, stage="behind"), names, labels)
    assert np.any(staged[:160, :400] != plain[:160, :400])  # the stage is written beside the distance, top left
    assert np.array_equal(staged[200:], plain[200:])


def test_act_checks_its_arguments_before_it_runs(run, tmp_path):
    with pytest.raises(ValueError, match="needs a --then"):
        act(run, "push red", switch_at=5)
    with pytest.raises(ValueError, match=r"a step in \[1, 59\]"):
        act(run, "push red", then=["touch ball"], switch_at=60)
    with pytest.raises(ValueError, match="its folder"):
        act(run, "push red", video=tmp_path / "nope" / "v.mp4")
    assert act_module.write_video  # the writer stays importable from act
