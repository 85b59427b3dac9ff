"""One typed configuration for a whole run: the world, vision, the three modules, the experiment.

``Config`` nests the configuration dataclasses of the modules (each owned by its
module and checked by its ``validate()``) under the section names used in
config files and error messages::

    seed = 0
    [world]        WorldConfig                 (below: the verbs of the run and the modules that register their tasks)
    [env]          world.env.EnvConfig         (episode length, action scaling, initial postures)
    [env.reward]   rewards.RewardConfig        (reward constants and success criteria)
    [vision]       vision.VisionConfig         (edge filter)
    [localizer]    localizer.LocalizerConfig   (TL: 1215-50-3, 600 epochs)
    [cacla]        cacla.CaclaConfig           (AL: actor 19-40-4, critic 19-20-1, budget)
    [namer]        namer.NamerConfig           (echo-state namer: 50 linear units)
    [protocol]     stream.ProtocolConfig       (how commands are given and judged: a stream or first success)
    [experiment]   ExperimentConfig            (below: evaluation budgets, which experiments run)

A config file (TOML or JSON) may set any part; what it leaves out keeps the
default.  Unknown keys, values of the wrong type and out-of-range values are
refused with a ``ValueError`` that names the dotted key (``cacla.gamma``).

``world.actions`` decides the run's verbs (``Config.vocabulary``); every size
that counts actions follows from it: the actor's and the critic's inputs, the
training plan and ``cacla.action_shares``, the namer's verb units, the tables
of the metrics and the report.  ``world.slots``, ``world.shapes`` and
``world.colors`` are the table (``world.layout``), ``world.max_scenes`` how
many of its scenes a run uses (``Config.scenes``); every size that counts
slots or object words follows from them.  A table whose slots the arm cannot
reach is refused here (``world.reach``), before anything is trained.
"""

from __future__ import annotations

import dataclasses
import importlib
import json
import math
import os
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from actionwords.cacla import CaclaConfig
from actionwords.lexicon import ACTIONS, DEFAULT_VOCABULARY, SLOTS, Scene, Vocabulary, scene_set
from actionwords.localizer import LocalizerConfig
from actionwords.namer import NamerConfig
from actionwords.stream import ProtocolConfig
from actionwords.vision import VisionConfig
from actionwords.world.env_config import EnvConfig
from actionwords.world.layout import DEFAULT_COLORS, DEFAULT_SHAPES, DEFAULT_SLOTS, Colour, Layout, Shape, Slot

TARGET_SOURCES = ("localizer", "truth")


@dataclass
class WorldConfig:
    """The words and the table of a run: which verbs it learns and names, where their tasks come from, the
    slots, shapes and colours of the table, and how many of its scenes the run uses."""

    actions: tuple[str, ...] = ACTIONS
    """the run's verbs, in the order of the actor's ACTION input and the namer's verb units; each needs a task
    registered under its name (``tasks.register``): point, touch and push are built in."""
    task_modules: tuple[str, ...] = ()
    """Python modules imported before the verbs are checked, each registering one or more tasks (e.g.
    ``"my_pkg.wave"``; importable from the Python path)."""
    slots: tuple[Slot, ...] = DEFAULT_SLOTS
    """the table's slots, left to right as the scene text lists them: a name and an (x, y) position on the table
    (m; x forward from the robot, y to its left), e.g. ``{name = "left", x = 0.25, y = 0.03}``."""
    shapes: tuple[Shape, ...] = DEFAULT_SHAPES
    """the objects: a word, a MuJoCo primitive (box, cylinder, sphere, capsule, ellipsoid) and its size (m), e.g.
    ``{name = "block", type = "box", size = [0.025, 0.025, 0.025]}``; as many as slots."""
    colors: tuple[Colour, ...] = DEFAULT_COLORS
    """the colour words and their RGB, e.g. ``{name = "red", rgb = [0.85, 0.1, 0.1]}``; as many as slots."""
    max_scenes: int = 0
    """the scenes of a run: every order of the shapes x every order of the colours (n! x n! for n slots), or, when
    there are more than this (> 0), a sample of this many drawn by the root seed (stream "world.scenes")."""

    def layout(self) -> Layout:
        return Layout(tuple(self.slots), tuple(self.shapes), tuple(self.colors))

    def validate(self) -> None:
        from actionwords import tasks

        for name in self.task_modules:
            if not isinstance(name, str) or not name:
                raise ValueError(f"world.task_modules must name Python modules, got {name!r}")
            try:
                importlib.import_module(name)
            except Exception as exc:  # noqa: BLE001 - any failure to import is this key's error
                first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
                raise ValueError(f"world.task_modules: cannot import {name!r} ({type(exc).__name__}: {first})") \
                    from None
        from actionwords.world.build import check_on_table
        from actionwords.world.reach import check_reach

        layout = self.layout().check()
        if isinstance(self.max_scenes, bool) or not isinstance(self.max_scenes, int) or self.max_scenes < 0:
            raise ValueError(f"world.max_scenes must be an integer >= 0 (0: every scene), got {self.max_scenes!r}")
        try:
            vocab = Vocabulary(self.actions, layout)
        except ValueError as exc:
            raise ValueError(f"world.actions: {exc}") from None
        known = tasks.registered()
        for verb in vocab.actions:
            if verb not in known:
                raise ValueError(f"world.actions: no task is registered for the verb {verb!r} (registered: "
                                 f"{', '.join(known)}); name the module that registers it in world.task_modules")
        check_reach(layout)  # first: a slot beyond the table is beyond the arm too, and that is the message
        check_on_table(layout)

    def vocabulary(self) -> Vocabulary:
        return Vocabulary(self.actions, self.layout())

    def n_scenes(self) -> int:
        """How many scenes a run uses."""
        n = self.vocabulary().n_scenes
        return n if self.max_scenes <= 0 else min(n, self.max_scenes)


