"""The vocabulary's rules: one-hots, slots, scenes, verbs and commands, their ranges and their messages."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from actionwords.config import load_config
from actionwords.lexicon import (
    DEFAULT_VOCABULARY,
    Command,
    Scene,
    Vocabulary,
    _number,
    all_scenes,
    one_hot,
    slot_index,
)
from actionwords.world.layout import DEFAULT_LAYOUT, Layout

SCALED = Path(__file__).resolve().parents[1] / "configs" / "scaled.toml"
FOUR = Vocabulary(("point", "touch", "push", "pull"), load_config(SCALED).world.layout())  # four slots


def error(call) -> str:
    with pytest.raises(ValueError) as err:
        call()
    return str(err.value)


def test_one_hot_and_its_range():
    assert one_hot(2, 3).tolist() == [0.0, 0.0, 1.0]
    assert error(lambda: one_hot(3, 3)) == "index 3 out of range for a one-hot of size 3"
    assert error(lambda: one_hot(-1, 3)) == "index -1 out of range for a one-hot of size 3"


def test_slot_index_by_name_or_whole_number():
    assert slot_index("right") == 2 and slot_index(np.int64(1)) == 1 and slot_index(0) == 0
    assert error(lambda: slot_index("top")) == "unknown slot 'top'; expected one of left, middle, right"
    assert error(lambda: slot_index(3)) == "slot index 3 out of range 0..2"
    assert error(lambda: slot_index(1.0)) == "slot index 1.0 out of range 0..2"
    assert FOUR.slot_index("midright") == 2 and FOUR.slot_index("right") == 3  # the vocabulary's own slots
    assert error(lambda: DEFAULT_VOCABULARY.slot_index("midright")).startswith("unknown slot")


def test_a_scene_keeps_its_vocabulary_and_stores_tuples():
    scene = Scene(["ball", "block", "cylinder"], ["red", "green", "blue"])
    assert scene.shapes == ("ball", "block", "cylinder") and isinstance(scene.shapes, tuple)
    assert scene.colors == ("red", "green", "blue") and isinstance(scene.colors, tuple)
    assert scene.vocab is DEFAULT_VOCABULARY and hash(scene) == hash(Scene(scene.shapes, scene.colors))
    four = Scene(FOUR.shapes, FOUR.colors, FOUR)
    assert four.vocab is FOUR and four.color_code().shape == (16,)
    assert str(scene) == "red ball, green block, blue cylinder"


def test_scene_messages_word_for_word():
    assert error(lambda: Scene(("ball", "block"), ("red", "green"))) == "a scene has exactly 3 objects, got 2"
    assert error(lambda: Scene(("ball", "block", "cylinder"), ("red", "green"))) == (
        "a scene has exactly 3 objects, got 3")
    assert error(lambda: Scene(("ball", "block", "cone"), ("red", "green", "blue"))) == (
        "unknown shape 'cone'; expected one of block, cylinder, ball")
    assert error(lambda: Scene(("ball", "block", "cylinder"), ("red", "green", "pink"))) == (
        "unknown colour 'pink'; expected one of red, green, blue")
    assert error(lambda: Scene(("block", "ball", "ball"), ("red", "green", "blue"))) == (
        "shape 'ball' appears twice; a scene has three distinct shapes")
    assert error(lambda: Scene(("block", "ball", "cylinder"), ("red", "blue", "blue"))) == (
        "colour 'blue' appears twice; a scene has three distinct colours")
    shapes, colors = FOUR.shapes, FOUR.colors
    assert error(lambda: Scene(shapes[:3] + shapes[2:3], colors, FOUR)) == (
        f"shape {shapes[2]!r} appears twice; a scene has four distinct shapes")


def test_parsing_a_scene_and_its_messages():
    assert Scene.parse(" Red Ball , green block,blue cylinder") == Scene(("ball", "block", "cylinder"),
                                                                          ("red", "green", "blue"))
    assert error(lambda: Scene.parse("red ball, green block")) == (
        "scene 'red ball, green block' must name 3 objects separated by commas, "
        "e.g. 'red ball, green block, blue cylinder'")
    assert error(lambda: Scene.parse("red ball, green, blue cylinder")) == (
        "scene object 'green' must be 'COLOUR SHAPE', e.g. 'red block'")
    text = ", ".join(f"{c} {s}" for c, s in zip(FOUR.colors, FOUR.shapes))
    parsed = FOUR.parse_scene(text)
    assert parsed.vocab is FOUR and str(parsed) == text
    assert Scene.parse(text, FOUR).vocab is FOUR
    assert FOUR.example_scene() == ", ".join(f"{c} {s}" for c, s in zip(FOUR.colors, FOUR.shapes[-1:]
                                                                          + FOUR.shapes[:-1]))
    assert DEFAULT_VOCABULARY.example_scene() == "red ball, green block, blue cylinder"


def test_slot_of_a_word_and_its_message():
    scene = Scene(("ball", "block", "cylinder"), ("red", "green", "blue"))
    assert scene.slot_of("green") == 1 and scene.slot_of("cylinder") == 2
    assert error(lambda: scene.slot_of("cup")) == (
        "unknown object word 'cup'; expected one of red, green, blue, block, cylinder, ball")


def test_numbers_in_words():
    assert [_number(n) for n in range(2, 8)] == ["two", "three", "four", "five", "six", "7"]


def test_every_scene_and_each_by_number_belong_to_their_vocabulary():
    scenes = all_scenes(FOUR)
    assert len(scenes) == FOUR.n_scenes == 576 and all(s.vocab is FOUR for s in scenes)
    assert FOUR.scene_at(575) == scenes[575] and FOUR.scene_at(575).vocab is FOUR
    assert all_scenes() == all_scenes(DEFAULT_VOCABULARY) and len(all_scenes()) == 36
    assert error(lambda: DEFAULT_VOCABULARY.scene_at(36)) == "scene index 36 out of range 0..35"
    assert error(lambda: DEFAULT_VOCABULARY.scene_at(-1)) == "scene index -1 out of range 0..35"


def test_a_vocabulary_checks_its_verbs_and_its_table():
    v = Vocabulary(["point", "push"])
    assert v.actions == ("point", "push") and isinstance(v.actions, tuple)
    assert error(lambda: Vocabulary("point")) == "a vocabulary needs a list of one or more verbs, got 'point'"
    assert error(lambda: Vocabulary(())) == "a vocabulary needs a list of one or more verbs, got ()"
    assert error(lambda: Vocabulary(("point",), "table")) == (
        "a vocabulary's layout must be a world.layout.Layout, got 'table'")
    one_slot = dataclasses.replace(DEFAULT_LAYOUT, slots=DEFAULT_LAYOUT.slots[:1])
    assert error(lambda: Vocabulary(("point",), one_slot)).startswith("world.slots needs at least two slots")
    assert error(lambda: Vocabulary(("Point",))) == "verb 'Point' must be one lower-case word (letters, digits, _)"
    assert error(lambda: Vocabulary(("point", "red"))) == "verb 'red' is already an object word or a slot name"
    assert error(lambda: Vocabulary(("point", "push", "push"))) == "verb 'push' appears twice"


def test_action_index_by_verb_or_whole_number():
    v = DEFAULT_VOCABULARY
    assert v.action_index("push") == 2 and v.action_index(np.int64(1)) == 1 and v.action_index(0) == 0
    assert error(lambda: v.action_index("pull")) == "unknown action 'pull'; expected one of point, touch, push"
    for bad in (3, -1, 1.0, True):
        assert error(lambda: v.action_index(bad)) == f"action index {bad!r} out of range 0..2"


def test_commands_of_a_vocabulary_and_their_messages():
    c = FOUR.command("pull", FOUR.colors[3])
    assert (c.action, c.word, c.vocab) == ("pull", FOUR.colors[3], FOUR)
    assert c.action_index == 3 and c.word_index == 3
    assert c.sentence_code().tolist() == [0, 0, 0, 1] + [0, 0, 0, 1, 0, 0, 0, 0]
    assert FOUR.parse(f"PULL {FOUR.colors[3]}") == c and str(c) == f"pull {FOUR.colors[3]}"
    assert error(lambda: Command("pull", "red")) == "unknown action word 'pull'; expected one of point, touch, push"
    assert error(lambda: Command("push", "cup")) == (
        "unknown object word 'cup'; expected one of red, green, blue, block, cylinder, ball")
    assert error(lambda: Command.parse("push")) == (
        "command 'push' must be two words, a verb (point/touch/push) and an object word, e.g. 'push red'")
    assert error(lambda: FOUR.parse("pull")) == (
        f"command 'pull' must be two words, a verb (point/touch/push/pull) and an object word, "
        f"e.g. 'pull {FOUR.colors[0]}'")


def _wide(n: int) -> Vocabulary:
    """A vocabulary of a table of ``n`` slots (the paper's shapes and colours, copied under new names; a vocabulary
    only, whose slots need not fit on the table)."""
    base = DEFAULT_LAYOUT
    slots = tuple(dataclasses.replace(base.slots[0], name=f"s{i}", y=0.03 - 0.12 * i) for i in range(n))
    shapes = tuple(dataclasses.replace(base.shapes[i % 3], name=f"shape{i}") for i in range(n))
    colors = tuple(dataclasses.replace(base.colors[i % 3], name=f"colour{i}") for i in range(n))
    return Vocabulary(("point",), Layout(slots, shapes, colors))


def test_a_scene_set_of_a_large_table_is_drawn_by_the_seed():
    from actionwords.lexicon import scene_set

    for n, size in ((6, 518_400), (7, 25_401_600), (9, 131_681_894_400)):  # the three ways of drawing
        v = _wide(n)
        assert v.n_scenes == size
        a, b = scene_set(v, 5, 0), scene_set(v, 5, 1)
        assert len(a) == len(set(a)) == 5 and a == scene_set(v, 5, 0) and a != b
        assert all(s.vocab is v for s in a)
        numbers = [_scene_number(v, s) for s in a]
        assert numbers == sorted(numbers)  # in index order
    v = _wide(4)
    assert scene_set(v, 0, 3) == all_scenes(v) and scene_set(v, 576, 3) == all_scenes(v)
    assert len(scene_set(v, 575, 3)) == 575 and len(scene_set(v, 1, 3)) == 1


def test_a_scene_sample_is_the_root_seeds_world_scenes_stream():
    from actionwords.lexicon import scene_set
    from actionwords.seeding import component_rng

    v = _wide(4)
    want = np.sort(component_rng(7, "world.scenes").choice(576, size=20, replace=False))
    assert scene_set(v, 20, 7) == [v.scene_at(int(i)) for i in want]


def _scene_number(v: Vocabulary, scene: Scene) -> int:
    """The index of ``scene`` in ``all_scenes(v)`` order, from its permutations."""
    import math

    def rank(items, order):
        pool, r = list(items), 0
        for k, x in enumerate(order):
            i = pool.index(x)
            r += i * math.factorial(len(pool) - 1)
            pool.pop(i)
        return r

    return rank(v.shapes, scene.shapes) * math.factorial(len(v.colors)) + rank(v.colors, scene.colors)


def test_every_scene_listed_one_by_one_is_the_list_of_permutations(monkeypatch):
    import actionwords.lexicon as lexicon

    v = _wide(4)
    whole = lexicon.scene_set(v, 0, 0)
    monkeypatch.setattr(lexicon, "LISTED_SCENES", 500)  # 576 scenes: listed one by one
    assert lexicon.scene_set(v, 0, 0) == whole == all_scenes(v)
    assert lexicon.scene_set(v, 576, 0) == whole


def test_a_sample_drawn_one_scene_at_a_time_is_seeded_and_distinct(monkeypatch):
    import actionwords.lexicon as lexicon

    v = _wide(4)
    monkeypatch.setattr(lexicon, "PERMUTED_SCENES", 500)  # 576 scenes: drawn one at a time
    a = lexicon.scene_set(v, 50, 3)
    assert len(a) == len(set(a)) == 50 and a == lexicon.scene_set(v, 50, 3) and a != lexicon.scene_set(v, 50, 4)
    numbers = [_scene_number(v, s) for s in a]
    assert numbers == sorted(numbers)
