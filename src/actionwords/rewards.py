"""Reward and success of each action, as functions of the measured world.

The paper's shape (Farkas 2011, II.B), constants ours (``RewardConfig``):

- reward grows as the hand's distance to the goal shrinks: **Manhattan**
  distance for point, **Euclidean** for touch and push;
- point: the goal is a spot above the target, seen through a funnel
  (``point_cone``: beyond 2 cm horizontally the spot rises 1 m per metre, so
  the hand comes in from above instead of low over the objects); any contact
  with an object is penalised;
- touch: the goal is the top of the target, seen through a funnel
  (``touch_cone``: beyond 2 cm horizontally the goal rises 1 m per metre, so
  the hand comes down onto the top instead of into the target's side);
  touching or moving a wrong object, or pushing the target, is penalised;
  resting on the target pays;
- push: the goal lies inside the target's near face (2 cm in front of its
  centre, at centre height) and moves with the target, so the hand that
  reaches it presses the target away from the robot along the table;
  reaching it pays only once the target has moved beyond a threshold, and
  touching the target without moving it (a step of contact in which its
  displacement from the start grows less than ``push_stuck_step``) is penalised.

Per step, with ``d`` the distance of the fingertip to the goal (metres)::

    r = -w_distance * d / d_scale + w_approach * (d_before - d) / d_scale
        + w_near * exp(-(d / near_scale)^2) + (action's bonuses) - (action's penalties)

Nothing here reads the learner; everything is a function of a ``Snapshot`` of
the world and of the goal geometry fixed when the command is given.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from actionwords.lexicon import ACTIONS, SHAPES


@dataclass
class RewardConfig:
    # goals
    point_clearance: float = 0.05  # pointing spot: this far above the target's top (m); 0.035 until the fifth session
    touch_clearance: float = 0.005  # touch goal: the fingertip's centre this far above the target's top (m);
    # the finger is 9 mm thick, so there it rests on the top; a goal any lower could only be
    # reached by shoving the target away, which the distance term would then reward
    push_reach: float = -0.02  # push goal: this far beyond the target's centre, away from the robot (m); negative:
    # on the robot's side, inside the near face, so the hand that reaches it presses the target away along x
    push_height: float = 0.0  # push goal: this far above the target's centre (m)
    push_goal_follows: bool = True  # the push goal moves with the target, so the hand pressing on it keeps pressing
    touch_goal_follows: bool = False  # the touch goal moves with the target: shoving it never brings the goal closer
    touch_cone: float = 1.0  # touch: the goal rises by this many metres per metre of horizontal distance to it,
    # a funnel that brings the hand down onto the top from above instead of into the target's side
    point_cone: float = 1.0  # point: the spot, as the distance term sees it, rises by this many metres per metre of
    # horizontal distance to it (beyond cone_radius), so the hand comes in from above instead of low over the
    # objects (success is still judged at the spot itself); 0 until the fifth session
    push_cone: float = 0.0  # push: the goal retreats towards the robot by this many metres per metre the hand is
    # above it (beyond cone_radius), a funnel that brings the hand down in front of the target instead of onto it
    cone_radius: float = 0.02  # the funnel is flat (the goal itself) within this distance (m): horizontal for touch,
    # the hand's height above the goal for push
    # shaping
    w_distance: float = 0.5
    w_approach: float = 20.0  # weight of the step's decrease of the distance (potential-style shaping)
    w_near: float = 1.0  # weight of a sharp bonus exp(-(d / near_scale)^2) close to the goal
    near_scale: float = 0.02
    distance_scale: float = 0.1  # distances are measured in units of 10 cm
    contact_penalty: float = 1.0  # point: any contact with an object, per step
    wrong_object_penalty: float = 1.0  # touch/push: touching or moving an object that is not the target
    touch_bonus: float = 3.0  # touch: the hand is in contact with the target and it has not moved
    touch_push_penalty: float = 1.0  # touch: per touch_max_displacement the target has moved (capped at 2x)
    push_bonus: float = 2.0  # push: hand near the push goal and target pushed beyond the threshold
    push_progress_weight: float = 30.0  # push: per metre the target has moved along the table (a level, paid every
    # step; push_drive 80 with this at 0 pays for motion instead: docs/cacla.md, third session, not adopted)
    push_drive: float = 0.0  # push: per 10 cm the target moved during this step, up to the threshold (shaping on
    # the target's displacement, as w_approach is on the hand's distance: the goal follows the target, so pushing
    # it does not bring the hand closer and the approach term alone does not pay for pushing)
    push_stuck_penalty: float = 0.5  # push: target touched but not (yet) moved beyond the threshold
    push_stuck_step: float = 0.001  # push: ... counted only in steps where the target's displacement from its start
    # grew less than this (m);
    # 0 would count every step of contact, taxing the very contact a push needs on its way to the threshold
    push_reach_radius: float = 0.04  # push: "hand reached the goal" radius (m)
    fall_penalty: float = 2.0  # any object fell off the table
    success_bonus: float = 5.0  # paid once, on the step that ends an episode by success (env.terminate_on_success)
    # success criteria (SPEC 3)
    point_tolerance: float = 0.03
    touch_max_displacement: float = 0.02
    touch_other_max_displacement: float = 0.01
    push_min_displacement: float = 0.05
    push_other_max_displacement: float = 0.02

    def validate(self) -> None:
        signed = {"touch_clearance", "push_reach", "push_height"}  # offsets, may be negative
        for f in fields(self):
            v = getattr(self, f.name)
            if not np.isfinite(v) or (v < 0 and f.name not in signed):
                raise ValueError(f"reward.{f.name} must be a finite number >= 0, got {v!r}")
        if self.distance_scale <= 0 or self.near_scale <= 0:
            raise ValueError("reward.distance_scale and reward.near_scale must be > 0")


@dataclass
class Snapshot:
    """What the world measures after a step (objects indexed in SHAPES order)."""

    hand: np.ndarray  # (3,) fingertip position
    touch: float  # touch sensor, 0/1
    arm_contacts: np.ndarray  # (3,) bool: objects the arm touches now
    hand_contacts: np.ndarray  # (3,) bool: objects the hand touches now
    displacement: np.ndarray  # (3,) planar distance each object moved since the command
    positions: np.ndarray  # (3, 3) centre of each object now
    fallen: np.ndarray  # (3,) bool
    arm_contacts_step: np.ndarray | None = None  # (3,) bool: objects the arm touched at any physics step since the last control step


@dataclass
class Goal:
    """The geometry of a command, fixed when it is given."""

    action: str
    target: int  # object index (SHAPES order) of the target
    point: np.ndarray  # (3,) the goal position of the fingertip (when the command is given)
    follows: bool = False  # the goal moves with the target (push)
    start: np.ndarray | None = None  # (3,) the target's centre when the command was given
    cone: float = 0.0  # touch, point: the goal rises by cone x the hand's horizontal distance to it beyond cone_radius;
    # push: it retreats towards the robot by cone x the hand's height above it beyond cone_radius
    cone_radius: float = 0.0

    def position(self, snap: "Snapshot") -> np.ndarray:
        """Where the fingertip should be now."""
        if self.follows:
            return self.point + (snap.positions[self.target] - self.start)
        return self.point

    @classmethod
    def make(cls, action: str, target: int, target_top: np.ndarray, target_centre: np.ndarray,
             config: RewardConfig) -> "Goal":
        if action == "point":
            p = target_top + np.array([0.0, 0.0, config.point_clearance])
        elif action == "touch":
            p = target_top + np.array([0.0, 0.0, config.touch_clearance])
        elif action == "push":
            p = target_centre + np.array([config.push_reach, 0.0, config.push_height])
        else:
            raise ValueError(f"unknown action {action!r}; expected one of {', '.join(ACTIONS)}")
        follows = (action == "push" and config.push_goal_follows) or (action == "touch" and config.touch_goal_follows)
        cone = {"touch": config.touch_cone, "push": config.push_cone, "point": config.point_cone}[action]
        return cls(action, int(target), p, follows, np.array(target_centre, dtype=float), float(cone),
                   float(config.cone_radius))


@dataclass
class EpisodeMemory:
    """What must be remembered across steps: which objects were ever touched."""

    ever_touched: np.ndarray = field(default_factory=lambda: np.zeros(len(SHAPES), dtype=bool))
    last_distance: float | None = None  # hand-to-goal distance before this step
    last_displacement: np.ndarray | None = None  # each object's displacement before this step

    def update(self, snap: Snapshot) -> None:
        self.ever_touched |= snap.arm_contacts
        if snap.arm_contacts_step is not None:
            self.ever_touched |= snap.arm_contacts_step
        self.last_displacement = snap.displacement.copy()


#: for each target index, the mask of the other objects
_OTHERS = [np.arange(len(SHAPES)) != t for t in range(len(SHAPES))]


def hand_to_goal(snap: Snapshot, goal: Goal) -> float:
    """Manhattan distance for point, Euclidean for touch and push (the paper's choice)."""
    diff = snap.hand - goal.position(snap)
    if goal.cone > 0.0 and goal.action in ("touch", "point"):  # the goal rises with the horizontal distance
        diff[2] -= goal.cone * max(0.0, float(np.sqrt(diff[0] ** 2 + diff[1] ** 2)) - goal.cone_radius)
    elif goal.cone > 0.0:  # push: the goal retreats towards the robot (-x) with the hand's height above it
        diff[0] += goal.cone * max(0.0, float(diff[2]) - goal.cone_radius)
    if goal.action == "point":
        return float(np.abs(diff).sum())
    return float(np.sqrt(diff @ diff))


def reward_terms(snap: Snapshot, goal: Goal, config: RewardConfig, last_distance: float | None = None,
                 distance: float | None = None, last_displacement: np.ndarray | None = None) -> dict[str, float]:
    """Each term of this step's reward (their sum is the reward).

    ``last_distance`` is the hand-to-goal distance before the step (for the approach term);
    ``distance`` this step's, if the caller has it already; ``last_displacement`` the objects'
    displacements before the step (for ``push_stuck_step``).
    """
    t = goal.target
    others = _OTHERS[t]
    d = hand_to_goal(snap, goal) if distance is None else distance
    terms = {"distance": -config.w_distance * d / config.distance_scale}
    if config.w_near > 0:
        terms["near"] = config.w_near * float(np.exp(-((d / config.near_scale) ** 2)))
    if config.w_approach > 0 and last_distance is not None:
        terms["approach"] = config.w_approach * (last_distance - d) / config.distance_scale
    # contacts at the end of the step or at any physics step of it (what success's "ever touched" counts)
    contacts = snap.arm_contacts if snap.arm_contacts_step is None else snap.arm_contacts | snap.arm_contacts_step
    if goal.action == "point":
        terms["contact"] = -config.contact_penalty * float(contacts.any())
    elif goal.action == "touch":
        wrong = contacts[others].any() or (snap.displacement[others] > config.touch_other_max_displacement).any()
        terms["wrong_object"] = -config.wrong_object_penalty * float(wrong)
        # graded, so the learner feels the target start to slide long before it fails
        moved = snap.displacement[t] / config.touch_max_displacement
        terms["pushed_target"] = -config.touch_push_penalty * min(moved, 2.0)
        terms["touching"] = config.touch_bonus * float(snap.hand_contacts[t] and moved < 1.0)
    else:  # push
        wrong = contacts[others].any() or (snap.displacement[others] > config.push_other_max_displacement).any()
        terms["wrong_object"] = -config.wrong_object_penalty * float(wrong)
        moved = snap.displacement[t]
        if config.push_progress_weight > 0:
            terms["progress"] = config.push_progress_weight * min(moved, 2.0 * config.push_min_displacement)
        if config.push_drive > 0 and last_displacement is not None:
            cap = config.push_min_displacement
            gained = min(moved, cap) - min(float(last_displacement[t]), cap)
            terms["drive"] = config.push_drive * gained / config.distance_scale
        pushed = moved >= config.push_min_displacement
        diff = snap.hand - goal.position(snap)  # "reached" is about the goal itself, not a funnel above it
        reached = float(np.sqrt(diff @ diff)) < config.push_reach_radius
        terms["pushed"] = config.push_bonus * float(reached and pushed)
        stuck = snap.arm_contacts[t] and not pushed
        if stuck and config.push_stuck_step > 0 and last_displacement is not None:
            stuck = moved - float(last_displacement[t]) < config.push_stuck_step
        terms["stuck"] = -config.push_stuck_penalty * float(stuck)
    terms["fallen"] = -config.fall_penalty * float(snap.fallen.any())
    return terms


def success(snap: Snapshot, memory: EpisodeMemory, goal: Goal, config: RewardConfig) -> bool:
    """Whether the command is accomplished in this state (judged at the end of an episode)."""
    t = goal.target
    others = _OTHERS[t]
    if goal.action == "point":
        diff = snap.hand - goal.position(snap)
        d = float(np.sqrt(diff @ diff))
        return d <= config.point_tolerance and not memory.ever_touched.any()
    if goal.action == "touch":
        return bool(
            snap.hand_contacts[t]
            and snap.displacement[t] < config.touch_max_displacement
            and not memory.ever_touched[others].any()
            and (snap.displacement[others] <= config.touch_other_max_displacement).all()
        )
    return bool(
        snap.displacement[t] >= config.push_min_displacement
        and (snap.displacement[others] <= config.push_other_max_displacement).all()
        and not snap.fallen.any()
    )