@dataclass
class ExperimentConfig:
    """What a run measures, and on how many episodes."""

    target_source: str = "localizer"
    """TGT-POSITION the actor sees while training (and in the headline evaluation):
    "localizer" = the one-hot of the trained localizer's answer for (scene image,
    command word), the paper's full pipeline; "truth" = the true slot."""
    train_goal: str = "attended"
    """what a training episode's reward is about when the actor sees the localizer's answer: "attended" = the
    object at the position the localizer points at (a localizer error makes the robot act on that object),
    "word" = the object the command word names (the actor is then taught to go elsewhere than its input says)."""
    n_train: int = 144
    """localizer data: inputs in the training part of the seeded split (of 216, 36 scenes x 6 words, on the paper's
    table; paper: 2/3); fewer than the data set's inputs."""
    eval_episodes_per_combo: int = 20
    """greedy evaluation episodes per (action, slot) pair, from unseen initial postures."""
    namer_train_episodes: int = 360
    """greedy episodes of the trained actor whose AL-HID/TL-HID sequences train the namer."""
    namer_test_episodes: int = 180
    """new episodes (other postures and scenes) on which the namer is tested."""
    heldout: bool = True
    """train a second actor without ``heldout_pairs`` and test it on them."""
    heldout_pairs: tuple[str, ...] = ("point left", "touch middle", "push right")
    """(action slot) pairs left out of the held-out actor's training: one per action, each at another slot
    (used when ``heldout_rotation`` is off)."""
    heldout_rotation: bool = True
    """hold out rotation ``seed mod n`` (n slots) of the pairs instead: seed s leaves out, for the a-th verb,
    its pair at slot (s + a) mod n (point left, touch middle, push right for seed 0 of the paper's verbs), so a
    sweep over seeds holds out every pair."""
    switch: bool = True
    """changed-command experiment: the command changes half way through an episode."""
    trajectories_per_action: int = 4
    """hand trajectories per action kept for the plots."""
    quick: bool = False
    """a tiny budget for smoke tests (``QUICK_OVERRIDES``)."""

    def validate(self) -> None:
        if self.target_source not in TARGET_SOURCES:
            raise ValueError(f"experiment.target_source must be one of {', '.join(TARGET_SOURCES)}, "
                             f"got {self.target_source!r}")
        if self.train_goal not in ("attended", "word"):
            raise ValueError(f"experiment.train_goal must be 'attended' or 'word', got {self.train_goal!r}")
        if self.n_train < 1:
            raise ValueError(f"experiment.n_train must be >= 1, got {self.n_train!r}")
        for key in ("eval_episodes_per_combo", "namer_train_episodes", "namer_test_episodes"):
            if getattr(self, key) < 1:
                raise ValueError(f"experiment.{key} must be >= 1, got {getattr(self, key)!r}")
        if self.trajectories_per_action < 0:
            raise ValueError(f"experiment.trajectories_per_action must be >= 0, got {self.trajectories_per_action!r}")

    def check_heldout_pairs(self, vocab: Vocabulary, known: tuple[str, ...]) -> None:
        """``heldout_pairs`` name known verbs (``known``: the registered tasks) at slots; the run's own verbs
        (``vocab``) where they are used (``heldout_rotation`` off)."""
        actions = vocab.actions if not self.heldout_rotation else tuple(dict.fromkeys(vocab.actions + known))
        slots = vocab.slots if not self.heldout_rotation else tuple(dict.fromkeys(vocab.slots + SLOTS))
        pairs = self._pair_indices(actions, slots)
        if len(set(pairs)) != len(pairs):
            raise ValueError("experiment.heldout_pairs must not repeat a pair")
        if len(pairs) >= vocab.n_actions * vocab.n_slots:
            raise ValueError("experiment.heldout_pairs must leave at least one pair to train on")
        if self.heldout and not pairs:
            raise ValueError("experiment.heldout_pairs must name at least one pair when experiment.heldout is true")

    def heldout_pair_indices(self, vocab: Vocabulary = DEFAULT_VOCABULARY) -> list[tuple[int, int]]:
        """``heldout_pairs`` as (action index, slot index) of ``vocab``."""
        return self._pair_indices(vocab.actions, vocab.slots)

    def _pair_indices(self, actions: tuple[str, ...], slots: tuple[str, ...]) -> list[tuple[int, int]]:
        out = []
        for text in self.heldout_pairs:
            words = str(text).lower().split()
            if len(words) != 2 or words[0] not in actions or words[1] not in slots:
                raise ValueError(f"experiment.heldout_pairs: {text!r} must be 'ACTION SLOT', e.g. "
                                 f"'{actions[-1]} {slots[-1]}' (actions {'/'.join(actions)}, slots {'/'.join(slots)})")
            out.append((actions.index(words[0]), slots.index(words[1])))
        return out


