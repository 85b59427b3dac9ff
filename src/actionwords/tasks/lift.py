"""lift: raise the fingertip clear of the objects without moving anything (a skill, not a command word).

The lift skill (``skills.LiftSkill``) acts at the start of a command whose hand
starts among the objects, until the fingertip is ``lift.height`` above the table;
the command's own actor then takes over.  Goal: the point straight above where
the fingertip started, ``lift.height + lift.margin`` above the table.  Euclidean
distance.  Any contact with an object is penalised (as for point), and so is any
object moved (``disturb_penalty``, every object counts).

Met now and judged: the fingertip at least ``lift.height`` above the table, no object in
contact, none moved more than ``window_other_max_displacement``.
"""

from __future__ import annotations

import numpy as np

from actionwords.tasks.base import Goal, Task, Verdict, cm, contacts_in_step, register_skill


class Lift(Task):
    name = "lift"
    moves_target = False

    @staticmethod
    def make_goal(target: int, hand: np.ndarray, table_height: float, height: float, margin: float,
                  target_centre: np.ndarray, shoulder: np.ndarray) -> Goal:
        point = np.array([hand[0], hand[1], table_height + height + margin])
        goal = Goal("lift", int(target), point, start=np.asarray(target_centre, float))
        goal.shoulder = np.asarray(shoulder, float)[:2]
        goal.clear_z = table_height + height  # the height at which the skill hands over
        return goal

    def terms(self, terms, snap, goal, config, last_displacement):
        terms["contact"] = -config.contact_penalty * float(contacts_in_step(snap).any())

    def success(self, snap, memory, goal, config):
        return self.judge(snap, memory, goal, config, ()).success

    def judge(self, snap, memory, goal, config, names):
        if snap.hand[2] < goal.clear_z:
            return Verdict(False, f"the fingertip is {cm(goal.clear_z - snap.hand[2])} cm below the clear height")
        if snap.arm_contacts.any():
            return Verdict(False, "the arm touches an object at the end")
        moved = np.maximum(memory.max_displacement, snap.displacement)
        if (moved > config.window_other_max_displacement).any():
            return Verdict(False, f"an object moved {cm(float(moved.max()))} cm")
        return Verdict(True, "")


register_skill(Lift())
