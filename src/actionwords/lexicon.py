"""The vocabulary of the task, in one place: words, commands, scenes, encodings.

A run's words are a :class:`Vocabulary`: its verbs come from the run's config
(``world.actions``; the paper's ``ACTIONS`` by default), its object words and
slots from the table's layout (``world.slots``, ``world.shapes``,
``world.colors``: ``world.layout.Layout``; the paper's three shapes, three
colours and three slots by default).  Its orders are the orders of every
one-hot vector in the project:

- ``actions``      -> the ACTION input of the actor and the verb units of the namer
- ``object_words`` -> the TARGET input of the localizer (the colour words, then
  the shape words) and the object units of the namer
- ``slots``        -> the POSITION output of the localizer and TGT-POSITION of the actor
- ``colors``       -> the COLOR input of the localizer (one unit per colour, per slot)

The module constants (``ACTIONS``, ``N_ACTIONS``, ``SENTENCE_UNITS``, ...) are
the paper's vocabulary, ``DEFAULT_VOCABULARY``.

A scene puts every shape in one slot, in one colour each: ``n! x n!`` scenes for
``n`` slots (36 for the paper's table), numbered as ``all_scenes`` lists them
(``Vocabulary.scene_at``); ``scene_set`` is a run's: all of them, or a seeded
sample (``world.max_scenes``).

A scene is written left to right from the robot's point of view:
``"red ball, green block, blue cylinder"``.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from actionwords.world.layout import DEFAULT_LAYOUT, Layout

ACTIONS: tuple[str, ...] = ("point", "touch", "push")
COLORS: tuple[str, ...] = DEFAULT_LAYOUT.color_names  # red, green, blue
SHAPES: tuple[str, ...] = DEFAULT_LAYOUT.shape_names  # block, cylinder, ball
SLOTS: tuple[str, ...] = DEFAULT_LAYOUT.slot_names  # left, middle, right
OBJECT_WORDS: tuple[str, ...] = COLORS + SHAPES
SENTENCE_UNITS: tuple[str, ...] = ACTIONS + OBJECT_WORDS

N_ACTIONS = len(ACTIONS)
N_SLOTS = len(SLOTS)
N_OBJECT_WORDS = len(OBJECT_WORDS)
N_SENTENCE_UNITS = len(SENTENCE_UNITS)
N_SCENES = math.factorial(len(SHAPES)) * math.factorial(len(COLORS))  # every order of the shapes and the colours

RGBA: dict[str, tuple[float, float, float, float]] = {c.name: c.rgba for c in DEFAULT_LAYOUT.colors}


def one_hot(index: int, size: int) -> np.ndarray:
    """A float64 vector of ``size`` zeros with a one at ``index``."""
    if not 0 <= index < size:
        raise ValueError(f"index {index} out of range for a one-hot of size {size}")
    v = np.zeros(size)
    v[index] = 1.0
    return v


def slot_index(slot: int | str, slots: tuple[str, ...] = SLOTS) -> int:
    """Slot name or index -> index into ``slots``; ``ValueError`` naming a bad value."""
    if isinstance(slot, str):
        if slot not in slots:
            raise ValueError(f"unknown slot {slot!r}; expected one of {', '.join(slots)}")
        return slots.index(slot)
    if isinstance(slot, (int, np.integer)) and 0 <= int(slot) < len(slots):
        return int(slot)
    raise ValueError(f"slot index {slot!r} out of range 0..{len(slots) - 1}")


@dataclass(frozen=True)
class Scene:
    """The objects on the table, left to right: a shape and a colour in each slot (of ``vocab``'s table)."""

    shapes: tuple[str, ...]
    colors: tuple[str, ...]
    vocab: "Vocabulary | None" = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        vocab = DEFAULT_VOCABULARY if self.vocab is None else self.vocab
        shapes, colors = tuple(self.shapes), tuple(self.colors)
        n = vocab.n_slots
        if len(shapes) != n or len(colors) != n:
            raise ValueError(f"a scene has exactly {n} objects, got {len(shapes)}")
        for s in shapes:
            if s not in vocab.shapes:
                raise ValueError(f"unknown shape {s!r}; expected one of {', '.join(vocab.shapes)}")
        for c in colors:
            if c not in vocab.colors:
                raise ValueError(f"unknown colour {c!r}; expected one of {', '.join(vocab.colors)}")
        if len(set(shapes)) != n:
            dup = next(s for s in shapes if shapes.count(s) > 1)
            raise ValueError(f"shape {dup!r} appears twice; a scene has {_number(n)} distinct shapes")
        if len(set(colors)) != n:
            dup = next(c for c in colors if colors.count(c) > 1)
            raise ValueError(f"colour {dup!r} appears twice; a scene has {_number(n)} distinct colours")
        object.__setattr__(self, "shapes", shapes)
        object.__setattr__(self, "colors", colors)
        object.__setattr__(self, "vocab", vocab)

    @classmethod
    def parse(cls, text: str, vocab: "Vocabulary | None" = None) -> "Scene":
        """``"red ball, green block, blue cylinder"`` (left to right) -> Scene."""
        vocab = DEFAULT_VOCABULARY if vocab is None else vocab
        n = vocab.n_slots
        example = vocab.example_scene()
        parts = [p.strip() for p in str(text).split(",")]
        if len(parts) != n:
            raise ValueError(f"scene {text!r} must name {n} objects separated by commas, e.g. '{example}'")
        shapes, colors = [], []
        for part in parts:
            words = part.lower().split()
            if len(words) != 2:
                raise ValueError(f"scene object {part!r} must be 'COLOUR SHAPE', e.g. "
                                 f"'{vocab.colors[0]} {vocab.shapes[0]}'")
            colors.append(words[0])
            shapes.append(words[1])
        return cls(tuple(shapes), tuple(colors), vocab)

    def __str__(self) -> str:
        return ", ".join(f"{c} {s}" for c, s in zip(self.colors, self.shapes))

    def slot_of(self, word: str) -> int:
        """The slot holding the object a colour or shape word refers to."""
        if word in self.colors:
            return self.colors.index(word)
        if word in self.shapes:
            return self.shapes.index(word)
        raise ValueError(f"unknown object word {word!r}; expected one of {', '.join(self.vocab.object_words)}")

    def color_code(self) -> np.ndarray:
        """COLOR input of the localizer: a one-hot colour per slot (9 units for the paper's table)."""
        colors = self.vocab.colors
        return np.concatenate([one_hot(colors.index(c), len(colors)) for c in self.colors])


def _number(n: int) -> str:
    return {2: "two", 3: "three", 4: "four", 5: "five", 6: "six"}.get(n, str(n))


def _permutation(items: tuple[str, ...], rank: int) -> tuple[str, ...]:
    """The ``rank``-th permutation of ``items`` in ``itertools.permutations`` order."""
    pool, out = list(items), []
    for k in range(len(pool), 0, -1):
        i, rank = divmod(rank, math.factorial(k - 1))
        out.append(pool.pop(i))
    return tuple(out)


def all_scenes(vocab: "Vocabulary | None" = None) -> list[Scene]:
    """Every order of the shapes x every order of the colours (6 x 6 = 36 scenes for the paper's table)."""
    vocab = DEFAULT_VOCABULARY if vocab is None else vocab
    return [
        Scene(shapes, colors, vocab)
        for shapes in itertools.permutations(vocab.shapes)
        for colors in itertools.permutations(vocab.colors)
    ]


#: ``scene_set`` lists every scene of a table with more than this many one by one (``Vocabulary.scene_at``), not
#: through ``itertools.permutations``; and draws a sample from more than ``PERMUTED_SCENES`` one scene at a time
LISTED_SCENES = 100_000
PERMUTED_SCENES = 10_000_000


def scene_set(vocab: "Vocabulary", max_scenes: int, seed: int) -> list[Scene]:
    """A run's scenes: every scene of ``vocab``'s table (``all_scenes`` order), or, when there are more than
    ``max_scenes`` (> 0), that many of them drawn by the root seed's stream ``"world.scenes"``, in index order."""
    n = vocab.n_scenes
    if max_scenes <= 0 or n <= max_scenes:
        return all_scenes(vocab) if n <= LISTED_SCENES else [vocab.scene_at(i) for i in range(n)]
    from actionwords.seeding import component_rng

    rng = component_rng(seed, "world.scenes")
    if n <= PERMUTED_SCENES:
        chosen = rng.choice(n, size=max_scenes, replace=False)
    else:  # too many to permute: draw until there are enough distinct ones
        found: set[int] = set()
        while len(found) < max_scenes:
            found.add(int(rng.integers(n)))
        chosen = np.array(sorted(found))
    return [vocab.scene_at(int(i)) for i in np.sort(chosen)]


@dataclass(frozen=True)
class Vocabulary:
    """The words of a run: its verbs (``world.actions``) and its table's object words and slots (``layout``).

    Immutable; built from the config (``Config.vocabulary``) and handed to the environment, the namer, the
    evaluation and the report, which size their one-hot blocks and their tables by it.  A verb is one
    lower-case word that is neither an object word nor a slot name.  ``Vocabulary()`` is the paper's.
    """

    actions: tuple[str, ...] = ACTIONS
    layout: Layout = DEFAULT_LAYOUT

    def __post_init__(self) -> None:
        actions = tuple(self.actions) if isinstance(self.actions, (list, tuple)) else None
        if not actions:
            raise ValueError(f"a vocabulary needs a list of one or more verbs, got {self.actions!r}")
        if not isinstance(self.layout, Layout):
            raise ValueError(f"a vocabulary's layout must be a world.layout.Layout, got {self.layout!r}")
        if self.layout is not DEFAULT_LAYOUT:
            self.layout.check()
        taken = set(self.layout.color_names + self.layout.shape_names + self.layout.slot_names)
        for verb in actions:
            if not isinstance(verb, str) or not verb.isidentifier() or verb != verb.lower():
                raise ValueError(f"verb {verb!r} must be one lower-case word (letters, digits, _)")
            if verb in taken:
                raise ValueError(f"verb {verb!r} is already an object word or a slot name")
        if len(set(actions)) != len(actions):
            dup = next(a for a in actions if actions.count(a) > 1)
            raise ValueError(f"verb {dup!r} appears twice")
        object.__setattr__(self, "actions", actions)

    # the table's words: its layout's
    colors = property(lambda self: self.layout.color_names)
    shapes = property(lambda self: self.layout.shape_names)
    slots = property(lambda self: self.layout.slot_names)

    @property
    def object_words(self) -> tuple[str, ...]:
        """The colour words, then the shape words."""
        return self.layout.color_names + self.layout.shape_names

    @property
    def sentence_units(self) -> tuple[str, ...]:
        """The namer's output units: the verbs, then the object words."""
        return self.actions + self.object_words

    @property
    def n_actions(self) -> int:
        return len(self.actions)

    @property
    def n_slots(self) -> int:
        return len(self.layout.slots)

    @property
    def n_object_words(self) -> int:
        return len(self.layout.colors) + len(self.layout.shapes)

    @property
    def n_sentence_units(self) -> int:
        return len(self.actions) + self.n_object_words

    @property
    def verb_slice(self) -> slice:
        """The verb units of a sentence code."""
        return slice(0, len(self.actions))

    @property
    def object_slice(self) -> slice:
        """The object-word units of a sentence code."""
        return slice(len(self.actions), len(self.actions) + self.n_object_words)

    @property
    def pairs(self) -> list[tuple[int, int]]:
        """Every (action index, slot index) pair, in table order."""
        return [(a, s) for a in range(len(self.actions)) for s in range(self.n_slots)]

    @property
    def n_scenes(self) -> int:
        """Every order of the shapes x every order of the colours."""
        return math.factorial(len(self.layout.shapes)) * math.factorial(len(self.layout.colors))

    def scene_at(self, index: int) -> Scene:
        """Scene number ``index`` of ``all_scenes(self)``, without listing them."""
        if not 0 <= int(index) < self.n_scenes:
            raise ValueError(f"scene index {index!r} out of range 0..{self.n_scenes - 1}")
        i, j = divmod(int(index), math.factorial(len(self.layout.colors)))
        return Scene(_permutation(self.shapes, i), _permutation(self.colors, j), self)

    def example_scene(self) -> str:
        """Text of a scene, e.g. "red ball, green block, blue cylinder" (for messages)."""
        return ", ".join(f"{c} {s}" for c, s in zip(self.colors, self.shapes[-1:] + self.shapes[:-1]))

    def parse_scene(self, text: str) -> Scene:
        """``"red ball, green block, blue cylinder"`` (left to right) -> a scene of this table."""
        return Scene.parse(text, self)

    def slot_index(self, slot: int | str) -> int:
        """A slot's name or index -> its index."""
        return slot_index(slot, self.slots)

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
        return [Command(a, w, self) for a in self.actions for w in self.object_words]


#: the paper's vocabulary: point, touch, push
DEFAULT_VOCABULARY = Vocabulary()


@dataclass(frozen=True)
class Command:
    """A two-word command "VERB OBJECT-WORD", e.g. ``Command("push", "red")``, its verb one of ``vocab``'s."""

    action: str
    word: str
    vocab: Vocabulary = field(default=DEFAULT_VOCABULARY, compare=False, repr=False)

    def __post_init__(self) -> None:
        actions, words = self.vocab.actions, self.vocab.object_words
        if self.action not in actions:
            raise ValueError(f"unknown action word {self.action!r}; expected one of {', '.join(actions)}")
        if self.word not in words:
            raise ValueError(f"unknown object word {self.word!r}; expected one of {', '.join(words)}")

    @classmethod
    def parse(cls, text: str, vocab: Vocabulary = DEFAULT_VOCABULARY) -> "Command":
        words = str(text).lower().split()
        if len(words) != 2:
            raise ValueError(
                f"command {text!r} must be two words, a verb ({'/'.join(vocab.actions)}) and an object word, "
                f"e.g. '{vocab.actions[-1]} {vocab.colors[0]}'"
            )
        return cls(words[0], words[1], vocab)

    def __str__(self) -> str:
        return f"{self.action} {self.word}"

    @property
    def action_index(self) -> int:
        return self.vocab.actions.index(self.action)

    @property
    def word_index(self) -> int:
        return self.vocab.object_words.index(self.word)

    def target_code(self) -> np.ndarray:
        """TARGET input of the localizer: one-hot over the object words."""
        return one_hot(self.word_index, self.vocab.n_object_words)

    def sentence_code(self) -> np.ndarray:
        """SENTENCE target of the namer: verb one-hot, then object-word one-hot (``Vocabulary.sentence_units``)."""
        return np.concatenate([one_hot(self.action_index, self.vocab.n_actions), self.target_code()])


def all_commands(vocab: Vocabulary = DEFAULT_VOCABULARY) -> list[Command]:
    """Every verb x every object word: 3 x 6 = 18 commands for the paper's vocabulary."""
    return vocab.commands()