@dataclass
class Config:
    seed: int = 0
    world: WorldConfig = field(default_factory=WorldConfig)
    env: EnvConfig = field(default_factory=EnvConfig)
    vision: VisionConfig = field(default_factory=VisionConfig)
    localizer: LocalizerConfig = field(default_factory=LocalizerConfig)
    cacla: CaclaConfig = field(default_factory=CaclaConfig)
    namer: NamerConfig = field(default_factory=NamerConfig)
    protocol: ProtocolConfig = field(default_factory=ProtocolConfig)
    experiment: ExperimentConfig = field(default_factory=ExperimentConfig)

    def __post_init__(self) -> None:
        # no action_shares: one equal weight per verb, written out so the run's config says what it trained with
        if not tuple(self.cacla.action_shares) and isinstance(self.world.actions, (list, tuple)):
            self.cacla = dataclasses.replace(self.cacla, action_shares=(1.0,) * len(self.world.actions))

    @property
    def vocabulary(self) -> Vocabulary:
        """The run's words (``world.actions`` and the table's object words and slots)."""
        return self.world.vocabulary()

    def scenes(self) -> list[Scene]:
        """The run's scenes (``world.max_scenes``; a sample is drawn by the root seed)."""
        return scene_set(self.vocabulary, self.world.max_scenes, self.seed)

    def validate(self) -> "Config":
        """Check every section; ``ValueError`` naming the dotted key of the first bad value."""
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or not 0 <= self.seed < 2**32:
            raise ValueError(f"config key seed must be an integer in [0, 2**32), got {self.seed!r}")
        # world first: it imports the modules that register the tasks the other sections name
        # env.reward before env: env.validate() checks it too, but would name it "reward.<key>"
        for name, section in (("world", self.world), ("env.reward", self.env.reward), ("env", self.env),
                              ("vision", self.vision), ("localizer", self.localizer), ("cacla", self.cacla),
                              ("namer", self.namer), ("protocol", self.protocol), ("experiment", self.experiment)):
            try:
                section.validate()
            except ValueError as exc:
                raise ValueError(_name_key(name, section, str(exc))) from None
        vocab = self.vocabulary
        n_inputs = self.world.n_scenes() * vocab.n_object_words  # the localizer's data set
        if not 1 <= self.experiment.n_train < n_inputs:
            raise ValueError(f"experiment.n_train must be in 1..{n_inputs - 1} (the localizer's data set has "
                             f"{n_inputs} inputs: {self.world.n_scenes()} scenes x {vocab.n_object_words} object "
                             f"words), got {self.experiment.n_train!r}")
        if tuple(self.env.governed_actions) != EnvConfig().governed_actions:  # (the default names point and touch,
            # which a world may lack; a list the user wrote must name this world's verbs)
            unknown = [v for v in self.env.governed_actions if v not in vocab.actions]
            if unknown:
                raise ValueError(f"env.governed_actions: {', '.join(map(repr, unknown))} "
                                 f"{'is not a verb' if len(unknown) == 1 else 'are not verbs'} of world.actions "
                                 f"({', '.join(vocab.actions)})")
        if len(self.cacla.action_shares) != vocab.n_actions:
            raise ValueError(f"cacla.action_shares must have one weight per verb of world.actions "
                             f"({vocab.n_actions}: {', '.join(vocab.actions)}), got {list(self.cacla.action_shares)!r}")
        from actionwords.tasks import registered

        try:
            self.experiment.check_heldout_pairs(vocab, registered())
        except ValueError as exc:
            raise ValueError(_name_key("experiment", self.experiment, str(exc))) from None
        if self.protocol.name == "stream":
            if self.env.terminate_on_success:
                raise ValueError("protocol.name = 'stream' judges each command at the end of its window: "
                                 "set env.terminate_on_success = false")
            if self.env.episode_steps > 100:
                raise ValueError(f"env.episode_steps = {self.env.episode_steps}: the command stream's window is at most "
                                 "100 control steps (4 s)")
            if self.protocol.switch_last_step >= self.env.episode_steps:
                raise ValueError("protocol.switch_last_step must be < env.episode_steps (the window)")
        elif self.cacla.hindsight:
            raise ValueError("cacla.hindsight follows other commands through the windows of the command stream: "
                             "it needs protocol.name = 'stream'")
        return self

    def to_dict(self) -> dict[str, Any]:
        return _plain(dataclasses.asdict(self))

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2, sort_keys=True) + "\n"


