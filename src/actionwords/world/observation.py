"""Writers of the observation's blocks that follow a command (``ICubTableEnv`` fills the others itself).

Each writes into views of an observation array, so the env's own observation and the observation of a command
followed alongside (``ICubTableEnv.other_command``) are written by the same code.
"""

from __future__ import annotations

import numpy as np

from actionwords.tasks.base import Goal, Snapshot, Stages


def stage_time(stages: Stages) -> float:
    """The steps spent in the current stage as a share of the stages' patience, at most 1."""
    return min(1.0, stages.steps_in / stages.patience)


def write_command_blocks(action: np.ndarray, target: np.ndarray, action_index: int, target_obs: np.ndarray) -> None:
    """Write a command's action one-hot and target block into their views of an observation."""
    action[:] = 0.0
    action[action_index] = 1.0
    target[:] = target_obs


def write_goal_blocks(offset: np.ndarray | None, stage: np.ndarray | None, time: np.ndarray | None, goal: Goal,
                       seen: int, snap: Snapshot, stage_offset: np.ndarray | None = None,
                       seen_goal: Goal | None = None, scales: tuple[float, ...] = (0.1,),
                       shaped: bool = False, motion: np.ndarray | None = None, start: np.ndarray | None = None,
                       motion_scale: float = 0.02) -> None:
    """Write the blocks that follow a command's goal into their views of an observation (None: not observed):
    the fingertip from the object ``seen`` (``observe_offset``), the stage one-hot, the time in the stage, and the
    fingertip from the point of the stage of ``seen_goal`` (``observe_stage_offset``; None: ``goal``), and how far the
    object ``seen`` has moved from ``start`` (``observe_target_motion``)."""
    if offset is not None:
        offset[:] = np.clip((snap.hand - snap.positions[seen]) / 0.25, -1.0, 1.0)
    if stage is not None:
        stage.fill(0.0)
        stage[goal.stages.kind] = 1.0
    if time is not None:
        time[0] = stage_time(goal.stages)
    if stage_offset is not None:
        diff = (seen_goal or goal).offset_from_sent(snap, shaped)
        for i, scale in enumerate(scales):
            stage_offset[3 * i:3 * i + 3] = np.tanh(diff / scale)
    if motion is not None:
        motion[:] = np.tanh((snap.positions[seen] - start[seen]) / motion_scale)
