"""push: slide the target along the table, away from the robot, leaving the rest in place.

Goal: a point ``push_reach`` beyond the target's centre (negative: on the
robot's side, inside the near face) at ``push_height`` above it, moving with
the target (``push_goal_follows``), so the hand that reaches it presses the
target away.  Euclidean distance.  Touching or moving another object is
penalised.  The target's progress is paid as a level, ``push_progress_weight``
per metre (capped at twice the threshold): with ``push_outward`` only the
progress away from the shoulder counts and a pull towards the robot costs as
much as a push earns.  Reaching the goal with the target pushed pays
``push_bonus``; touching the target in a step in which it does not move
(below the threshold) costs ``push_stuck_penalty``.

The slide itself (``Slide``) is shared with pull, which runs the other way.

Met now: the target moved at least ``push_min_displacement`` (outwards, with
``push_outward``), no other object more than ``push_other_max_displacement``,
nothing fell.  Judged at the end of a window: the target slid at least
``push_min_displacement`` and ends farther from the shoulder than it started,
no other object moved more than ``window_other_max_displacement`` during the
window, and nothing fell.
"""

from __future__ import annotations

import math
import numpy as np

from actionwords.tasks.base import (
    Goal,
    Task,
    Verdict,
    cm,
    others_mask,
    planar_distance,
    register,
    wrong_object,
)


def outward(snap, goal) -> float:
    """How much farther from the shoulder the target is now than when the command was given (m)."""
    return planar_distance(snap.positions[goal.target], goal.shoulder) - start_distance(goal)


def start_distance(goal) -> float:
    """The target's distance from the shoulder on the table plane when the command was given (m).

    The same for every step of a command: kept on the goal with the arrays it was computed from, and computed
    again if either is replaced.
    """
    kept = goal.__dict__.get("_start_distance")
    if kept is None or kept[0] is not goal.start or kept[1] is not goal.shoulder:
        kept = goal._start_distance = (goal.start, goal.shoulder, planar_distance(goal.start, goal.shoulder))
    return kept[2]


