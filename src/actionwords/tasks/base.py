"""What every task (one per action word) shares: the measured world, the goal, the memory, the registry.

A task owns its goal geometry, its distance, its own reward terms, its success
test (met *now*, which the first-success protocol ends an episode on) and its
window-end judgement with a failure reason (the command-stream protocol).
Adding an action is one module that subclasses :class:`Task` and calls
:func:`register`, named in a run's config (``world.task_modules``), plus its
word in ``world.actions`` (docs/world.md, "Adding an action").

These run at every environment step on arrays of a few values, where a NumPy
call's fixed cost outweighs its arithmetic: tests of "any" use
``np.count_nonzero`` (a fraction of ``ndarray.any``'s cost, the same answer),
a vector's inner product with itself is ``ndarray.dot`` (the same BLAS ``ddot``
that ``@`` reaches through matmul's dispatch, at half the cost), and what
several of a step's terms need is computed once per snapshot (``Goal.memo``:
values of the objects' positions, which a ``Snapshot``, a measurement, keeps as
they were measured).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable, ClassVar

import numpy as np

from actionwords.lexicon import SHAPES

if TYPE_CHECKING:  # pragma: no cover
    from actionwords.rewards import RewardConfig


@dataclass
class Snapshot:
    """What the world measures after a step (objects indexed in the world's shape order, ``TableWorld.shapes``)."""

    hand: np.ndarray  # (3,) fingertip position
    touch: float  # touch sensor, 0/1
    arm_contacts: np.ndarray  # (n,) bool: objects the arm touches now
    hand_contacts: np.ndarray  # (n,) bool: objects the hand touches now
    displacement: np.ndarray  # (n,) planar distance each object moved since the command
    positions: np.ndarray  # (n, 3) centre of each object now
    fallen: np.ndarray  # (n,) bool
    arm_contacts_step: np.ndarray | None = None  # (n,) bool: objects the arm touched at any physics step of the
    # last control step


def _floats(x):
    """The values of ``x`` (an array, or a sequence of numbers) as a sequence of Python numbers."""
    return x.tolist() if isinstance(x, np.ndarray) else x


#: the kinds of stage a staged goal passes through (``EnvConfig.stages``), in order; one observation unit each
STAGE_KINDS = ("rise", "over", "behind", "low", "goal")


class Stages:
    """The sub-goals of one command (``EnvConfig.stages``): a few points the fingertip passes on its way to the
    verb's own goal, the stage it is in, and the distance left along that path.

    A stage ends when the fingertip comes within ``radius`` of its point or after ``patience`` control steps in
    it (with ``still`` > 0 also, after ``still_after`` steps in it, once the fingertip has moved less than
    ``still`` in each of ``still_steps`` steps in a row: the arm stopped short), and stages never go back; after
    the last one the verb's own goal and distance hold.  The path distance of stage ``k`` is the fingertip's
    distance to its point plus the lengths of the legs after it, to the goal's point, so it shrinks along the
    path; a stage that ends by waiting drops it by what the fingertip did not travel (the env measures that
    step's approach from the new stage, ``ICubTableEnv.step``).
    """

    def __init__(self, kinds: list[int], points: list[np.ndarray], goal_point: np.ndarray, radius: float,
                 patience: int, still: float = 0.0, still_steps: int = 3, still_after: int = 5,
                 rise_height: bool = False):
        self.kinds, self.points, self.radius, self.patience = kinds, points, float(radius), int(patience)
        # a "rise" stage that asks only for its height: it ends once the fingertip is within the radius of it, and
        # its distance is the height still to climb plus the way from the point at that height above the
        # fingertip to the next stage's point
        self.rise_height = bool(rise_height) and bool(kinds) and kinds[0] == STAGE_KINDS.index("rise")
        self.still, self.still_steps, self.still_after = float(still), int(still_steps), int(still_after)
        self.still_run = 0  # steps in a row the fingertip moved less than ``still``
        self.last_hand: list[float] | None = None
        self._goal = np.asarray(goal_point, float)
        # the points as tuples of Python floats, which math.dist reads many times faster than arrays (the same values)
        self._at = [tuple(np.asarray(p, float).tolist()) for p in points]
        self._goal_at = tuple(self._goal.tolist())
        legs = [*points, self._goal]
        self.rest = [sum(math.dist(legs[j], legs[j + 1]) for j in range(k, len(points))) for k in range(len(points))]
        self.k = 0  # the current stage's index in ``points``; len(points): the verb's own goal
        self.steps_in = 0  # control steps in the current stage

    @property
    def kind(self) -> int:
        """The current stage's index in ``STAGE_KINDS``."""
        return self.kinds[self.k] if self.k < len(self.points) else len(STAGE_KINDS) - 1

    @property
    def name(self) -> str:
        """The current stage's name (``STAGE_KINDS``), e.g. "over"."""
        return STAGE_KINDS[self.kind]

    def advance(self, hand: np.ndarray, step: bool = True) -> None:
        """End the stages the fingertip at ``hand`` has reached (or waited out); ``step``: a control step passed."""
        hand = _floats(hand)
        if step:
            self.steps_in += 1
            if self.still > 0.0 and self.last_hand is not None:
                self.still_run = self.still_run + 1 if math.dist(hand, self.last_hand) < self.still else 0
        if self.still > 0.0:
            self.last_hand = list(hand)
        stopped = self.still > 0.0 and self.still_run >= self.still_steps and self.steps_in >= self.still_after
        while self.k < len(self.points) and (self._near(hand) or self.steps_in >= self.patience or stopped):
            self.k += 1
            self.steps_in = 0
            self.still_run = 0
            stopped = False

    def _near(self, hand: list[float]) -> bool:
        point = self._at[self.k]
        if self.k == 0 and self.rise_height:
            return hand[2] > point[2] - self.radius
        return math.dist(hand, point) < self.radius

    def distance(self, hand: np.ndarray) -> float | None:
        """The path distance left, or None once the verb's own goal holds."""
        if self.k >= len(self.points):
            return None
        hand = _floats(hand)
        if self.k == 0 and self.rise_height:
            height = self._at[0][2]
            above = (hand[0], hand[1], max(hand[2], height))
            nxt = self._at[1] if len(self.points) > 1 else self._goal_at
            return max(0.0, height - hand[2]) + math.dist(above, nxt) + (self.rest[1] if len(self.points) > 1 else 0.0)
        return math.dist(hand, self._at[self.k]) + self.rest[self.k]


@dataclass
class Goal:
    """The geometry of a command, fixed when it is given."""

    action: str
    target: int  # object index (the world's shape order) of the target
    point: np.ndarray  # (3,) the goal position of the fingertip (when the command is given)
    follows: bool = False  # the goal moves with the target (push)
    start: np.ndarray | None = None  # (3,) the target's centre when the command was given
    cone: float = 0.0  # the goal rises by cone x the hand's horizontal distance to it beyond cone_radius
    cone_radius: float = 0.0
    shoulder: np.ndarray | None = None  # (2,) the shoulder's position on the table plane (push's direction)
    follow_max: float = 0.0  # a following goal follows the target this far at most (m); 0: without limit
    stages: Stages | None = None  # the sub-goals on the way to it (``EnvConfig.stages``); None: the goal alone
    # the goal rises to this height (m, world z) once ``lift_when(snap, goal)`` first holds, and stays there for
    # the rest of the command (``reward.push_lift``: a push done, the hand lifts off); 0: never
    lift_to: float = 0.0
    lift_when: Callable[[Snapshot, "Goal"], bool] | None = field(default=None, repr=False, compare=False)
    lifted: bool = field(default=False, init=False)
    # the snapshot the memo holds values of, and the memo (``memo``)
    _memo_snap: Snapshot | None = field(default=None, init=False, repr=False, compare=False)
    _memo: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def memo(self, snap: Snapshot) -> dict:
        """A dict for values derived from ``snap`` and this goal, emptied when another snapshot comes.

        A step's reward terms, success test and judgement ask for some of the same values (a following goal's
        position, a slide's gain); each is computed at the first request and read back at the others.
        """
        if snap is not self._memo_snap:
            self._memo_snap = snap
            self._memo = {}
        return self._memo

    def position(self, snap: Snapshot) -> np.ndarray:
        """Where the fingertip should be now."""
        if self.lift_to > 0.0:
            return self._lifted_position(snap)
        return self._unlifted_position(snap)

    def _unlifted_position(self, snap: Snapshot) -> np.ndarray:
        """``position`` before any lift: the point, moved with the target if the goal follows it."""
        if self.follows:
            memo = self.memo(snap)
            p = memo.get("position")
            if p is None:
                moved = snap.positions[self.target] - self.start
                if self.follow_max > 0.0:
                    n = math.sqrt(moved.dot(moved))
                    if n > self.follow_max:
                        moved = moved * (self.follow_max / n)
                p = memo["position"] = self.point + moved
            return p
        return self.point

    def _lifted_position(self, snap: Snapshot) -> np.ndarray:
        """``position`` of a goal that lifts (``lift_to``): the goal as it would be, raised to ``lift_to`` from
        the first snapshot at which ``lift_when`` holds."""
        memo = self.memo(snap)
        p = memo.get("lifted_position")
        if p is None:
            p = self._unlifted_position(snap)
            if not self.lifted and self.lift_when is not None and self.lift_when(snap, self):
                self.lifted = True
            if self.lifted:
                p = np.array([p[0], p[1], self.lift_to])
            memo["lifted_position"] = p
        return p

    def sent_to(self, snap: Snapshot) -> np.ndarray:
        """Where the fingertip is sent now: the point of the stage it is in, or once the stages are done (or
        without them) the verb's goal point (``position``)."""
        stages = self.stages
        if stages is not None and stages.k < len(stages.points):
            return stages.points[stages.k]
        return self.position(snap)

    def offset_from_sent(self, snap: Snapshot, shaped: bool = False) -> np.ndarray:
        """The fingertip minus where it is sent now (``sent_to``); ``shaped``: in the goal stage as the verb's
        distance sees it (through point's and touch's funnel, ``Task.offset``)."""
        diff = snap.hand - self.sent_to(snap)
        if shaped and (self.stages is None or self.stages.k >= len(self.stages.points)):
            diff = get_task(self.action).offset(diff, self)
        return diff

    @classmethod
    def make(cls, action: str, target: int, target_top: np.ndarray, target_centre: np.ndarray,
             config: "RewardConfig", shoulder: np.ndarray | None = None) -> "Goal":
        task = get_task(action)
        goal = task.goal(int(target), np.asarray(target_top, float), np.asarray(target_centre, float), config)
        goal.shoulder = None if shoulder is None else np.asarray(shoulder, dtype=float)[:2]
        task.aim(goal, config)
        return goal


@dataclass
class EpisodeMemory:
    """What must be remembered across the steps of one command."""

    n_objects: int = len(SHAPES)
    ever_touched: np.ndarray = field(default=None)  # which objects any arm geom ever touched
    max_displacement: np.ndarray = field(default=None)  # the largest displacement of each object so far
    fallen_at_start: np.ndarray = field(default=None)  # objects already off the table when the command was given
    last_distance: float | None = None  # hand-to-goal distance before this step
    last_displacement: np.ndarray | None = None  # each object's displacement before this step

    def __post_init__(self) -> None:
        if self.ever_touched is None:
            self.ever_touched = np.zeros(self.n_objects, dtype=bool)
        if self.max_displacement is None:
            self.max_displacement = np.zeros(self.n_objects)
        if self.fallen_at_start is None:
            self.fallen_at_start = np.zeros(self.n_objects, dtype=bool)

    def update(self, snap: Snapshot) -> None:
        self.ever_touched |= contacts_in_step(snap)  # one OR on most steps, where nothing is touched
        np.maximum(self.max_displacement, snap.displacement, out=self.max_displacement)
        self.last_displacement = snap.displacement.copy()


@dataclass
class Verdict:
    """A command judged at the end of its window: met or not, and why not in words."""

    success: bool
    why: str | Callable[[], str]  # the reason ("" on success), or a function that words it: the reward's hold
    # term judges every step and reads only ``success``, so the words of a common failure wait until asked for

    @property
    def reason(self) -> str:
        """Why the command was not met, in words ("" on success)."""
        return self.why if isinstance(self.why, str) else self.why()


@functools.lru_cache(maxsize=None)
def others_mask(n: int, target: int) -> np.ndarray:
    """The mask of the objects that are not the target (one array per ``n`` and ``target``, read-only)."""
    mask = np.arange(n) != target
    mask.flags.writeable = False
    return mask


def planar_distance(a: np.ndarray, b: np.ndarray) -> float:
    d = np.asarray(a, float)[:2] - np.asarray(b, float)[:2]
    return math.sqrt(d.dot(d))


def contacts_in_step(snap: Snapshot) -> np.ndarray:
    """Contacts at the end of the step or at any physics step of it."""
    arm, step = snap.arm_contacts, snap.arm_contacts_step
    if step is None or step is arm:  # most steps: both the world's one "no object touched" array
        return arm
    return arm | step


def wrong_object(snap: Snapshot, goal: Goal, limit: float) -> bool:
    """Another object than the target is touched in this step, or has moved more than ``limit``."""
    t = goal.target  # counted over all objects, less the target's own: no masked copies
    touched = contacts_in_step(snap)
    if np.count_nonzero(touched) > touched[t]:
        return True
    moved = snap.displacement > limit
    return bool(np.count_nonzero(moved) > moved[t])


def cm(metres: float, limit: float | None = None) -> str:
    """Centimetres with one decimal; two where one would read the same as ``limit``."""
    text = f"{100.0 * metres:.1f}"
    if limit is not None and text == f"{100.0 * limit:.1f}" and metres != limit:
        text = f"{100.0 * metres:.2f}"
    return text


class Task:
    """One action word: its goal, distance, reward terms, success test and judgement."""

    name: ClassVar[str]
    manhattan: ClassVar[bool] = False  # the paper: Manhattan distance for point, Euclidean otherwise
    moves_target: ClassVar[bool] = True  # False: even the target may not move (point), so the disturbance term
    # counts every object

    def goal(self, target: int, top: np.ndarray, centre: np.ndarray, config: "RewardConfig") -> Goal:
        raise NotImplementedError

    def aim(self, goal: Goal, config: "RewardConfig") -> None:
        """Adjust the goal once the shoulder is known (push's direction); most tasks need not."""

    def stages(self, goal: Goal, hand: np.ndarray, top: float, centre: np.ndarray,
               config: "RewardConfig") -> tuple[list[int], list[np.ndarray]]:
        """The stages before the goal (``Stages``): their kinds (indices in ``STAGE_KINDS``) and points.

        Every verb: rise to ``stage_height`` above the target's top (only from below it; straight up, or also
        back towards the shoulder by ``stage_rise_back``, ``rise``), then go
        over it at that height (``over``); then the verb's own approach (``approach``; most verbs: none).
        ``top`` is the target's top (z), ``centre`` its centre.
        """
        safe = top + config.stage_height
        kinds, points = [], []
        if hand[2] < safe - config.stage_radius:
            kinds.append(STAGE_KINDS.index("rise"))
            points.append(self.rise(goal, hand, safe, config))
        if self.needs_over(goal, hand, centre, config):
            kinds.append(STAGE_KINDS.index("over"))
            points.append(self.over(goal, centre, safe))
        for kind, point in self.approach(goal, top, centre, config):
            kinds.append(STAGE_KINDS.index(kind))
            points.append(point)
        return kinds, points

    def rise(self, goal: Goal, hand: np.ndarray, safe: float, config: "RewardConfig") -> np.ndarray:
        """The "rise" stage's point: at the height ``safe`` above the fingertip, or ``stage_rise_back`` back from
        it towards the shoulder (at most to the shoulder's own spot on the table plane)."""
        x, y = float(hand[0]), float(hand[1])
        back = config.stage_rise_back
        if back > 0.0 and goal.shoulder is not None:
            dx, dy = float(goal.shoulder[0]) - x, float(goal.shoulder[1]) - y
            n = math.hypot(dx, dy)
            if n > 0.0:
                f = min(back, n) / n
                x, y = x + f * dx, y + f * dy
        return np.array([x, y, safe])

    def needs_over(self, goal: Goal, hand: np.ndarray, centre: np.ndarray, config: "RewardConfig") -> bool:
        """Whether the stages pass over the target (most verbs: always)."""
        return True

    def over(self, goal: Goal, centre: np.ndarray, safe: float) -> np.ndarray:
        """The "over" stage's point: over the goal, at the height ``safe`` (or the goal's, if higher)."""
        return np.array([goal.point[0], goal.point[1], max(safe, goal.point[2])])

    def approach(self, goal: Goal, top: float, centre: np.ndarray,
                 config: "RewardConfig") -> list[tuple[str, np.ndarray]]:
        """The stages between "over" and the goal, as (kind, point); most verbs have none."""
        return []

    def offset(self, diff: np.ndarray, goal: Goal) -> np.ndarray:
        """The hand-minus-goal vector as the distance sees it (a funnel reshapes it); ``diff`` may be changed."""
        if goal.cone > 0.0:  # the goal rises with the horizontal distance beyond the funnel's flat centre
            dx, dy, dz = diff.tolist()  # Python floats: their ** is the same libm pow as NumPy scalars'
            diff[2] = dz - goal.cone * max(0.0, math.sqrt(dx ** 2 + dy ** 2) - goal.cone_radius)
        return diff

    def distance(self, snap: Snapshot, goal: Goal) -> float:
        diff = self.offset(snap.hand - goal.position(snap), goal)
        if self.manhattan:  # the three terms added in order, as NumPy's sum of three adds them
            dx, dy, dz = diff.tolist()
            return abs(dx) + abs(dy) + abs(dz)
        return math.sqrt(diff.dot(diff))

    def terms(self, terms: dict[str, float], snap: Snapshot, goal: Goal, config: "RewardConfig",
              last_displacement: np.ndarray | None) -> None:
        """Add this action's own reward terms to ``terms``."""
        raise NotImplementedError

    def success(self, snap: Snapshot, memory: EpisodeMemory, goal: Goal, config: "RewardConfig") -> bool:
        """Whether the command is accomplished in this state (the first-success protocol)."""
        raise NotImplementedError

    def judge(self, snap: Snapshot, memory: EpisodeMemory, goal: Goal, config: "RewardConfig",
              names: tuple[str, ...]) -> Verdict:
        """The command judged at the end of its window; ``names`` are the objects' names (reasons)."""
        raise NotImplementedError

    @staticmethod
    def moved_others(snap: Snapshot, memory: EpisodeMemory, goal: Goal, limit: float,
                     names: tuple[str, ...]) -> str:
        """A reason if an object other than the target moved more than ``limit`` in the window, else ""."""
        moved = np.maximum(memory.max_displacement, snap.displacement)
        for i in np.flatnonzero(others_mask(len(moved), goal.target)):
            if moved[i] > limit:
                return f"the {names[i]} moved {cm(moved[i], limit)} cm (at most {cm(limit)} allowed)"
        return ""


_REGISTRY: dict[str, Task] = {}


def register(task: Task) -> Task:
    """Make ``task`` the one behind its action word (``task.name``, one lower-case word)."""
    name = getattr(task, "name", None)
    if not isinstance(name, str) or not name.isidentifier() or name != name.lower():
        raise ValueError(f"a task's name must be one lower-case word, got {name!r}")
    _REGISTRY[name] = task
    return task


def get_task(name: str) -> Task:
    try:
        return _REGISTRY[name]
    except KeyError:
        raise ValueError(f"unknown action {name!r}; expected one of {', '.join(_REGISTRY)}") from None


def registered() -> tuple[str, ...]:
    return tuple(_REGISTRY)
