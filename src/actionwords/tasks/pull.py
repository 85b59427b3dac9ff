"""pull: drag the target along the table towards the robot, leaving the rest in place.

The mirror of push (``push.Slide`` with the direction reversed): the goal is
``push_reach`` inside the target's far face, on the line from the shoulder, at
``push_height`` above its centre, and follows the target (at most
``push_follow_max``).  The reward's terms are push's, with progress counted
towards the shoulder.

Met now and judged at the end of a window: the target slid at least
``push_min_displacement`` and ends nearer the shoulder than it started, no
other object moved more than ``window_other_max_displacement`` during the
window (``push_other_max_displacement`` for "met now"), and nothing fell.
A pull is not part of the paper's vocabulary; a world that names it among its
verbs (``world.actions``) trains it like any other.
"""

from __future__ import annotations

from actionwords.tasks.base import cm, register
from actionwords.tasks.push import Slide


class Pull(Slide):
    name = "pull"
    sign = -1.0

    def straight(self, config) -> bool:
        return bool(config.pull_straight)

    def behind(self, config) -> float:
        own = config.pull_stage_behind
        return config.stage_behind if own is None else own

    def low_lift(self, config) -> float:
        own = config.pull_stage_low_lift
        return config.stage_low_lift if own is None else own

    @staticmethod
    def wrong_way(name: str, metres: float) -> str:
        return f"the {name} was pushed {cm(metres)} cm away from the robot, not pulled towards it"


register(Pull())