class Slide(Task):
    """Slide the target along the table, away from the shoulder (``sign`` +1, push) or towards it (-1, pull)."""

    sign = 1.0

    def goal(self, target, top, centre, config):
        p = centre + np.array([self.sign * config.push_reach, 0.0, config.push_height])
        goal = Goal(self.name, target, p, bool(config.push_goal_follows), centre, 0.0, float(config.cone_radius),
                    follow_max=float(config.push_follow_max))
        if config.push_lift > 0.0:  # the slide done, the hand lifts off it
            need = float(config.push_min_displacement) + float(config.push_lift_margin)
            goal.lift_to = float(top[2]) + float(config.push_lift)
            goal.lift_when = lambda snap, g: self.gain(snap, g) >= need
        return goal

    def direction(self, goal: Goal, config) -> np.ndarray:
        """The slide's direction on the table (a unit vector): with ``push_outward`` on the line from the
        shoulder through the target's start (away for push, towards for pull), else (or for a ``straight`` slide)
        along x."""
        if config.push_outward and goal.shoulder is not None and not self.straight(config):
            u = goal.start[:2] - goal.shoulder
            return self.sign * u / np.sqrt(u @ u)
        return np.array([self.sign, 0.0])

    def straight(self, config) -> bool:
        """Whether the slide's line is along x whatever ``push_outward`` says (pull's ``pull_straight``)."""
        return False

    def behind(self, config) -> float:
        """How far behind the target's centre the slide starts, on its line (m)."""
        return config.stage_behind

    def low_lift(self, config) -> float:
        """How high above the target's centre the slide starts (m), before ``stage_low_under_top``'s cap."""
        return config.stage_low_lift

    def aim(self, goal: Goal, config) -> None:
        """With ``push_outward``, put the goal ``-push_reach`` behind the centre on the side the slide comes from."""
        if config.push_outward and goal.shoulder is not None:  # (a straight slide: along x, as ``goal`` put it)
            u = self.direction(goal, config)
            goal.point = goal.start + np.array([config.push_reach * u[0], config.push_reach * u[1],
                                                config.push_height])

    def needs_over(self, goal, hand, centre, config):
        """With ``stage_direct_behind``, not where the fingertip is already on the side the slide comes from
        (behind the target's centre on the line of the slide): it goes straight to "behind"."""
        if not config.stage_direct_behind:
            return True
        return float((np.asarray(hand[:2]) - centre[:2]) @ self.direction(goal, config)) >= 0.0

    def over(self, goal, centre, safe):
        """Over the target's centre, not over the goal behind it."""
        return np.array([centre[0], centre[1], safe])

    def approach(self, goal, top, centre, config):
        """Down behind the target (``stage_behind`` back from its centre on the line of the slide,
        ``stage_behind_height`` above the top), then low behind it (``stage_low_lift`` above the centre, at least
        ``stage_low_under_top`` below the top), where the slide starts."""
        behind = centre[:2] - self.behind(config) * self.direction(goal, config)
        low = centre[2] + min(self.low_lift(config), top - centre[2] - config.stage_low_under_top)
        return [("behind", np.array([behind[0], behind[1], top + config.stage_behind_height])),
                ("low", np.array([behind[0], behind[1], low]))]

    def gain(self, snap, goal) -> float:
        """How far the target went the right way: away from the shoulder for push, towards it for pull (m).

        Asked for by the step's terms, success test and judgement: computed once per snapshot (``Goal.memo``).
        """
        memo = goal.memo(snap)
        g = memo.get("gain")
        if g is None:
            g = memo["gain"] = self.sign * outward(snap, goal)
        return g

    def progress(self, snap, goal, config) -> float:
        """The target's progress as the reward counts it (m)."""
        if config.push_outward:
            return self.gain(snap, goal)
        return float(snap.displacement[goal.target])

    def terms(self, terms, snap, goal, config, last_displacement):
        t = goal.target
        wrong = wrong_object(snap, goal, config.push_other_max_displacement)
        terms["wrong_object"] = -config.wrong_object_penalty * float(wrong)
        moved = snap.displacement[t]
        progress = self.progress(snap, goal, config)
        if config.push_progress_weight > 0:
            terms["progress"] = config.push_progress_weight * min(progress, 2.0 * config.push_min_displacement)
        pushed = moved >= config.push_min_displacement and (not config.push_outward or progress > 0.0)
        diff = snap.hand - goal.position(snap)  # "reached" is about the goal itself
        reached = math.sqrt(diff.dot(diff)) < config.push_reach_radius
        terms["pushed"] = config.push_bonus * float(reached and pushed)
        stuck = snap.arm_contacts[t] and not pushed
        if stuck and config.push_stuck_step > 0 and last_displacement is not None:
            stuck = moved - float(last_displacement[t]) < config.push_stuck_step
        terms["stuck"] = -config.push_stuck_penalty * float(stuck)

    def success(self, snap, memory, goal, config):
        t = goal.target
        if not (snap.displacement[t] >= config.push_min_displacement
                and (not config.push_outward or self.gain(snap, goal) > 0.0)):
            return False  # most steps: the others need not be looked at
        near = snap.displacement[others_mask(len(snap.displacement), t)] <= config.push_other_max_displacement
        return np.count_nonzero(near) == near.size and not np.count_nonzero(snap.fallen)

    def judge(self, snap, memory, goal, config, names):
        t = goal.target
        if np.count_nonzero(snap.fallen):  # most steps: nothing is off the table
            fell = snap.fallen & ~memory.fallen_at_start  # one left on the floor by an earlier command does not count
            if np.count_nonzero(fell):
                return Verdict(False, f"the {names[int(np.flatnonzero(fell)[0])]} fell off the table")
        moved = float(snap.displacement[t])
        if moved < config.push_min_displacement:
            need = config.push_min_displacement
            return Verdict(False, lambda: f"the {names[t]} moved {cm(moved, need)} of {cm(need)} cm")
        out = self.gain(snap, goal)
        if out <= 0.0:
            return Verdict(False, self.wrong_way(names[t], -out))
        other = self.moved_others(snap, memory, goal, config.window_other_max_displacement, names)
        return Verdict(not other, other)


    @staticmethod
    def wrong_way(name: str, metres: float) -> str:
        """The failure reason of a slide that went ``metres`` the wrong way."""
        raise NotImplementedError


class Push(Slide):
    name = "push"

    @staticmethod
    def wrong_way(name: str, metres: float) -> str:
        return f"the {name} was pulled {cm(metres)} cm towards the robot, not pushed away"


register(Push())
