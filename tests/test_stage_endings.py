"""benchmarks/stage_endings.py: how a command's stages are counted as they end."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from actionwords.tasks.base import Stages

pytestmark = pytest.mark.usefixtures("benchmarks_on_path")  # tests/conftest.py


class FakeEnv:
    """A command whose fingertip follows a script: just what ``Watch`` reads."""

    def __init__(self, path, stages, window):
        self.path, self.t = [np.asarray(p, float) for p in path], 0
        self.goal = SimpleNamespace(stages=stages)
        self.config = SimpleNamespace(episode_steps=window)
        self.vocab = SimpleNamespace(actions=("point", "touch", "push"))
        self.action_index = 2
        self.world = SimpleNamespace(hand_position=lambda: self.path[self.t])

    def set_command(self):
        pass

    def step(self):
        self.goal.stages.advance(self.path[self.t])
        return {"applied_action": np.zeros(4) if self.t > 0 else np.ones(4)}


def test_stages_are_counted_as_reached_waited_out_or_open():
    from stage_endings import Watch

    points = [np.array([0.0, 0.0, 0.5]), np.array([0.01, 0.0, 0.5]), np.array([0.3, 0.3, 0.5]),
              np.array([0.3, 0.3, 0.3])]
    stages = Stages([0, 1, 2, 3], points, np.array([0.3, 0.3, 0.2]), 0.02, 3)
    far = [1.0, 1.0, 1.0]
    # the first step reaches the first point and, at once, the second; the third is waited out in 3 steps; the
    # fourth is still open when the 5-step window ends
    path = [far, [0.005, 0.0, 0.5], far, far, far, far]
    env = FakeEnv(path, stages, window=5)
    watch = Watch(env, still=0.02)
    env.set_command()  # Watch's hook: the command begins in stage 0
    for t in range(5):
        env.t = t + 1
        watch(0, t, None, None, env.step())
    got = [(s["stage"], s["end"], s["steps"]) for s in watch.stages]
    assert got == [("rise", "reached", 1), ("over", "reached", 0), ("behind", "waited", 3), ("low", "open", 1)]
    assert watch.stages[2]["stopped"]  # no change was sent in its last three steps
    assert not watch.stages[0]["stopped"]
