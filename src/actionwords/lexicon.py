"""The vocabulary of the task, in one place: words, commands, scenes, encodings.

Orders fixed here are the orders of every one-hot vector in the project:

- ``ACTIONS``      -> the ACTION input of the actor and the verb units of the namer
- ``OBJECT_WORDS`` -> the TARGET input of the localizer (3 colour words, then
  3 shape words) and the object units of the namer
- ``SLOTS``        -> the POSITION output of the localizer and TGT-POSITION of the actor
- ``COLORS``       -> the COLOR input of the localizer (3 units per slot)

A scene is written left to right from the robot's point of view:
``"red ball, green block, blue cylinder"``.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

ACTIONS: tuple[str, ...] = ("point", "touch", "push")
COLORS: tuple[str, ...] = ("red", "green", "blue")
SHAPES: tuple[str, ...] = ("block", "cylinder", "ball")
SLOTS: tuple[str, ...] = ("left", "middle", "right")
OBJECT_WORDS: tuple[str, ...] = COLORS + SHAPES
SENTENCE_UNITS: tuple[str, ...] = ACTIONS + OBJECT_WORDS

N_ACTIONS = len(ACTIONS)
N_SLOTS = len(SLOTS)
N_OBJECT_WORDS = len(OBJECT_WORDS)
N_SENTENCE_UNITS = len(SENTENCE_UNITS)

RGBA: dict[str, tuple[float, float, float, float]] = {
    "red": (0.85, 0.1, 0.1, 1.0),
    "green": (0.1, 0.7, 0.15, 1.0),
    "blue": (0.1, 0.2, 0.85, 1.0),
}


def one_hot(index: int, size: int) -> np.ndarray:
    """A float64 vector of ``size`` zeros with a one at ``index``."""
    if not 0 <= index < size:
        raise ValueError(f"index {index} out of range for a one-hot of size {size}")
    v = np.zeros(size)
    v[index] = 1.0
    return v


def slot_index(slot: int | str) -> int:
    """Slot name or index -> index 0..2; ``ValueError`` naming a bad value."""
    if isinstance(slot, str):
        if slot not in SLOTS:
            raise ValueError(f"unknown slot {slot!r}; expected one of {', '.join(SLOTS)}")
        return SLOTS.index(slot)
    if isinstance(slot, (int, np.integer)) and 0 <= int(slot) < N_SLOTS:
        return int(slot)
    raise ValueError(f"slot index {slot!r} out of range 0..{N_SLOTS - 1}")


@dataclass(frozen=True)
class Scene:
    """Three objects on the table, left to right: a shape and a colour in each slot."""

    shapes: tuple[str, str, str]
    colors: tuple[str, str, str]

    def __post_init__(self) -> None:
        shapes, colors = tuple(self.shapes), tuple(self.colors)
        if len(shapes) != N_SLOTS or len(colors) != N_SLOTS:
            raise ValueError(f"a scene has exactly {N_SLOTS} objects, got {len(shapes)}")
        for s in shapes:
            if s not in SHAPES:
                raise ValueError(f"unknown shape {s!r}; expected one of {', '.join(SHAPES)}")
        for c in colors:
            if c not in COLORS:
                raise ValueError(f"unknown colour {c!r}; expected one of {', '.join(COLORS)}")
        if len(set(shapes)) != N_SLOTS:
            dup = next(s for s in shapes if shapes.count(s) > 1)
            raise ValueError(f"shape {dup!r} appears twice; a scene has three distinct shapes")
        if len(set(colors)) != N_SLOTS:
            dup = next(c for c in colors if colors.count(c) > 1)
            raise ValueError(f"colour {dup!r} appears twice; a scene has three distinct colours")
        object.__setattr__(self, "shapes", shapes)
        object.__setattr__(self, "colors", colors)

    @classmethod
    def parse(cls, text: str) -> "Scene":
        """``"red ball, green block, blue cylinder"`` (left to right) -> Scene."""
        parts = [p.strip() for p in str(text).split(",")]
        if len(parts) != N_SLOTS:
            raise ValueError(
                f"scene {text!r} must name {N_SLOTS} objects separated by commas, "
                "e.g. 'red ball, green block, blue cylinder'"
            )
        shapes, colors = [], []
        for part in parts:
            words = part.lower().split()
            if len(words) != 2:
                raise ValueError(f"scene object {part!r} must be 'COLOUR SHAPE', e.g. 'red ball'")
            colors.append(words[0])
            shapes.append(words[1])
        return cls(tuple(shapes), tuple(colors))

    def __str__(self) -> str:
        return ", ".join(f"{c} {s}" for c, s in zip(self.colors, self.shapes))

    def slot_of(self, word: str) -> int:
        """The slot holding the object a colour or shape word refers to."""
        if word in COLORS:
            return self.colors.index(word)
        if word in SHAPES:
            return self.shapes.index(word)
        raise ValueError(f"unknown object word {word!r}; expected one of {', '.join(OBJECT_WORDS)}")

    def color_code(self) -> np.ndarray:
        """COLOR input of the localizer: 9 units, 3 per slot, one-hot colour in each."""
        return np.concatenate([one_hot(COLORS.index(c), len(COLORS)) for c in self.colors])


def all_scenes() -> list[Scene]:
    """The 6 shape orders x 6 colour orders = 36 scenes, in a fixed order."""
    return [
        Scene(shapes, colors)
        for shapes in itertools.permutations(SHAPES)
        for colors in itertools.permutations(COLORS)
    ]


@dataclass(frozen=True)
class Command:
    """A two-word command "VERB OBJECT-WORD", e.g. ``Command("push", "red")``."""

    action: str
    word: str

    def __post_init__(self) -> None:
        if self.action not in ACTIONS:
            raise ValueError(f"unknown action word {self.action!r}; expected one of {', '.join(ACTIONS)}")
        if self.word not in OBJECT_WORDS:
            raise ValueError(f"unknown object word {self.word!r}; expected one of {', '.join(OBJECT_WORDS)}")

    @classmethod
    def parse(cls, text: str) -> "Command":
        words = str(text).lower().split()
        if len(words) != 2:
            raise ValueError(
                f"command {text!r} must be two words, a verb ({'/'.join(ACTIONS)}) and an object word, "
                "e.g. 'push red'"
            )
        return cls(words[0], words[1])

    def __str__(self) -> str:
        return f"{self.action} {self.word}"

    @property
    def action_index(self) -> int:
        return ACTIONS.index(self.action)

    @property
    def word_index(self) -> int:
        return OBJECT_WORDS.index(self.word)

    def target_code(self) -> np.ndarray:
        """TARGET input of the localizer: one-hot over the 6 object words."""
        return one_hot(self.word_index, N_OBJECT_WORDS)

    def sentence_code(self) -> np.ndarray:
        """SENTENCE target of the namer: verb one-hot (3) then object-word one-hot (6)."""
        return np.concatenate([one_hot(self.action_index, N_ACTIONS), self.target_code()])


def all_commands() -> list[Command]:
    """3 verbs x 6 object words = 18 commands."""
    return [Command(a, w) for a in ACTIONS for w in OBJECT_WORDS]
