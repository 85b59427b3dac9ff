"""The vocabulary of the task, in one place: words, commands, scenes, encodings.

A run's words are a :class:`Vocabulary`: its verbs come from the run's config
(``world.actions``; the paper's ``ACTIONS`` by default), the object words and
the slots are those of the table (the scene file has three shapes in three
slots).  Its orders are the orders of every one-hot vector in the project:

- ``actions``      -> the ACTION input of the actor and the verb units of the namer
- ``object_words`` -> the TARGET input of the localizer (the colour words, then
  the shape words) and the object units of the namer
- ``slots``        -> the POSITION output of the localizer and TGT-POSITION of the actor
- ``colors``       -> the COLOR input of the localizer (one unit per colour, per slot)

The module constants (``ACTIONS``, ``N_ACTIONS``, ``SENTENCE_UNITS``, ...) are
the paper's vocabulary, ``DEFAULT_VOCABULARY``.

A scene is written left to right from the robot's point of view:
``"red ball, green block, blue cylinder"``.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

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
N_SCENES = math.factorial(len(SHAPES)) * math.factorial(len(COLORS))  # every order of the shapes and the colours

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
class Vocabulary:
    """The words of a run: its verbs (``world.actions``) and the table's object words and slots.

    Immutable; built from the config (``Config.vocabulary``) and handed to the environment, the namer, the
    evaluation and the report, which size their one-hot blocks and their tables by it.  A verb is one
    lower-case word that is neither an object word nor a slot name.  ``Vocabulary()`` is the paper's.
    """

    actions: tuple[str, ...] = ACTIONS

    def __post_init__(self) -> None:
        actions = tuple(self.actions) if isinstance(self.actions, (list, tuple)) else None
        if not actions:
            raise ValueError(f"a vocabulary needs a list of one or more verbs, got {self.actions!r}")
        for verb in actions:
            if not isinstance(verb, str) or not verb.isidentifier() or verb != verb.lower():
                raise ValueError(f"verb {verb!r} must be one lower-case word (letters, digits, _)")
            if verb in OBJECT_WORDS or verb in SLOTS:
                raise ValueError(f"verb {verb!r} is already an object word or a slot name")
        if len(set(actions)) != len(actions):
            dup = next(a for a in actions if actions.count(a) > 1)
            raise ValueError(f"verb {dup!r} appears twice")
        object.__setattr__(self, "actions", actions)

    # the table's words: fixed by the scene file
    colors = property(lambda self: COLORS)
    shapes = property(lambda self: SHAPES)
    slots = property(lambda self: SLOTS)
    object_words = property(lambda self: OBJECT_WORDS)

    @property
    def sentence_units(self) -> tuple[str, ...]:
        """The namer's output units: the verbs, then the object words."""
        return self.actions + OBJECT_WORDS

    @property
    def n_actions(self) -> int:
        return len(self.actions)

    @property
    def n_slots(self) -> int:
        return len(SLOTS)

    @property
    def n_sentence_units(self) -> int:
        return len(self.actions) + len(OBJECT_WORDS)

    @property
    def verb_slice(self) -> slice:
        """The verb units of a sentence code."""
        return slice(0, len(self.actions))

    @property
    def object_slice(self) -> slice:
        """The object-word units of a sentence code."""
        return slice(len(self.actions), len(self.actions) + len(OBJECT_WORDS))

    @property
    def pairs(self) -> list[tuple[int, int]]:
        """Every (action index, slot index) pair, in table order."""
        return [(a, s) for a in range(len(self.actions)) for s in range(len(SLOTS))]

    def action_index(self, action: int | str) -> int:
        """A verb or its index -> its index; ``ValueError`` naming a bad value."""
        if isinstance(action, str):
            if action not in self.actions:
                raise ValueError(f"unknown action {action!r}; expected one of {', '.join(self.actions)}")
            return self.actions.index(action)
        if isinstance(action, (int, np.integer)) and not isinstance(action, bool) \
                and 0 <= int(action) < len(self.actions):
            return int(action)
        raise ValueError(f"action index {action!r} out of range 0..{len(self.actions) - 1}")

    def command(self, action: str, word: str) -> "Command":
        return Command(action, word, self)

    def parse(self, text: str) -> "Command":
        """``"push red"`` -> the command, its verb one of this vocabulary's."""
        return Command.parse(text, self)

    def commands(self) -> list["Command"]:
        """Every verb x every object word, verbs first."""
        return [Command(a, w, self) for a in self.actions for w in OBJECT_WORDS]


#: the paper's vocabulary: point, touch, push
DEFAULT_VOCABULARY = Vocabulary()


@dataclass(frozen=True)
class Command:
    """A two-word command "VERB OBJECT-WORD", e.g. ``Command("push", "red")``, its verb one of ``vocab``'s."""

    action: str
    word: str
    vocab: Vocabulary = field(default=DEFAULT_VOCABULARY, compare=False, repr=False)

    def __post_init__(self) -> None:
        actions = self.vocab.actions
        if self.action not in actions:
            raise ValueError(f"unknown action word {self.action!r}; expected one of {', '.join(actions)}")
        if self.word not in OBJECT_WORDS:
            raise ValueError(f"unknown object word {self.word!r}; expected one of {', '.join(OBJECT_WORDS)}")

    @classmethod
    def parse(cls, text: str, vocab: Vocabulary = DEFAULT_VOCABULARY) -> "Command":
        words = str(text).lower().split()
        if len(words) != 2:
            raise ValueError(
                f"command {text!r} must be two words, a verb ({'/'.join(vocab.actions)}) and an object word, "
                "e.g. 'push red'"
            )
        return cls(words[0], words[1], vocab)

    def __str__(self) -> str:
        return f"{self.action} {self.word}"

    @property
    def action_index(self) -> int:
        return self.vocab.actions.index(self.action)

    @property
    def word_index(self) -> int:
        return OBJECT_WORDS.index(self.word)

    def target_code(self) -> np.ndarray:
        """TARGET input of the localizer: one-hot over the object words."""
        return one_hot(self.word_index, N_OBJECT_WORDS)

    def sentence_code(self) -> np.ndarray:
        """SENTENCE target of the namer: verb one-hot, then object-word one-hot (``Vocabulary.sentence_units``)."""
        return np.concatenate([one_hot(self.action_index, self.vocab.n_actions), self.target_code()])


def all_commands(vocab: Vocabulary = DEFAULT_VOCABULARY) -> list[Command]:
    """Every verb x every object word: 3 x 6 = 18 commands for the paper's vocabulary."""
    return vocab.commands()
