"""The table is configuration: ``[world] slots``, ``shapes``, ``colors`` and ``max_scenes`` build the world."""

from __future__ import annotations

import json
import os
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np
import pytest

from actionwords import dataset
from actionwords.cli import main
from actionwords.config import Config, from_dict, load_config, read_file
from actionwords.lexicon import DEFAULT_VOCABULARY, Vocabulary, all_scenes, scene_set
from actionwords.world.build import build_spec, scene_xml_path
from actionwords.world.layout import DEFAULT_LAYOUT, Colour, Layout, Shape, Slot
from actionwords.world.physics import TableWorld
from actionwords.world.reach import check_reach, unreachable

SCALED = Path(__file__).resolve().parents[1] / "configs" / "scaled.toml"


def scaled_layout() -> Layout:
    return load_config(SCALED).world.layout()


def one_line_error(capsys, argv) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("actionwords: error: "), err
    return err


def world_toml(tmp_path, slots=None, extra: str = "") -> str:
    slots = slots or [("left", 0.25, 0.03), ("middle", 0.25, -0.09), ("right", 0.25, -0.21)]
    text = "[world]\nslots = [" + ", ".join(f'{{name = "{n}", x = {x}, y = {y}}}' for n, x, y in slots) + "]\n"
    path = tmp_path / "world.toml"
    path.write_text(text + extra)
    return str(path)


def _saved(model) -> bytes:
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "m.mjb")
        mujoco.mj_saveModel(model, path, None)
        return Path(path).read_bytes()


# -- the model ---------------------------------------------------------------------------------------------------


def test_the_papers_layout_builds_the_scene_files_model_byte_for_byte():
    assert _saved(build_spec(DEFAULT_LAYOUT).compile()) == _saved(mujoco.MjModel.from_xml_path(scene_xml_path()))


def test_a_four_slot_world_has_its_objects_slots_and_keyframe():
    layout = scaled_layout()
    world = TableWorld(layout=layout)
    m = world.model
    assert world.shapes == ("block", "cylinder", "ball", "capsule")
    np.testing.assert_allclose(world.slot_xy, [[0.25, 0.05], [0.25, -0.05], [0.25, -0.15], [0.25, -0.25]])
    assert m.geom("capsule").type == mujoco.mjtGeom.mjGEOM_CAPSULE and m.geom("capsule").condim == 6
    assert m.key("home").qpos.shape == (m.nq,)
    scene = Vocabulary(layout=layout).parse_scene("yellow capsule, red block, green ball, blue cylinder")
    world.reset(scene, np.radians([0.0, 10.0, 0.0, 20.0]))
    assert tuple(m.geom_rgba[m.geom("capsule").id]) == pytest.approx((0.9, 0.8, 0.1, 1.0))
    np.testing.assert_allclose(world.object_top("capsule"), [0.25, 0.05, world.table_height + 0.04])
    start = world.object_positions()
    for _ in range(25):  # 1 s: every object stands still where it was put (the capsule lies, the ball rests)
        world.step(np.radians([0.0, 10.0, 0.0, 20.0]), 8)
    assert np.abs(world.object_positions() - start).max() < 0.002
    assert not world.fallen().any() and world.contacts()[0].shape == (4,)


def test_the_eye_sees_every_object_of_a_four_slot_world():
    from actionwords.world.camera import EYE_HEIGHT, EYE_WIDTH, project

    layout = scaled_layout()
    m = build_spec(layout).compile()
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    assert m.cam_fovy[m.camera("eye").id] > 17.0  # widened from the scene file's 17 degrees
    z = float(m.site("slot_left").pos[2])
    corners = [(s.x + dx, s.y + dy, z + dz) for s in layout.slots for dx in (-0.03, 0.03) for dy in (-0.04, 0.04)
               for dz in (0.0, 0.056)]
    uv = project(m, d, "eye", corners, EYE_WIDTH, EYE_HEIGHT)
    assert np.all((uv[:, 0] > 0) & (uv[:, 0] < EYE_WIDTH) & (uv[:, 1] > 0) & (uv[:, 1] < EYE_HEIGHT))


