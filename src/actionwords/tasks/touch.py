"""touch: rest the hand on the target without moving it or anything else.

Goal: the target's top (``touch_clearance`` above it), seen through a funnel
(``touch_cone``) so the hand comes down onto the top instead of into the
target's side; with ``touch_goal_follows`` it moves with the target, at most
``touch_follow_max``.  Euclidean distance.  Touching or moving another object is
penalised, and so is moving the target (graded; with ``touch_roll_penalty`` also each step
it moves on); resting on it pays.

Met now: the hand touches the target, the target moved less than
``touch_max_displacement``, no other object was ever touched and none moved
more than ``touch_other_max_displacement``.  Judged at the end of a window: the
hand touches the target at the end, the target moved less than
``touch_max_displacement``, and no other object moved more than
``window_other_max_displacement`` during the window.
"""

from __future__ import annotations

import numpy as np

from actionwords.tasks.base import Goal, Task, Verdict, cm, others_mask, register, wrong_object


class Touch(Task):
    name = "touch"

    def goal(self, target, top, centre, config):
        return Goal("touch", target, top + np.array([0.0, 0.0, config.touch_clearance]),
                    follows=bool(config.touch_goal_follows), start=centre, cone=float(config.touch_cone),
                    cone_radius=float(config.cone_radius), follow_max=float(config.touch_follow_max))

    def terms(self, terms, snap, goal, config, last_displacement):
        t = goal.target
        wrong = wrong_object(snap, goal, config.touch_other_max_displacement)
        terms["wrong_object"] = -config.wrong_object_penalty * float(wrong)
        # graded, so the learner feels the target start to slide long before it fails
        moved = snap.displacement[t] / config.touch_max_displacement
        terms["pushed_target"] = -config.touch_push_penalty * min(moved, 2.0)
        terms["touching"] = config.touch_bonus * float(snap.hand_contacts[t] and moved < 1.0)
        if config.touch_roll_penalty > 0.0 and last_displacement is not None:
            grew = max(0.0, float(snap.displacement[t]) - float(last_displacement[t])) / config.touch_roll_step
            terms["rolling"] = -config.touch_roll_penalty * min(grew, 5.0)

    def success(self, snap, memory, goal, config):
        t = goal.target
        if not (snap.hand_contacts[t] and snap.displacement[t] < config.touch_max_displacement):
            return False  # most steps: the others need not be looked at
        others = others_mask(len(snap.displacement), t)
        near = snap.displacement[others] <= config.touch_other_max_displacement
        return not np.count_nonzero(memory.ever_touched[others]) and np.count_nonzero(near) == near.size

    def judge(self, snap, memory, goal, config, names):
        t = goal.target
        if not snap.hand_contacts[t]:
            return Verdict(False, f"the hand does not touch the {names[t]} at the end")
        if snap.displacement[t] >= config.touch_max_displacement:
            moved = snap.displacement[t]
            return Verdict(False, lambda: f"the {names[t]} moved {cm(moved, config.touch_max_displacement)} cm "
                                          f"(a touch must move it less than {cm(config.touch_max_displacement)})")
        other = self.moved_others(snap, memory, goal, config.window_other_max_displacement, names)
        return Verdict(not other, other)


register(Touch())
