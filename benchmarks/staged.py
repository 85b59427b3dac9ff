"""A probe: each command's reward as a sequence of sub-goals, with the stage the arm is in as an input.

The scripted arm (``stream_ceiling.py``) meets every bar by going through a few waypoints, and a network of the
actor's size fitted to it holds its behaviour only when it is told which waypoint it is heading for
(``imitation_probe.py --extra phase``).  This env gives a learner that structure without giving it the motion:
at each command it lays out the stages of the command's verb (what a reward machine calls its states),

- rise: straight up from where the fingertip is to 6 cm above the target's top (only if it is below that);
- over: 6 cm above the target's top, over its goal (point, touch) or over its centre (push, pull);
- behind (push, pull): 3 cm above the target's top, 3 cm behind its centre on the line of the slide;
- low (push, pull; with ``low``): down behind it, 2.5 cm above its centre (at most 0.5 cm below its top);
- slide (push, pull; with ``slide``): through to ``slide`` m beyond the target's start, at the low stage's height;
- goal: the verb's own goal, as the default reward has it;

and the reward's distance terms (distance, approach, near) measure the distance along what is left of that
path: to the current stage's point plus the lengths of the legs after it to the verb's goal.  A stage ends when
the fingertip comes within ``radius`` of its point, or after ``patience`` steps in it; stages never go back.  The
actor (and critic) read the stage as a one-hot block of 6 more inputs.  Every other reward term, the judge and
the protocol are the default's.  No joint angle, no path of the arm and no action comes from it: the learner is
CACLA, learning every movement from the reward.

A probe, not an option of the package (docs/action.md).
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces

import actionwords.world.env as env_module
from actionwords.rewards import hand_to_goal as task_distance
from actionwords.world.env import ICubTableEnv

SAFE = 0.06  # m above the target's top while travelling (the scripted arm's height)
BEHIND = 0.03  # push, pull: come down this far behind the target's centre, on the line of the slide
BEHIND_HIGH = 0.03  # ... to this far above its top
LOW_LIFT = 0.025  # the low stage: this far above the target's centre ...
LOW_UNDER_TOP = 0.005  # ... and at least this far below its top
STAGES = ("rise", "over", "behind", "low", "slide", "goal")


class Stages:
    """The stages of one command: their points, the length of the path left after each, the current one."""

    def __init__(self, kinds: list[int], points: list[np.ndarray], goal_point: np.ndarray, radius: float,
                 patience: int):
        self.kinds, self.points, self.radius, self.patience = kinds, points, radius, patience
        legs = [*points, goal_point]
        self.rest = [sum(math.dist(legs[j], legs[j + 1]) for j in range(k, len(points))) for k in range(len(points))]
        self.k = 0  # index of the current stage in ``points``; len(points): the verb's own goal
        self.steps_in = 0

    @property
    def kind(self) -> int:
        return self.kinds[self.k] if self.k < len(self.points) else len(STAGES) - 1

    def distance(self, snap, goal) -> float:
        """The path distance left from the fingertip; ends the stages reached (the caller's step)."""
        while self.k < len(self.points):
            e = math.dist(snap.hand, self.points[self.k])
            if e >= self.radius and self.steps_in < self.patience:
                return e + self.rest[self.k]
            self.k += 1
            self.steps_in = 0
        return task_distance(snap, goal)


def staged_distance(snap, goal) -> float:
    stages = getattr(goal, "stages", None)
    return task_distance(snap, goal) if stages is None else stages.distance(snap, goal)


env_module.hand_to_goal = staged_distance  # the env's distance terms read the staged distance where a goal has stages


class StagedEnv(ICubTableEnv):
    """``ICubTableEnv`` with staged goals and the stage as 6 more inputs (see the module's docstring)."""

    def __init__(self, config=None, vocab=None, radius: float = 0.02, patience: int = 20, low: bool = False,
                 slide: float = 0.0):
        super().__init__(config, vocab=vocab)
        self.radius, self.patience, self.low, self.slide = radius, patience, low, slide
        n = self.observation_space.shape[0] + len(STAGES)
        self.observation_space = spaces.Box(-1.0, 1.0, shape=(n,), dtype=np.float64)

    def set_command(self, action, slot, target_code=None) -> None:
        super().set_command(action, slot, target_code)
        self.goal.stages = self.plan()
        self.memory.last_distance = staged_distance(self.snapshot(), self.goal)

    def plan(self) -> Stages:
        w, g = self.world, self.goal
        hand = w.hand_position()
        centre = w.object_positions()[g.target]
        top = float(w.object_top(w.shapes[g.target])[2])
        safe = top + SAFE
        kinds, points = [], []
        if hand[2] < safe - self.radius:
            kinds.append(0)
            points.append(np.array([hand[0], hand[1], safe]))
        if g.action in ("push", "pull"):
            d = centre[:2] - g.shoulder
            d = (1.0 if g.action == "push" else -1.0) * d / np.linalg.norm(d)
            behind = centre[:2] - BEHIND * d
            kinds += [1, 2]
            points += [np.array([centre[0], centre[1], safe]), np.array([behind[0], behind[1], top + BEHIND_HIGH])]
            low = centre[2] + min(LOW_LIFT, top - centre[2] - LOW_UNDER_TOP)
            if self.low:
                kinds.append(3)
                points.append(np.array([behind[0], behind[1], low]))
            if self.slide > 0.0:
                end = centre[:2] + self.slide * d
                kinds.append(4)
                points.append(np.array([end[0], end[1], low]))
        else:
            kinds.append(1)
            points.append(np.array([g.point[0], g.point[1], max(safe, g.point[2])]))
        return Stages(kinds, points, np.asarray(g.point, float), self.radius, self.patience)

    def step(self, action):
        stages = self.goal.stages
        stages.steps_in += 1
        return super().step(action)

    def _observe(self, snap) -> np.ndarray:
        obs = super()._observe(snap)
        stage = np.zeros(len(STAGES))
        stages = getattr(self.goal, "stages", None)
        stage[len(STAGES) - 1 if stages is None else stages.kind] = 1.0
        return np.concatenate([obs, stage])