# -- scenes, words, sizes ----------------------------------------------------------------------------------------


def test_scene_numbers_follow_the_list_and_a_sample_is_seeded():
    v = Vocabulary(("point", "touch", "push", "pull"), scaled_layout())
    assert v.n_scenes == 576 and v.object_words == ("red", "green", "blue", "yellow", "block", "cylinder", "ball",
                                                    "capsule")
    scenes = all_scenes(v)
    assert [v.scene_at(i) for i in (0, 1, 100, 575)] == [scenes[i] for i in (0, 1, 100, 575)]
    a, b = scene_set(v, 60, 0), scene_set(v, 60, 1)
    assert len(a) == 60 == len(set(a)) and a == scene_set(v, 60, 0) and a != b and set(a) <= set(scenes)
    assert scene_set(DEFAULT_VOCABULARY, 0, 5) == all_scenes()


def test_every_size_follows_the_table():
    cfg = load_config(SCALED)
    v = cfg.vocabulary
    assert dataset.input_size(v) == 1200 + 4 * 4 + 8 and dataset.input_size() == dataset.N_INPUT == 1215
    assert v.parse("touch capsule").target_code().shape == (8,) and v.parse("pull yellow").sentence_code().shape \
        == (12,)
    assert len(cfg.scenes()) == 120 and cfg.world.n_scenes() * v.n_object_words == 960
    from actionwords.world.env import ICubTableEnv

    env = ICubTableEnv(cfg.env, vocab=v)
    obs, info = env.reset(seed=0, options={"action": "pull", "slot": "right"})
    assert obs.shape == (4 + 1 + 4 + 4 + 5 + 3,) and info["slot"] == 3  # joints, touch, verbs, slots, stage, offset
    assert len(env.object_names()) == 4
    env.close()


# -- refused worlds ----------------------------------------------------------------------------------------------


def test_a_slot_out_of_reach_is_refused_naming_it_fast_and_once():
    far = Layout((Slot("near", 0.25, 0.03), Slot("mid", 0.25, -0.09), Slot("far", 0.6, -0.21)),
                 DEFAULT_LAYOUT.shapes, DEFAULT_LAYOUT.colors)
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match=r"world.slots: the arm cannot reach slot 'far' at x = 0.600"):
        check_reach(far)
    assert time.perf_counter() - t0 < 2.0
    t0 = time.perf_counter()
    assert unreachable(far) and time.perf_counter() - t0 < 0.01  # cached
    assert unreachable(DEFAULT_LAYOUT) == () and unreachable(scaled_layout()) == ()


def test_the_cli_refuses_an_unreachable_world_in_one_line_before_training(tmp_path, capsys):
    config = world_toml(tmp_path, [("left", 0.25, 0.03), ("middle", 0.25, -0.09), ("far", 0.5, -0.21)])
    out = tmp_path / "run"
    err = one_line_error(capsys, ["train", "--quick", "--config", config, "--out", str(out), "--no-progress"])
    assert "the arm cannot reach slot 'far'" in err and "x = 0.500" in err
    assert not out.exists() and not list(tmp_path.glob("run*"))


