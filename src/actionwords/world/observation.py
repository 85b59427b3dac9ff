"""Writers of the observation's blocks that follow a command (``ICubTableEnv`` fills the others itself).

Each writes into views of an observation array, so the env's own observation and the observation of a command
followed alongside (``ICubTableEnv.other_command``) are written by the same code.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from actionwords.tasks.base import Goal, Snapshot, Stages

if TYPE_CHECKING:  # pragma: no cover
    from actionwords.world.env_config import EnvConfig


class GoalViews(NamedTuple):
    """Views of an observation's blocks that follow a command's goal (None: the observation has no such block)."""

    offset: np.ndarray | None  # the fingertip from the object the code points at (observe_offset)
    stage: np.ndarray | None  # the stage one-hot
    time: np.ndarray | None  # the time in the stage (observe_stage_time)
    stage_offset: np.ndarray | None  # the fingertip from its stage's point (observe_stage_offset)
    motion: np.ndarray | None  # how far the object the code points at has moved (observe_target_motion)
    obstacle: np.ndarray | None  # the fingertip from the nearest other object (observe_obstacle)


def stage_time(stages: Stages) -> float:
    """The steps spent in the current stage as a share of the stages' patience, at most 1."""
    return min(1.0, stages.steps_in / stages.patience)


def write_command_blocks(action: np.ndarray, target: np.ndarray, action_index: int, target_obs: np.ndarray) -> None:
    """Write a command's action one-hot and target block into their views of an observation."""
    action[:] = 0.0
    action[action_index] = 1.0
    target[:] = target_obs


def write_goal_blocks(views: GoalViews, goal: Goal, seen: int, snap: Snapshot, config: "EnvConfig",
                      start: np.ndarray, seen_goal: Goal | None = None) -> None:
    """Write the blocks that follow a command's goal into their ``views``, as ``config`` observes them: the
    fingertip from the object ``seen``, the stage one-hot, the time in the stage, the fingertip from the point of
    the stage of ``seen_goal`` (None: ``goal``), how far the object ``seen`` has moved from ``start``, and the
    fingertip from the nearest object but ``seen``."""
    offset, stage, time, stage_offset, motion, obstacle = views
    if offset is not None:
        offset[:] = np.clip((snap.hand - snap.positions[seen]) / 0.25, -1.0, 1.0)
    if stage is not None:
        stage.fill(0.0)
        stage[goal.stages.kind] = 1.0
    if time is not None:
        time[0] = stage_time(goal.stages)
    if stage_offset is not None:
        diff = (seen_goal or goal).offset_from_sent(snap, config.stage_offset_shaped)
        for i, scale in enumerate(config.stage_offset_scales):
            stage_offset[3 * i:3 * i + 3] = np.tanh(diff / scale)
    if motion is not None:
        motion[:] = np.tanh((snap.positions[seen] - start[seen]) / config.target_motion_scale)
    if obstacle is not None:
        obstacle[:] = np.tanh(nearest_other(snap.hand, snap.positions, seen) / config.obstacle_scale)


def nearest_other(hand: np.ndarray, positions: np.ndarray, seen: int) -> np.ndarray:
    """The fingertip ``hand`` minus the centre of the object nearest to it among ``positions`` but ``seen`` (zeros
    when there is no other object)."""
    diffs = hand - np.delete(positions, seen, axis=0)
    if not len(diffs):
        return np.zeros(3)
    return diffs[int(np.argmin(np.einsum("ij,ij->i", diffs, diffs)))]
