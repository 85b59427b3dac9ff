"""The table's layout: its slots, the shapes that stand in them and the colours they may have.

A ``Layout`` is what ``[world] slots``, ``shapes`` and ``colors`` configure;
``physics.build_model`` builds the MuJoCo model from it (a free body per shape,
a site per slot) and ``lexicon.Vocabulary`` carries its words.  The default is
the paper's table: three slots at x = 0.25 m, 12 cm apart, a 5 cm block, a
cylinder and a ball, red, green and blue.

A scene puts every shape in one slot and gives every shape one colour, so a
layout has as many shapes and as many colours as slots: every object word of
a scene names exactly one object.

Each shape is a MuJoCo primitive standing on the table: ``box`` (half sizes x,
y, z), ``cylinder`` (radius, half height), ``sphere`` (radius), ``capsule``
(radius, half length; it lies along the table's y axis, as a capsule stood on
end would topple) and ``ellipsoid`` (semi-axes x, y, z, standing on its z
semi-axis).  The round ones (sphere, capsule, ellipsoid) get rolling friction
(``condim`` 6), as the paper's ball has.

Nothing here imports MuJoCo; the checks that need the model (the table's
extent, the arm's reach) live in ``physics`` and ``reach``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

#: MuJoCo primitives an object may be, and how many size values each takes
PRIMITIVES: dict[str, int] = {"box": 3, "cylinder": 2, "sphere": 1, "capsule": 2, "ellipsoid": 3}
#: primitives that roll: contact with rolling friction, as the paper's ball
ROUND = ("sphere", "capsule", "ellipsoid")
#: an object's sizes are kept within these bounds (m): the hand is 2 cm thick, the slots about 10 cm apart
MIN_SIZE, MAX_SIZE = 0.01, 0.06
#: free room left between two objects' footprints in neighbouring slots (m)
MIN_GAP = 0.02
_WORD = re.compile(r"[a-z][a-z0-9_]*\Z")


@dataclass(frozen=True)
class Slot:
    """A place on the table, by name, at (x, y) in the world frame (x forward from the robot, y to its left)."""

    name: str
    x: float
    y: float


@dataclass(frozen=True)
class Shape:
    """An object: its word, its MuJoCo primitive and the primitive's size (half sizes and radii, m)."""

    name: str
    type: str
    size: tuple[float, ...]

    @property
    def half_height(self) -> float:
        """The height of the object's centre above the table when it stands in its slot."""
        t, s = self.type, self.size
        return float(s[2] if t in ("box", "ellipsoid") else s[1] if t == "cylinder" else s[0])

    @property
    def half_extent(self) -> tuple[float, float]:
        """Half the object's extent along the table's x and y."""
        t, s = self.type, self.size
        if t in ("box", "ellipsoid"):
            return float(s[0]), float(s[1])
        if t == "capsule":  # lying along y
            return float(s[0]), float(s[0] + s[1])
        return float(s[0]), float(s[0])

    @property
    def footprint(self) -> float:
        """The radius of a circle on the table that holds the object however it is turned about z."""
        hx, hy = self.half_extent
        return math.hypot(hx, hy) if self.type == "box" else max(hx, hy)

    @property
    def rolls(self) -> bool:
        return self.type in ROUND


@dataclass(frozen=True)
class Colour:
    """A colour word and its RGB (each in 0..1)."""

    name: str
    rgb: tuple[float, ...]

    @property
    def rgba(self) -> tuple[float, float, float, float]:
        return (float(self.rgb[0]), float(self.rgb[1]), float(self.rgb[2]), 1.0)


