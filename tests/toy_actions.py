"""A toy fourth action for the tests: "wave", hold the fingertip 10 cm above the target, touching nothing.

A run learns it when its config names this module and the verb::

    [world]
    actions = ["point", "touch", "push", "wave"]
    task_modules = ["toy_actions"]

Importing the module registers the task (``tasks.register``); everything else (the actor's input, the
training plan, the namer's units, the metrics, the report) follows from ``world.actions``.
"""

from __future__ import annotations

import numpy as np

from actionwords.tasks import Goal, Task, Verdict, register
from actionwords.tasks.base import cm, contacts_in_step

#: the wave spot: this far above the target's top (m)
WAVE_HEIGHT = 0.10


class Wave(Task):
    name = "wave"

    def goal(self, target, top, centre, config):
        return Goal("wave", target, top + np.array([0.0, 0.0, WAVE_HEIGHT]), False, centre)

    def terms(self, terms, snap, goal, config, last_displacement):
        terms["contact"] = -config.contact_penalty * float(contacts_in_step(snap).any())

    @staticmethod
    def miss(snap, goal) -> float:
        diff = snap.hand - goal.position(snap)
        return float(np.sqrt(diff @ diff))

    def success(self, snap, memory, goal, config):
        return self.miss(snap, goal) <= config.point_tolerance and not memory.ever_touched.any()

    def judge(self, snap, memory, goal, config, names):
        d = self.miss(snap, goal)
        if d > config.point_tolerance:
            return Verdict(False, f"fingertip {cm(d, config.point_tolerance)} cm from the spot "
                                  f"{cm(WAVE_HEIGHT)} cm above the {names[goal.target]}")
        touching = np.flatnonzero(snap.arm_contacts)
        if touching.size:
            return Verdict(False, f"the arm touches the {names[touching[0]]} at the end")
        other = self.moved_others(snap, memory, goal, config.window_other_max_displacement, names)
        return Verdict(not other, other)


register(Wave())