BAD_WORLDS = {
    "unknown primitive": ('shapes = [{name = "block", type = "cube", size = [0.025, 0.025, 0.025]}, '
                          '{name = "cylinder", type = "cylinder", size = [0.025, 0.028]}, '
                          '{name = "ball", type = "sphere", size = [0.028]}]', r"type 'cube'.*box, cylinder, sphere"),
    "duplicate slot": ('slots = [{name = "left", x = 0.25, y = 0.03}, {name = "left", x = 0.25, y = -0.09}, '
                       '{name = "right", x = 0.25, y = -0.21}]', r"world.slots: the name 'left' appears twice"),
    "colour without rgb": ('colors = [{name = "red", rgb = [1, 0, 0]}, {name = "green"}, '
                           '{name = "blue", rgb = [0, 0, 1]}]', r"world.colors\[1\].rgb is missing \(of 'green'\)"),
    "rgb out of range": ('colors = [{name = "red", rgb = [2, 0, 0]}, {name = "green", rgb = [0, 1, 0]}, '
                         '{name = "blue", rgb = [0, 0, 1]}]', r"colour 'red' needs rgb, three values in 0..1"),
    "wrong size count": ('shapes = [{name = "block", type = "box", size = [0.025]}, '
                         '{name = "cylinder", type = "cylinder", size = [0.025, 0.028]}, '
                         '{name = "ball", type = "sphere", size = [0.028]}]', r"'block' \(box\) needs 3 size values"),
    "a colour word as a shape": ('shapes = [{name = "red", type = "box", size = [0.025, 0.025, 0.025]}, '
                                 '{name = "cylinder", type = "cylinder", size = [0.025, 0.028]}, '
                                 '{name = "ball", type = "sphere", size = [0.028]}]', r"'red' is already a name"),
    "fewer colours than slots": ('colors = [{name = "red", rgb = [1, 0, 0]}, {name = "green", rgb = [0, 1, 0]}]',
                                 r"as many entries as world.slots \(3\)"),
    "slots too close": ('slots = [{name = "left", x = 0.25, y = 0.03}, {name = "middle", x = 0.25, y = -0.03}, '
                        '{name = "right", x = 0.25, y = -0.21}]', r"'left' and 'middle' are 6.0 cm apart"),
    "a part of the room": ('shapes = [{name = "table", type = "box", size = [0.025, 0.025, 0.025]}, '
                           '{name = "cylinder", type = "cylinder", size = [0.025, 0.028]}, '
                           '{name = "ball", type = "sphere", size = [0.028]}]', r"'table' is already the name"),
    "unknown key": ('slots = [{name = "left", x = 0.25, y = 0.03, z = 0.5}, {name = "middle", x = 0.25, y = -0.09}, '
                    '{name = "right", x = 0.25, y = -0.21}]', r"unknown config key world.slots\[0\].z"),
    "negative max_scenes": ("max_scenes = -1", r"world.max_scenes must be an integer >= 0"),
    "a verb named like a slot": ('actions = ["point", "touch", "far"]\nslots = [{name = "left", x = 0.25, y = 0.03}, '
                                 '{name = "middle", x = 0.25, y = -0.09}, {name = "far", x = 0.25, y = -0.21}]',
                                 r"world.actions: verb 'far' is already an object word or a slot name"),
}


@pytest.mark.parametrize("name", list(BAD_WORLDS))
def test_a_bad_world_is_a_config_error_naming_the_key(name, tmp_path, capsys):
    text, pattern = BAD_WORLDS[name]
    path = tmp_path / "bad.toml"
    path.write_text("[world]\n" + text + "\n")
    with pytest.raises(ValueError, match=pattern):
        load_config(path)
    one_line_error(capsys, ["train", "--quick", "--config", str(path), "--out", str(tmp_path / "run"),
                            "--no-progress"])


def test_n_train_is_checked_against_the_data_set(tmp_path):
    with pytest.raises(ValueError, match=r"experiment.n_train must be in 1..215 \(the localizer's data set has 216"):
        from_dict({"experiment": {"n_train": 216}})
    assert load_config(SCALED).experiment.n_train == 640  # of 120 scenes x 8 words = 960


def test_a_table_round_trips_through_the_run_config():
    cfg = load_config(SCALED)
    again = from_dict(json.loads(cfg.to_json()))
    assert again == cfg and again.world.layout() == cfg.world.layout()
    assert Config().world.layout() == DEFAULT_LAYOUT