@dataclass(frozen=True)
class Layout:
    """Slots, shapes and colours of the table; ``check()`` refuses a layout that cannot be built."""

    slots: tuple[Slot, ...]
    shapes: tuple[Shape, ...]
    colors: tuple[Colour, ...]

    @property
    def slot_names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.slots)

    @property
    def shape_names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.shapes)

    @property
    def color_names(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.colors)

    def shape(self, name: str) -> Shape:
        for s in self.shapes:
            if s.name == name:
                return s
        raise ValueError(f"unknown shape {name!r}; expected one of {', '.join(self.shape_names)}")

    def rgba(self, colour: str) -> tuple[float, float, float, float]:
        for c in self.colors:
            if c.name == colour:
                return c.rgba
        raise ValueError(f"unknown colour {colour!r}; expected one of {', '.join(self.color_names)}")

    @property
    def centre(self) -> tuple[float, float]:
        """The mean of the slots' positions."""
        return (sum(s.x for s in self.slots) / len(self.slots), sum(s.y for s in self.slots) / len(self.slots))

    def check(self) -> "Layout":
        """``ValueError`` naming the key (``world.slots``, ``world.shapes``, ``world.colors``) of the first problem."""
        for key, items in (("slots", self.slots), ("shapes", self.shapes), ("colors", self.colors)):
            if not isinstance(items, tuple) or not items:
                raise ValueError(f"world.{key} must be a list of one or more entries, got {items!r}")
            names = []
            for i, item in enumerate(items):
                name = getattr(item, "name", None)
                if not isinstance(name, str) or not _WORD.match(name):
                    raise ValueError(f"world.{key}[{i}].name must be one lower-case word (letters, digits, _), "
                                     f"got {name!r}")
                if name in names:
                    raise ValueError(f"world.{key}: the name {name!r} appears twice")
                names.append(name)
        words = {}
        for key, names in (("slots", self.slot_names), ("shapes", self.shape_names), ("colors", self.color_names)):
            for name in names:
                if name in words:
                    raise ValueError(f"world.{key}: {name!r} is already a name in world.{words[name]}")
                words[name] = key
        n = len(self.slots)
        if n < 2:
            raise ValueError(f"world.slots needs at least two slots, got {n}")
        if len(self.shapes) != n or len(self.colors) != n:
            raise ValueError(f"world.shapes and world.colors need as many entries as world.slots ({n}): a scene "
                             f"shows every shape and every colour once (got {len(self.shapes)} shapes, "
                             f"{len(self.colors)} colours)")
        for s in self.slots:
            if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in (s.x, s.y)):
                raise ValueError(f"world.slots: slot {s.name!r} needs finite x and y, got {s.x!r}, {s.y!r}")
        for s in self.shapes:
            if s.type not in PRIMITIVES:
                raise ValueError(f"world.shapes: shape {s.name!r} has type {s.type!r}; expected a MuJoCo "
                                 f"primitive, one of {', '.join(PRIMITIVES)}")
            need = PRIMITIVES[s.type]
            if not isinstance(s.size, tuple) or len(s.size) != need:
                raise ValueError(f"world.shapes: shape {s.name!r} ({s.type}) needs {need} size value"
                                 f"{'s' if need > 1 else ''}, got {list(s.size) if isinstance(s.size, tuple) else s.size!r}")
            if not all(MIN_SIZE <= v <= MAX_SIZE for v in s.size):
                raise ValueError(f"world.shapes: shape {s.name!r}'s sizes must be in {MIN_SIZE}..{MAX_SIZE} m, "
                                 f"got {list(s.size)}")
        for c in self.colors:
            if not isinstance(c.rgb, tuple) or len(c.rgb) != 3 or not all(0.0 <= v <= 1.0 for v in c.rgb):
                raise ValueError(f"world.colors: colour {c.name!r} needs rgb, three values in 0..1, got "
                                 f"{list(c.rgb) if isinstance(c.rgb, tuple) else c.rgb!r}")
        room = 2.0 * max(s.footprint for s in self.shapes) + MIN_GAP
        for i, a in enumerate(self.slots):
            for b in self.slots[i + 1:]:
                gap = math.hypot(a.x - b.x, a.y - b.y)
                if gap < room:
                    raise ValueError(f"world.slots: slots {a.name!r} and {b.name!r} are {100 * gap:.1f} cm apart; "
                                     f"the largest object needs {100 * room:.1f} cm between slot centres")
        return self


#: the paper's table (``assets/scene.xml``)
DEFAULT_SLOTS: tuple[Slot, ...] = (Slot("left", 0.25, 0.03), Slot("middle", 0.25, -0.09), Slot("right", 0.25, -0.21))
DEFAULT_SHAPES: tuple[Shape, ...] = (Shape("block", "box", (0.025, 0.025, 0.025)),
                                     Shape("cylinder", "cylinder", (0.025, 0.028)),
                                     Shape("ball", "sphere", (0.028,)))
DEFAULT_COLORS: tuple[Colour, ...] = (Colour("red", (0.85, 0.1, 0.1)), Colour("green", (0.1, 0.7, 0.15)),
                                      Colour("blue", (0.1, 0.2, 0.85)))
DEFAULT_LAYOUT = Layout(DEFAULT_SLOTS, DEFAULT_SHAPES, DEFAULT_COLORS)
