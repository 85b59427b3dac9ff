"""The command word of every episode and what the actor is told: the localizer's answers and the plans.

``LocalizerTable`` holds what the trained localizer says for every (scene,
word); ``CommandWords`` gives each episode its word and the TGT-POSITION the
actor sees; the plans list evaluation and namer episodes as (action, slot,
scene index); ``namer_inputs`` joins an episode's AL-HID with its TL-HID.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable

import numpy as np

from actionwords import dataset
from actionwords.lexicon import DEFAULT_VOCABULARY, Command, Scene, Vocabulary, one_hot
from actionwords.localizer import TargetLocalizer


@dataclass
class LocalizerTable:
    """What the trained localizer says for every (scene, word): one-hot answer, outputs, TL-HID."""

    scenes: list[Scene]
    codes: np.ndarray  # (n_scenes, object words, slots) one-hot of the winning slot
    outputs: np.ndarray  # (n_scenes, object words, slots)
    hidden: np.ndarray  # (n_scenes, object words, H) TL-HID

    @classmethod
    def build(cls, localizer: TargetLocalizer, data: dataset.LocalizerData) -> "LocalizerTable":
        n, n_words = len(data.scenes), data.vocab.n_object_words
        out = localizer.forward(data.X)
        hid = localizer.hidden(data.X)
        outputs = np.zeros((n, n_words, out.shape[1]))
        hidden = np.zeros((n, n_words, hid.shape[1]))
        outputs[data.scene_index, data.word_index] = out
        hidden[data.scene_index, data.word_index] = hid
        codes = np.eye(out.shape[1])[np.argmax(outputs, axis=2)]
        return cls(list(data.scenes), codes, outputs, hidden)

    def index(self, scene: Scene) -> int:
        return self._index[scene]

    def word(self, word: str) -> int:
        """The index of an object word in the table's rows."""
        return self.scenes[0].vocab.object_words.index(word)

    def __post_init__(self) -> None:
        self._index = {s: i for i, s in enumerate(self.scenes)}


class CommandWords:
    """The ``target_code`` callback of ``cacla.train``/``evaluate`` that also gives each episode its word.

    Called once per episode (and once more where the command changes) with
    (scene, action, true slot).  The word is the next of ``planned`` words if
    given, otherwise drawn by ``rng`` between the colour word and the shape word
    of the object in the slot.  Returns the TGT-POSITION the actor sees: the
    localizer's one-hot answer for (scene, word), or the true slot
    (``source="truth"``).  ``words`` logs the words in call order.
    """

    def __init__(self, table: LocalizerTable, source: str, rng: np.random.Generator | None = None,
                 planned: Iterable[str] | None = None):
        self.table, self.source, self.rng = table, source, rng
        self._planned = iter(planned) if planned is not None else None
        self.words: list[str] = []
        self.correct: list[bool] = []  # whether the localizer's answer was the true slot

    def __call__(self, scene: Scene, action: int, slot: int) -> np.ndarray:
        if self._planned is not None:
            word = next(self._planned)
            if scene.slot_of(word) != slot:
                raise RuntimeError(f"planned word {word!r} is not the object in slot {slot} of {scene}")
        else:
            word = scene.colors[slot] if self.rng.random() < 0.5 else scene.shapes[slot]
        self.words.append(word)
        code = self.table.codes[self.table.index(scene), self.table.word(word)]
        self.correct.append(bool(np.argmax(code) == slot))
        if self.source == "truth":
            return one_hot(slot, len(code))
        return code.copy()


def combo_plan(combos: list[tuple[int, int]], per_combo: int, rng: np.random.Generator,
               n_scenes: int) -> list[tuple[int, int, int]]:
    """``per_combo`` episodes (action, slot, scene index) of each pair, scenes drawn by ``rng``."""
    return [(a, s, int(rng.integers(n_scenes))) for a, s in combos for _ in range(per_combo)]


def namer_inputs(results: list[dict], words: list[str], table: LocalizerTable, scenes: list[Scene],
                 vocab: Vocabulary = DEFAULT_VOCABULARY):
    """Per episode: inputs ``[AL-HID | TL-HID]`` (T, 90) and the command executed (a verb of ``vocab``)."""
    inputs, commands = [], []
    for r, word in zip(results, words):
        al_hid = r["al_hid"]
        tl_hid = table.hidden[table.index(scenes[r["scene"]]), table.word(word)]
        inputs.append(np.hstack([al_hid, np.tile(tl_hid, (len(al_hid), 1))]))
        commands.append(Command(vocab.actions[r["action"]], word, vocab))
    return inputs, commands


def namer_plan(n: int, rng: np.random.Generator, scenes: list[Scene], chain_length: int = 1,
               vocab: Vocabulary = DEFAULT_VOCABULARY) -> tuple[list[tuple[int, int, int]], list[str]]:
    """``n`` commands (action, slot, scene index) cycling through every command of ``vocab`` (18 for the paper's
    verbs) in shuffled rounds, and their words; each run of ``chain_length`` commands keeps one random scene
    (1: a scene per command)."""
    commands = vocab.commands()
    episodes, words = [], []
    while len(episodes) < n:
        for k in rng.permutation(len(commands)):
            if len(episodes) == n:
                break
            if len(episodes) % chain_length == 0:
                si = int(rng.integers(len(scenes)))
            cmd = commands[k]
            episodes.append((cmd.action_index, scenes[si].slot_of(cmd.word), si))
            words.append(cmd.word)
    return episodes, words