def test_a_layout_knows_its_shapes_geometry():
    capsule = Shape("capsule", "capsule", (0.02, 0.015))
    assert capsule.half_height == 0.02 and capsule.half_extent == (0.02, 0.035) and capsule.rolls
    block = Shape("block", "box", (0.025, 0.025, 0.025))
    assert block.footprint == pytest.approx(0.0354, abs=1e-4) and not block.rolls
    assert Shape("egg", "ellipsoid", (0.03, 0.02, 0.015)).half_height == 0.015
    assert Colour("red", (0.85, 0.1, 0.1)).rgba == (0.85, 0.1, 0.1, 1.0)


# -- a whole run on a 4-verb, 4-slot table ------------------------------------------------------------------------


def test_a_four_verb_four_slot_world_trains_acts_and_reports(tmp_path, capsys):
    """configs/scaled.toml with 16 scenes (test_configs.py trains it as it is)."""
    values = read_file(SCALED)
    values["world"]["max_scenes"] = 16
    values["experiment"]["n_train"] = 96
    values["experiment"]["heldout"] = True  # the rotation of held-out pairs over four verbs and four slots
    config = tmp_path / "scaled16.json"
    config.write_text(json.dumps(values))
    out = tmp_path / "scaled"
    assert main(["train", "--quick", "--seed", "2", "--config", str(config), "--out", str(out),
                 "--no-progress"]) == 0
    capsys.readouterr()
    metrics = json.loads((out / "metrics.json").read_text())
    assert list(metrics["action"]["by_action"]) == ["point", "touch", "push", "pull"]
    assert list(metrics["action"]["by_position"]) == ["left", "midleft", "midright", "right"]
    assert "pull right" in metrics["action"]["by_pair"] or "pull left" in metrics["action"]["by_pair"]
    loc = metrics["localizer"]
    assert loc["n_train"] + loc["n_test"] == 16 * 8 and set(loc["test_errors"]["by_word"]) >= {"yellow", "capsule"}
    assert len(metrics["generalisation"]["heldout"]["pairs"]) == 4
    with np.load(out / "actor_critic.npz") as z:
        assert list(z["shape"]) == [21, 4]  # 4 joints + touch + 4 verbs + 4 slots + 5 stages + 3 offset
    with np.load(out / "localizer.npz") as z:
        assert z["W1"].shape == (1224, 50) and z["W2"].shape == (50, 4)
    assert "action success: midleft slot" in (out / "report.html").read_text()

    assert main(["act", str(out), "pull yellow", "--seed", "1", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["command"] == "pull yellow" and len(result["scene"].split(",")) == 4
    assert result["target_slot"] in ("left", "midleft", "midright", "right")
    assert main(["act", str(out), "touch capsule", "--scene", "red capsule, green ball, blue block, yellow cylinder",
                 "--then", "point yellow"]) == 0
    text = capsys.readouterr().out
    assert "command 1 of 2: touch capsule" in text and "(truly: left)" in text
    err = one_line_error(capsys, ["act", str(out), "touch cube"])
    assert "red, green, blue, yellow, block, cylinder, ball, capsule" in err
    err = one_line_error(capsys, ["act", str(out), "touch ball", "--scene", "red ball, green block, blue cylinder"])
    assert "4 objects" in err
    assert main(["report", str(out)]) == 0


def test_a_sweep_summarises_the_tables_own_slots():
    from actionwords.analysis.stats import HEADLINE, headline

    assert headline() == HEADLINE
    v = load_config(SCALED).vocabulary
    keys = headline(v.actions, v.slots)
    assert [k for k in keys if k.startswith("action.by_position.")] == [
        "action.by_position.left", "action.by_position.midleft", "action.by_position.midright",
        "action.by_position.right"]
    assert "action.by_action.pull" in keys and "action.held_to_end.by_action.pull" in keys
