"""point: hold the fingertip over the target without touching anything.

Goal: a spot ``point_clearance`` above the target's top, seen through a funnel
(``point_cone``: beyond ``cone_radius`` horizontally the spot rises by that
many metres per metre, so the hand comes in from above).  Manhattan distance
(the paper's choice).  Any contact with an object is penalised.

Met now: the fingertip within ``point_tolerance`` of the spot itself and no
object ever touched.  Judged at the end of a window: within
``point_tolerance`` of the spot, nothing in contact at the end, and no object
moved more than ``window_other_max_displacement`` during the window.
"""

from __future__ import annotations

import math
import numpy as np

from actionwords.tasks.base import EpisodeMemory, Goal, Snapshot, Task, Verdict, cm, contacts_in_step, register


class Point(Task):
    name = "point"
    manhattan = True
    moves_target = False

    def goal(self, target, top, centre, config):
        return Goal("point", target, top + np.array([0.0, 0.0, config.point_clearance]), False, centre,
                    float(config.point_cone), float(config.cone_radius))

    def terms(self, terms, snap, goal, config, last_displacement):
        terms["contact"] = -config.contact_penalty * float(np.count_nonzero(contacts_in_step(snap)) > 0)

    @staticmethod
    def miss(snap: Snapshot, goal: Goal) -> float:
        """The fingertip's distance to the spot; asked for by the success test and the judgement of a step, so
        computed once per snapshot (``Goal.memo``)."""
        memo = goal.memo(snap)
        miss = memo.get("miss")
        if miss is None:
            diff = snap.hand - goal.position(snap)
            miss = memo["miss"] = math.sqrt(diff.dot(diff))
        return miss

    def success(self, snap, memory: EpisodeMemory, goal, config):
        return self.miss(snap, goal) <= config.point_tolerance and not np.count_nonzero(memory.ever_touched)

    def judge(self, snap, memory, goal, config, names):
        d = self.miss(snap, goal)
        if d > config.point_tolerance:
            return Verdict(False, lambda: f"fingertip {cm(d, config.point_tolerance)} cm from the spot above the "
                                          f"{names[goal.target]} (at most {cm(config.point_tolerance)} allowed)")
        touching = np.flatnonzero(snap.arm_contacts)
        if touching.size:
            return Verdict(False, f"the arm touches the {names[touching[0]]} at the end")
        moved = np.maximum(memory.max_displacement, snap.displacement)
        worst = int(np.argmax(moved))
        if moved[worst] > config.window_other_max_displacement:
            limit = config.window_other_max_displacement
            return Verdict(False, f"the {names[worst]} moved {cm(moved[worst], limit)} cm (at most {cm(limit)} allowed)")
        return Verdict(True, "")


register(Point())