#: the ``--quick`` budget: dotted key -> value (a smoke test, not an experiment)
QUICK_OVERRIDES: dict[str, Any] = {
    "localizer.epochs": 30,
    "cacla.episodes_per_slot": 6,
    "experiment.eval_episodes_per_combo": 2,
    "experiment.namer_train_episodes": 36,
    "experiment.namer_test_episodes": 18,
    "experiment.trajectories_per_action": 2,
    "protocol.rest_episodes_per_combo": 1,
    "experiment.quick": True,
}


def _name_key(section: str, obj: Any, message: str) -> str:
    """Make sure a sub-config's error message names the dotted key ``section.field``."""
    names = [f.name for f in dataclasses.fields(obj)]
    if any(f"{section}.{n}" in message for n in names):
        return message
    tail = section.split(".")[-1]
    for n in sorted(names, key=len, reverse=True):  # longest first: "var_beta" before "beta"
        if f"{tail}.{n}" in message:
            return message.replace(f"{tail}.{n}", f"{section}.{n}", 1)
    for n in sorted(names, key=len, reverse=True):
        if n in message.replace(".", " ").replace(":", " ").split():
            return f"config key {section}.{n}: {message}"
    return f"config section {section}: {message}"


def _plain(value: Any) -> Any:
    """Tuples -> lists (JSON), recursively."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def _coerce(key: str, value: Any, hint: Any) -> Any:
    """``value`` checked against the field's type hint ``hint``; ``ValueError`` naming ``key``."""
    origin = typing.get_origin(hint)
    if hint is bool:
        if not isinstance(value, bool):
            raise ValueError(f"config key {key} must be true or false, got {value!r}")
        return value
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"config key {key} must be an integer, got {value!r}")
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"config key {key} must be a number, got {value!r}")
        if not math.isfinite(value):
            raise ValueError(f"config key {key} must be a finite number, got {value!r}")
        return float(value)
    if hint is str:
        if not isinstance(value, str):
            raise ValueError(f"config key {key} must be a string, got {value!r}")
        return value
    if origin is tuple:
        args = typing.get_args(hint)
        if not isinstance(value, (list, tuple)):
            raise ValueError(f"config key {key} must be a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            item_hints = [args[0]] * len(value)
        else:
            if len(value) != len(args):
                raise ValueError(f"config key {key} must be a list of {len(args)} values, got {len(value)}")
            item_hints = list(args)
        return tuple(_coerce(f"{key}[{i}]", v, h) for i, (v, h) in enumerate(zip(value, item_hints)))
    if dataclasses.is_dataclass(hint):
        return _build(hint, value, key)
    return value  # an annotation we do not check: the section's validate() will


def _build(cls: type, values: Any, prefix: str) -> Any:
    """A ``cls`` instance from a mapping, defaults for what is missing; unknown keys refused."""
    where = prefix or "the top level"
    if not isinstance(values, Mapping):
        raise ValueError(f"config key {prefix} must be a table of settings, got {values!r}")
    hints = typing.get_type_hints(cls)
    names = [f.name for f in dataclasses.fields(cls)]
    unknown = [k for k in values if k not in names]
    if unknown:
        dotted = ", ".join(f"{prefix}.{k}" if prefix else str(k) for k in unknown)
        raise ValueError(f"unknown config key {dotted} (known at {where}: {', '.join(names)})")
    kwargs = {}
    for k, v in values.items():
        dotted = f"{prefix}.{k}" if prefix else k
        kwargs[k] = _coerce(dotted, v, hints[k])
    for f in dataclasses.fields(cls):  # start from the defaults, nested sections included (each section's own,
        if f.name not in kwargs:         # not as a whole Config fills them in for its verbs)
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                which = f" (of {values['name']!r})" if isinstance(values.get("name"), str) else ""
                raise ValueError(f"config key {prefix}.{f.name} is missing{which}" if prefix else
                                 f"config key {f.name} is missing")
            kwargs[f.name] = f.default_factory() if f.default_factory is not dataclasses.MISSING else f.default
    return cls(**kwargs)


def from_dict(values: Mapping[str, Any]) -> Config:
    """A validated ``Config`` from nested mappings (what a TOML or JSON file holds)."""
    return _build(Config, values, "").validate()


def _toml_module():
    try:
        import tomllib  # Python >= 3.11
    except ImportError:  # pragma: no cover - Python 3.10
        try:
            import tomli as tomllib
        except ImportError:
            raise ValueError("TOML config files need Python >= 3.11 (or the tomli package); "
                             "use a JSON file instead") from None
    return tomllib


def read_file(path: str | os.PathLike) -> dict[str, Any]:
    """The raw settings of a TOML or JSON config file; ``ValueError`` (one line) if unreadable."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"config file {str(path)!r} does not exist")
    suffix = path.suffix.lower()
    tomllib = _toml_module() if suffix == ".toml" else None
    try:
        if suffix == ".toml":
            with open(path, "rb") as fh:
                return tomllib.load(fh)
        if suffix == ".json":
            with open(path, encoding="utf-8") as fh:
                data = json.load(fh)
            if not isinstance(data, dict):
                raise ValueError("the top level must be an object")
            return data
    except (json.JSONDecodeError, UnicodeDecodeError, ValueError) as exc:  # TOMLDecodeError is a ValueError
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ValueError(f"config file {str(path)!r} is not valid {suffix[1:].upper()}: {first}") from None
    raise ValueError(f"config file {str(path)!r} must end in .toml or .json")


def with_overrides(config: Config, overrides: Mapping[str, Any]) -> Config:
    """A copy of ``config`` with dotted keys set (``{"cacla.gamma": 0.95}``), validated; an unknown key, or a
    section that does not exist, is a ``ValueError`` naming the dotted key.  Equal ``cacla.action_shares``
    follow a change of ``world.actions`` (one weight per verb) unless the overrides set them too."""
    values = config.to_dict()
    shares = values["cacla"]["action_shares"]
    if "world.actions" in overrides and "cacla.action_shares" not in overrides and len(set(shares)) <= 1:
        values["cacla"]["action_shares"] = []
    for dotted, v in overrides.items():
        parts = dotted.split(".")
        node, where = values, "the top level"
        for i, key in enumerate(parts):
            if not isinstance(node, dict):
                raise ValueError(f"unknown config key {dotted} ({where} is a setting, not a section)")
            if key not in node:
                raise ValueError(f"unknown config key {dotted} (known at {where}: {', '.join(node)})")
            if i == len(parts) - 1:
                node[key] = v
            else:
                node, where = node[key], ".".join(parts[:i + 1])
    return from_dict(values)


def quick(config: Config) -> Config:
    """``config`` with the tiny ``--quick`` budget."""
    return with_overrides(config, QUICK_OVERRIDES)


def load_config(path: str | os.PathLike | None = None, *, seed: int | None = None,
                quick_budget: bool = False) -> Config:
    """Defaults, then the file (if any), then ``seed`` and the quick budget (if asked or set in the file)."""
    config = from_dict(read_file(path)) if path is not None else Config()
    if seed is not None:
        config = with_overrides(config, {"seed": seed})
    if quick_budget or config.experiment.quick:
        config = quick(config)
    return config
