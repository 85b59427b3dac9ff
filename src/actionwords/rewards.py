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

    r = -w_distance * d / d_scale + w_approach * (d_before - approach_gamma * d) / d_scale
        + w_near * exp(-(d / near_scale)^2) + (action's bonuses) - (action's penalties)

(``approach_gamma`` is 1 by default; at the learner's gamma the approach term is potential-based shaping.)

Nothing here reads the learner; everything is a function of a ``Snapshot`` of
the world and of the goal geometry fixed when the command is given.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, fields

import numpy as np

from actionwords.lexicon import SHAPES
from actionwords.tasks import EpisodeMemory, Goal, Snapshot, Verdict, get_task

__all__ = ["RewardConfig", "Snapshot", "Goal", "EpisodeMemory", "Verdict", "hand_to_goal", "reward_terms",
           "success", "judge"]


@dataclass
class RewardConfig:
    # goals
    point_clearance: float = 0.05  # pointing spot: this far above the target's top (m)
    touch_clearance: float = 0.006  # touch goal: the fingertip's centre this far above the target's top (m); the
    # finger's rounded end has a radius of 9 mm, so the hand that holds this goal rests on the target, pressing about
    # 3 mm into its top (the default before was -0.01, a press of about 2 cm that rolled a ball away and swept a
    # block; the first-success protocol used 0.005: the hand passing the top ended the episode)
    push_reach: float = -0.02  # push goal: this far beyond the target's centre, away from the robot (m); negative:
    # on the robot's side, inside the near face, so the hand that reaches it presses the target away along x
    push_height: float = 0.0  # push goal: this far above the target's centre (m)
    push_goal_follows: bool = True  # the push goal moves with the target, so the hand pressing on it keeps pressing
    push_follow_max: float = 0.08  # ... but only this far (m), so the hand stops once the push is done; 0: no limit
    touch_goal_follows: bool = False  # the touch goal moves with the target, so a hand on a ball that starts to roll
    # is sent after it rather than to where its top was
    touch_follow_max: float = 0.03  # ... but only this far (m); 0: no limit
    touch_cone: float = 1.0  # touch: the goal rises by this many metres per metre of horizontal distance to it,
    # a funnel that brings the hand down onto the top from above instead of into the target's side
    point_cone: float = 1.0  # point: the spot, as the distance term sees it, rises by this many metres per metre of
    # horizontal distance to it (beyond cone_radius), so the hand comes in from above instead of low over the
    # objects (success is still judged at the spot itself)
    cone_radius: float = 0.02  # the funnel is flat (the goal itself) within this horizontal distance (m)
    # shaping
    w_distance: float = 0.5
    w_approach: float = 20.0  # weight of the step's decrease of the distance (potential-style shaping)
    approach_gamma: float = 1.0  # the approach term is w_approach (d_before - approach_gamma d) / d_scale; at the
    # learner's gamma it is potential-based shaping (Ng, Harada & Russell 1999), which leaves the best behaviour as
    # it is; at 1 it also charges (1 - gamma) w_approach d / d_scale a step, a distance cost that ranks a straight
    # approach above any way round
    w_near: float = 1.0  # weight of a sharp bonus exp(-(d / near_scale)^2) close to the goal
    near_scale: float = 0.02
    distance_scale: float = 0.1  # distances are measured in units of 10 cm
    contact_penalty: float = 5.0  # point: any contact with an object, per step (the first-success protocol: 1)
    wrong_object_penalty: float = 5.0  # touch/push: touching or moving an object that is not the target (first
    # success: 1)
    touch_bonus: float = 3.0  # touch: the hand is in contact with the target and it has not moved
    touch_push_penalty: float = 1.0  # touch: per touch_max_displacement the target has moved (capped at 2x)
    touch_roll_penalty: float = 0.0  # touch: per touch_roll_step the target's displacement grew in this step (capped
    # at 5x): a ball that a hand pressing off its top rolls away slowly costs at every step it rolls, not only once
    # it is 2 cm away (0: off)
    touch_roll_step: float = 0.001
    push_bonus: float = 2.0  # push: hand near the push goal and target pushed beyond the threshold
    push_progress_weight: float = 30.0  # push: per metre the target has moved along the table (a level, paid every
    # step, capped at twice push_min_displacement)
    push_outward: bool = True  # push: progress is the target's gain in distance from the shoulder (a pull costs),
    # success needs it to end farther away, and the goal sits behind the target on the line from the shoulder
    # (push_reach along it); off: any direction counts and the goal is push_reach along x
    push_stuck_penalty: float = 0.5  # push: target touched but not (yet) moved beyond the threshold
    push_stuck_step: float = 0.001  # push: ... counted only in steps where the target's displacement from its start
    # grew less than this (m);
    # 0 would count every step of contact, taxing the very contact a push needs on its way to the threshold
    push_reach_radius: float = 0.04  # push: "hand reached the goal" radius (m)
    push_lift: float = 0.10  # push: once the target has slid push_min_displacement the right way, the goal rises to
    # this height above the target's top (m) for the rest of the command, so the hand lifts off; 0: off
    push_lift_margin: float = 0.0  # push_lift: ... once it has slid this much farther than push_min_displacement (m)
    fall_penalty: float = 2.0  # any object fell off the table
    success_bonus: float = 5.0  # paid once, on the step that ends an episode by success (env.terminate_on_success)
    hold_bonus: float = 2.0  # paid at every step at which the command, judged as at the end of a window, is met
    disturb_penalty: float = 3.0  # per step, per window_other_max_displacement the most-moved object that may not
    # move has moved so far in the window (capped at 2x): a knocked object costs until the window ends
    # staged goals (env.stages): sub-goals on the way to the verb's goal, the reward's distance measured along them
    stage_height: float = 0.06  # rise to and travel at this height above the target's top (m)
    stage_behind: float = 0.03  # push, pull: come down this far behind the target's centre, on the line of the slide
    stage_behind_height: float = 0.03  # ... first to this height above the target's top (m) ...
    stage_low_lift: float = 0.025  # ... then to this height above its centre (m) ...
    stage_low_under_top: float = 0.005  # ... and at least this far below its top (a low shape)
    pull_stage_behind: float | None = None  # pull: come down this far beyond the target's centre instead (m);
    # None: stage_behind, as push
    pull_stage_low_lift: float | None = None  # pull: drag from this height above the target's centre instead (m;
    # negative: below it, low on the far face); None: stage_low_lift, as push
    pull_straight: bool = False  # pull: the slide's line is straight towards the robot's body (-x) instead of the
    # line to the shoulder, for its stages and its goal (progress and success still count the way to the shoulder)
    stage_radius: float = 0.02  # a stage ends when the fingertip is this near its point (m) ...
    stage_patience: int = 20  # ... or after this many control steps in it
    stage_rise_back: float = 0.0  # the rise stage's point also this far back towards the shoulder from the
    # fingertip, on the table plane: the hand withdraws from the objects as it climbs (m; 0: straight up)
    stage_rise_height: bool = False  # the rise stage asks only for its height, not for the point straight above
    # where the fingertip started (its distance: the height to climb plus the way on to the next stage's point)
    stage_direct_behind: bool = False  # push, pull: no "over" stage when the fingertip starts on the side the
    # slide comes from (it goes straight to "behind")
    stage_still: float = 0.0  # ... or, after stage_still_after steps in it, once the fingertip has moved less than
    # this (m) in each of stage_still_steps steps in a row: the arm has stopped short (0: off)
    stage_still_steps: int = 3
    stage_still_after: int = 5
    # success criteria (met now: the first-success protocol)
    point_tolerance: float = 0.03
    touch_max_displacement: float = 0.02
    touch_other_max_displacement: float = 0.01
    push_min_displacement: float = 0.05
    push_other_max_displacement: float = 0.02
    # judged at the end of a window (the command-stream protocol), with point_tolerance, touch_max_displacement and
    # push_min_displacement above: no object other than the target (for point: none) moves more than this
    window_other_max_displacement: float = 0.01

    def validate(self) -> None:
        signed = {"touch_clearance", "push_reach", "push_height", "pull_stage_low_lift"}  # offsets, may be negative
        for f in fields(self):
            v = getattr(self, f.name)
            if v is None and f.name.startswith("pull_stage_"):
                continue  # as push
            if not np.isfinite(v) or (v < 0 and f.name not in signed):
                raise ValueError(f"reward.{f.name} must be a finite number >= 0, got {v!r}")
        if self.approach_gamma > 1.0:
            raise ValueError(f"reward.approach_gamma must be in [0, 1], got {self.approach_gamma!r}")
        if self.distance_scale <= 0 or self.near_scale <= 0 or self.touch_roll_step <= 0:
            raise ValueError("reward.distance_scale, reward.near_scale and reward.touch_roll_step must be > 0")
        if self.stage_radius <= 0 or self.stage_patience < 1 or self.stage_patience != int(self.stage_patience):
            raise ValueError("reward.stage_radius must be > 0 and reward.stage_patience a whole number >= 1")
        for name in ("stage_still_steps", "stage_still_after"):
            if getattr(self, name) < 1 or getattr(self, name) != int(getattr(self, name)):
                raise ValueError(f"reward.{name} must be a whole number >= 1")


def hand_to_goal(snap: Snapshot, goal: Goal) -> float:
    """The hand's distance to the goal as the reward sees it (the action's task decides the metric); with staged
    goals, before the last stage, the distance left along the stages (``tasks.base.Stages``)."""
    if goal.stages is not None:
        d = goal.stages.distance(snap.hand)
        if d is not None:
            return d
    return get_task(goal.action).distance(snap, goal)


def reward_terms(snap: Snapshot, goal: Goal, config: RewardConfig, last_distance: float | None = None,
                 distance: float | None = None, last_displacement: np.ndarray | None = None,
                 memory: EpisodeMemory | None = None) -> dict[str, float]:
    """Each term of this step's reward (their sum is the reward).

    ``last_distance`` is the hand-to-goal distance before the step (for the approach term);
    ``distance`` this step's, if the caller has it already; ``last_displacement`` the objects'
    displacements before the step (for ``push_stuck_step`` and ``touch_roll_penalty``); ``memory`` the command's memory
    so far, for the holding term (``hold_bonus``).
    """
    task = get_task(goal.action)
    d = task.distance(snap, goal) if distance is None else distance
    terms = {"distance": -config.w_distance * d / config.distance_scale}
    if config.w_near > 0:
        terms["near"] = config.w_near * float(np.exp(-((d / config.near_scale) ** 2)))
    if config.w_approach > 0 and last_distance is not None:
        terms["approach"] = config.w_approach * (last_distance - config.approach_gamma * d) / config.distance_scale
    task.terms(terms, snap, goal, config, last_displacement)
    terms["fallen"] = -config.fall_penalty * float(np.count_nonzero(snap.fallen) > 0)
    if config.disturb_penalty > 0 and memory is not None:
        moved = np.maximum(memory.max_displacement, snap.displacement).tolist()
        if task.moves_target:  # point may not move even its target; the others may not move for anyone
            moved[goal.target] = 0.0
        worst = max(moved)  # Python's max on the few floats: NumPy's maximum (displacements are never NaN)
        terms["disturbed"] = -config.disturb_penalty * min(worst / config.window_other_max_displacement, 2.0)
    if config.hold_bonus > 0 and memory is not None:
        terms["hold"] = config.hold_bonus * float(task.judge(snap, memory, goal, config,
                                                             _names(len(snap.displacement))).success)
    return terms


def success(snap: Snapshot, memory: EpisodeMemory, goal: Goal, config: RewardConfig) -> bool:
    """Whether the command is accomplished in this state (the first-success protocol)."""
    return bool(get_task(goal.action).success(snap, memory, goal, config))


def judge(snap: Snapshot, memory: EpisodeMemory, goal: Goal, config: RewardConfig,
          names: tuple[str, ...] | None = None) -> Verdict:
    """The command judged at the end of its window, with the reason when it failed."""
    return get_task(goal.action).judge(snap, memory, goal, config, names or _names(len(snap.displacement)))


@functools.lru_cache(maxsize=None)
def _names(n: int) -> tuple[str, ...]:
    """Objects' names where none are given: the paper's shapes, or "object 1".. on another table."""
    return SHAPES if n == len(SHAPES) else tuple(f"object {i + 1}" for i in range(n))
