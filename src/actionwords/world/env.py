"""The Gymnasium environment ``actionwords/ICubTable-v0``.

Observation (19 values with the paper's three verbs; the first 11 are the paper's actor input)::

    [ 4 arm angles scaled to [-1, 1] | touch 0/1 | action one-hot (a unit per verb) | target slot one-hot (a unit per slot)
      | stage one-hot (5: rise, over, behind, low, goal) | stage offset (3: tanh of the fingertip minus its stage's point,
      over 10 cm) ]

The stage blocks come with staged goals (``stages``, the default; ``tasks.base.Stages``; the offset with
``observe_stage_offset``, the default); without them the observation is the paper's 11 values.  Other blocks
are options (``EnvConfig.observe_*``; ``env_config.observation_blocks`` gives the order): the fingertip and its
offset from the target before the stage, the stage time after it, the target's motion last.  The blocks that
follow a command are written by ``world.observation``.

The verbs are the env's ``vocab`` (``lexicon.Vocabulary``, from the run's
``world.actions``; the paper's point, touch and push by default), each acted
out and judged by the task registered under its name (``tasks``), and its
table (``vocab.layout``: slots, shapes, colours), which the world is built from.

With ``target_input = "position"`` the target block is 2 values instead of one per slot: the table
position the target code points at (``_target_position``).

Action: ``Box(-1, 1, (4,))``, one value per arm joint, scaled by ``max_joint_delta_deg`` and added to
the arm's current joint angles (``action_base="position"``, the paper: "the
arm position change that is added to the input in the next time step") or to
the previous joint targets (``action_base="target"``).  The result is
clipped to the joint ranges and sent to the position actuators, then the
physics runs ``frame_skip`` steps.

``reset(seed=, options=)`` takes, through ``options``: ``arm`` (initial joint
angles in radians; a posture region "box", "workspace" or "rest" to draw one
from; or "keep": the arm stays where it is and, with the same scene, the
objects go back to their slots where the arm is not in the way, as between
the commands of a stream: ``TableWorld.tidy``), ``scene`` (a
``Scene`` or its text), ``action`` (word or index), ``slot`` (the true target
slot, name or index), ``target_code`` (the values, one per slot, the actor sees as the
target position, e.g. the localizer's output; defaults to the one-hot of
``slot``).  Whatever is missing is drawn from ``np_random`` (the posture from
``init_region``).  ``set_command`` changes the command during an
episode; success is then judged against the new one.

``info`` carries every reward term (``reward_<term>``), ``is_success``, the
hand-to-goal distance and the command; ``step``'s also ``applied_action``, the
change the arm was sent, in action units: the action clipped to [-1, 1] and
to the joint ranges.  A joint at its limit, pressed further, shows 0 there;
one that contact forces pushed slightly past the limit shows the small step
back to it (``action_base="position"``).  With ``terminate_on_success`` (the
default) an episode terminates on the first step at which the command
succeeds, and that step's reward carries ``reward.success_bonus``; otherwise
it is truncated after ``episode_steps`` steps, and the truncating step's
``info`` holds ``window_success`` and ``reason``: the command judged at the end
of its window (``judge``), as the command-stream protocol judges it.  ``allow_termination = False``
(set after ``reset``) holds termination off, as the changed-command
experiment does until its switch.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from actionwords.lexicon import DEFAULT_VOCABULARY, Vocabulary, one_hot
from actionwords.rewards import (
    EpisodeMemory,
    Goal,
    Snapshot,
    Verdict,
    hand_to_goal,
    judge,
    reward_terms,
    success,
)
from actionwords.tasks import get_task
from actionwords.tasks.base import Stages
from actionwords.world.env_config import (  # noqa: F401 - also read from here (tests, benchmarks)
    INIT_REGIONS,
    N_JOINTS,
    EnvConfig,
    obs_size,
    observation_blocks,
)
from actionwords.world.fingertip_control import joint_change, null_direction
from actionwords.world.observation import GoalViews, write_command_blocks, write_goal_blocks
from actionwords.world.physics import TableWorld, clip

#: a reward term's key in ``info`` ("reward_<term>"), made once per term rather than once per step
_INFO_KEYS: dict[str, str] = {}


@dataclass
class OtherCommand:
    """A command followed alongside the one given (``ICubTableEnv.other_command``)."""

    action_index: int
    slot: int
    goal: Goal
    memory: EpisodeMemory
    obs: np.ndarray  # its observation now


class ICubTableEnv(gym.Env):
    """The iCub at its table: point at, touch or push (or another verb of ``vocab``) the object in one slot."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 25}

    def __init__(self, config: EnvConfig | None = None, render_mode: str | None = None,
                 render_camera: str = "overview", render_size: tuple[int, int] = (320, 240),
                 vocab: Vocabulary | None = None):
        self.config = config or EnvConfig()
        self.config.validate()
        self.vocab = DEFAULT_VOCABULARY if vocab is None else vocab
        for verb in self.vocab.actions:
            get_task(verb)  # a verb without a task is refused here, not at its first command
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"unsupported render_mode {render_mode!r}; use 'rgb_array' or None")
        self.render_mode = render_mode
        self.render_camera = render_camera
        self.render_size = render_size
        self.world = TableWorld(touch_threshold=self.config.touch_threshold, layout=self.vocab.layout,
                                timestep=self.config.timestep, sleep=self.config.sleep)
        self.blocks = observation_blocks(self.config, self.vocab)
        self._slices, start = {}, 0
        for name, n in self.blocks:
            self._slices[name] = slice(start, start + n)
            start += n
        self._obs = np.zeros(start)
        # views of the observation's blocks: the arm, touch and hand blocks change every step, the action and
        # target blocks only with the command (written by set_command)
        self._obs_arm = self._obs[self._slices["arm"]]
        self._obs_touch = self._obs[self._slices["touch"]]
        self._obs_action = self._obs[self._slices["action"]]
        self._obs_target = self._obs[self._slices["target"]]
        self._obs_hand = self._block(self._obs, "hand")
        self._goal_views = self._goal_block_views(self._obs)
        self._seen_goal: Goal | None = None  # the staged goal of the object the code points at, where that is not
        # the commanded one (observe_stage_offset: the offset is to the sub-goals of what the actor was told; the
        # stage one-hot still follows the commanded object's stages, docs/world.md)
        self.observation_space = spaces.Box(-1.0, 1.0, shape=(start,), dtype=np.float64)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(len(self.world.joint_low),), dtype=np.float64)
        self._delta = float(np.radians(self.config.max_joint_delta_deg))
        self._governed = True  # the speed governor applies to the command in force (set_command)
        self._init_low = np.maximum(np.radians(self.config.init_low_deg), self.world.joint_low)
        self._init_high = np.minimum(np.radians(self.config.init_high_deg), self.world.joint_high)
        self._camera = None
        self.steps = 0
        self.action_index = 0
        self.slot = 0
        self.target_code = one_hot(0, self.vocab.n_slots)
        self._target_obs = self.target_code  # the observation's target block for the command (set_command)
        self._table_centre = np.array([*self.world.slot_xy.mean(axis=0), self.world.table_height])
        self.goal: Goal | None = None
        self.memory = EpisodeMemory(len(self.world.shapes))
        self.allow_termination = True  # with terminate_on_success; the changed-command experiment holds it off
        if self.config.target_input == "slot":  # (a position target block waits for the first command)
            self._write_command_obs()

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        rng = self.np_random
        scene = options.get("scene")
        if scene is None:
            scene = self.vocab.scene_at(int(rng.integers(self.vocab.n_scenes)))
        elif isinstance(scene, str):
            scene = self.vocab.parse_scene(scene)
        action = options.get("action")
        if action is None:
            action = int(rng.integers(self.vocab.n_actions))
        slot = options.get("slot")
        slot = int(rng.integers(self.vocab.n_slots)) if slot is None else self.vocab.slot_index(slot)
        arm = options.get("arm")
        keep = isinstance(arm, str) and arm == "keep"
        if keep:  # objects back to their slots, the arm where it is
            arm = self.world.arm_angles()
        elif arm is None or isinstance(arm, str):
            region = self.config.init_region if arm is None else arm
            self.world.reset(scene, self._init_low)  # check postures against this episode's objects
            arm = self.sample_posture(rng, region)
        if keep and scene == self.world.scene:
            self.world.tidy()
        else:
            self.world.reset(scene, np.asarray(arm, dtype=float))
        self.steps = 0
        self.allow_termination = True
        self.set_command(action, slot, options.get("target_code"))
        snap = self.snapshot()
        return self._observe(snap), self._info(snap, {})

    def step(self, action):
        # the joint arithmetic on Python floats, one value per joint: the same operations in the same order as
        # NumPy's on these four values, without a NumPy call's fixed cost for each
        a = [clip(x, -1.0, 1.0) for x in np.asarray(action, dtype=float).tolist()]
        delta = self._delta
        w = self.world
        base = (w.arm_angles() if self.config.action_base == "position" else w.joint_targets()).tolist()
        jac = null = None  # the fingertip's Jacobian at this posture, and its null direction (fingertip actions)
        if self.config.action_space == "fingertip":  # the outputs move the fingertip: the joint changes that do it
            jac = w.fingertip_jacobian()
            null = null_direction(jac)
            change = joint_change(jac, np.array(base), w.joint_low, w.joint_high,
                                  self.config.fingertip_step * np.array(a[:3]), delta * a[3], null) / delta
            most = float(np.max(np.abs(change)))
            a = (change / most if most > 1.0 else change).tolist()  # the arm's top speed: slower, same direction
        scale = 1.0  # the speed governor's factor (1: the change as commanded)
        if self.config.max_hand_step > 0.0 and self._governed:
            move = (w.fingertip_jacobian() if jac is None else jac) @ (delta * np.array(a))
            reach = math.sqrt(move.dot(move))  # np.linalg.norm's arithmetic for a vector, without its wrapper
            if reach > self.config.max_hand_step:
                scale = self.config.max_hand_step / reach
                a = [x * scale for x in a]
        stages = self.goal.stages
        hand_before = None if stages is None else w.hand_position()  # a copy
        sent = w.step([b + delta * x for b, x in zip(base, a)], self.config.frame_skip)  # clipped to the joint ranges
        applied = np.array([(s - b) / delta for s, b in zip(sent, base)])  # the change the arm was sent, joint
        # limits applied
        if jac is not None:  # ... as the actor's outputs: the fingertip's change and the elbow's swing
            moved = delta * applied
            applied = np.clip(np.append(jac @ moved / self.config.fingertip_step, null @ moved / delta), -1.0, 1.0)
        self.steps += 1
        snap = self.snapshot()
        self._last_step = (snap, hand_before)
        d, terms = self._reward_terms(self.goal, self.memory, snap, hand_before)
        if self._seen_goal is not None:
            self._seen_goal.stages.advance(snap.hand)
        ok = self.is_success(snap)
        terminated = (ok and self.config.terminate_on_success and self.allow_termination
                      and self.vocab.actions[self.action_index] in self.config.terminate_actions)
        if terminated:
            terms["success"] = self.config.reward.success_bonus
        reward = float(sum(terms.values()))
        truncated = self.steps >= self.config.episode_steps and not terminated
        info = self._info(snap, terms, d, ok)
        info["applied_action"] = applied
        if self.config.max_hand_step > 0.0:
            info["governor_scale"] = scale
        if truncated and self.steps == self.config.episode_steps:  # the end of the window (once, not after it)
            verdict = self.judge(snap)
            info["window_success"], info["reason"] = verdict.success, verdict.reason
        return self._observe(snap), reward, terminated, truncated, info

    def _reward_terms(self, goal: Goal, memory: EpisodeMemory, snap: Snapshot,
                      hand_before: np.ndarray | None) -> tuple[float, dict[str, float]]:
        """The step's distance and reward terms for the command of ``goal`` and ``memory`` (both advanced)."""
        stages, lifted, moved_on = goal.stages, goal.lifted, False
        if stages is not None:
            stage = stages.k
            stages.advance(snap.hand)
            moved_on = stages.k != stage
        d = hand_to_goal(snap, goal)  # (the goal may rise here: ``Goal.lifted``)
        if (moved_on or goal.lifted != lifted) and hand_before is not None:
            # a new stage, or the goal rose: this step's approach is the progress towards it from where the hand
            # was (the old distance would pay the drop of a stage that ended by waiting, or charge the rise)
            memory.last_distance = hand_to_goal(dataclasses.replace(snap, hand=hand_before), goal)
        terms = reward_terms(snap, goal, self.config.reward, memory.last_distance, d, memory.last_displacement,
                             memory)
        memory.update(snap)
        memory.last_distance = d
        return d, terms

    # ------------------------------------------------------------ other commands
    def other_command(self, action: int | str, slot: int | str, obs: np.ndarray) -> "OtherCommand":
        """A command the robot was not given, followed alongside the one it was (hindsight learning): from now,
        ``other_step`` says what its observation and reward would have been.  Call right after ``set_command``
        (its displacements count from the same moment); ``obs`` is the observation of the command given."""
        a, s = self.vocab.action_index(action), self.vocab.slot_index(slot)
        goal, memory, snap = self._command_state(a, s)
        other = OtherCommand(a, s, goal, memory, np.array(obs, dtype=float))
        self._write_other(other, other.obs, snap)
        return other

    def other_step(self, other: "OtherCommand", obs: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """After a ``step`` whose observation is ``obs``: the other command's observation before the step, after
        it, and the step's reward for it; ``other`` moves on."""
        if self._last_step is None:
            raise ValueError("other_step follows a step of the command given; there was none since it was given")
        snap, hand_before = self._last_step
        _, terms = self._reward_terms(other.goal, other.memory, snap, hand_before)
        before, after = other.obs, np.array(obs, dtype=float)
        self._write_other(other, after, snap)
        other.obs = after
        return before, after, float(sum(terms.values()))

    def _write_other(self, other: "OtherCommand", obs: np.ndarray, snap: Snapshot) -> None:
        """Write the blocks of ``obs`` that tell the other command from the one given."""
        write_command_blocks(obs[self._slices["action"]], obs[self._slices["target"]], other.action_index,
                              self._target_block(one_hot(other.slot, self.vocab.n_slots)))
        write_goal_blocks(self._goal_block_views(obs), other.goal, other.goal.target, snap, self.config,
                          self.world.start_positions)

    def _goal_block_views(self, obs: np.ndarray) -> GoalViews:
        """The views of ``obs``'s blocks that follow a command's goal."""
        return GoalViews(*(self._block(obs, name) for name in ("offset", "stage", "stage_time", "stage_offset",
                                                                "target_motion", "obstacle")))

    def _block(self, obs: np.ndarray, name: str) -> np.ndarray | None:
        """The view of ``obs``'s block ``name``, or None if the observation has no such block."""
        return obs[self._slices[name]] if name in self._slices else None

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        return self.render_view(self.render_camera, *self.render_size)

    def close(self):
        if self._camera is not None:
            self._camera.close()
            self._camera = None

    # ------------------------------------------------------------------ commands
    def set_command(self, action: int | str, slot: int | str, target_code: np.ndarray | None = None) -> None:
        """Give a (new) command; displacements and contacts are counted from now."""
        self.action_index = self.vocab.action_index(action)
        governed = self.config.governed_actions
        self._governed = not governed or self.vocab.actions[self.action_index] in governed
        self.slot = self.vocab.slot_index(slot)
        n_slots = self.vocab.n_slots
        if target_code is None:
            target_code = one_hot(self.slot, n_slots)
        target_code = np.asarray(target_code, dtype=float)
        if target_code.shape != (n_slots,):
            raise ValueError(f"target_code must have {n_slots} values, got shape {target_code.shape}")
        self.target_code = target_code
        self._target_obs = self._target_block(target_code)
        self._write_command_obs()
        self.world.mark_start()
        self.goal, self.memory, _ = self._command_state(self.action_index, self.slot)
        w = self.world  # the object the code points at, whose offset the actor sees (observe_offset)
        seen_slot = int(np.argmax(target_code))
        self._seen_target = w.shapes.index(w.shape_in_slot(seen_slot))
        self._seen_goal = (self._command_state(self.action_index, seen_slot)[0]
                           if self._goal_views.stage_offset is not None and seen_slot != self.slot else None)
        self._last_step = None  # (snapshot, hand before) of the last step of this command (other_step)

    def _command_state(self, action_index: int, slot: int) -> tuple[Goal, EpisodeMemory, Snapshot]:
        """The goal (with its stages) and a fresh memory of the command (action, slot), from the world now, and
        the snapshot they were made from."""
        w = self.world
        shape = w.shape_in_slot(slot)
        target = w.shapes.index(shape)
        goal = Goal.make(self.vocab.actions[action_index], target, w.object_top(shape), w.start_positions[target],
                         self.config.reward, w.shoulder)
        memory = EpisodeMemory(len(w.shapes))
        snap = self.snapshot()
        if self.config.stages:
            task, r = get_task(goal.action), self.config.reward
            kinds, points = task.stages(goal, snap.hand, float(w.object_top(shape)[2]), w.start_positions[target], r)
            goal.stages = Stages(kinds, points, goal.point, r.stage_radius, r.stage_patience,
                                 r.stage_still, r.stage_still_steps, r.stage_still_after, r.stage_rise_height)
            goal.stages.advance(snap.hand, step=False)  # stages already reached
        memory.fallen_at_start = snap.fallen.copy()
        memory.last_distance = hand_to_goal(snap, goal)
        memory.last_displacement = snap.displacement.copy()
        return goal, memory, snap

    def sample_posture(self, rng: np.random.Generator, region: str = "box", max_tries: int = 20000) -> np.ndarray:
        """A random posture of ``region`` (``INIT_REGIONS``) with the arm clear of the table and the objects.

        "box": joint angles uniform in ``init_low_deg..init_high_deg``, the fingertip at least
        ``init_min_hand_height`` above the table.  "workspace": joint angles uniform over the joints' whole
        ranges, kept when the fingertip lies in ``workspace_low..workspace_high`` (x, y, height above the
        table).  "rest": a workspace posture with the fingertip at most ``rest_max_x`` in front of the body,
        nearer it than the objects.  Checked against the scene the world holds now;
        ``ValueError`` if no such posture is found.
        """
        if region not in INIT_REGIONS:
            raise ValueError(f"unknown posture region {region!r}; expected one of {', '.join(INIT_REGIONS)}")
        w = self.world
        low, high = (self._init_low, self._init_high) if region == "box" else (w.joint_low, w.joint_high)
        for _ in range(max_tries):
            q = rng.uniform(low, high)
            w.pose_arm(q)
            if self._in_region(w.hand_position(), region) and not w.arm_in_collision():
                return q
        raise ValueError(f"no posture of region {region!r} keeps the arm clear of everything ({max_tries} tries); "
                         f"check env.init_low_deg/init_high_deg, env.workspace_low/high and env.rest_max_x")

    def _in_region(self, hand: np.ndarray, region: str) -> bool:
        w, c = self.world, self.config
        height = hand[2] - w.table_height
        if region == "box":
            return height >= c.init_min_hand_height
        lo, hi = c.workspace_low, c.workspace_high
        if not (lo[0] <= hand[0] <= hi[0] and lo[1] <= hand[1] <= hi[1] and lo[2] <= height <= hi[2]):
            return False
        return region == "workspace" or self.in_rest_region(hand)

    def in_rest_region(self, hand: np.ndarray | None = None) -> bool:
        """Whether the fingertip is at most ``rest_max_x`` in front of the body (nearer it than the objects)."""
        hand = self.world.hand_position() if hand is None else hand
        return bool(hand[0] <= self.config.rest_max_x)

    # ------------------------------------------------------------------ reading
    def observe(self) -> np.ndarray:
        """The current observation (e.g. right after ``set_command``)."""
        return self._observe(self.snapshot())

    def snapshot(self) -> Snapshot:
        w = self.world
        positions = w.object_positions()
        arm, hand = w.contacts()
        displacement, fallen = w.displacements_and_fallen(positions)
        return Snapshot(
            hand=w.hand_position(),
            touch=w.touch(),
            arm_contacts=arm,
            hand_contacts=hand,
            displacement=displacement,
            positions=positions,
            fallen=fallen,
            arm_contacts_step=w.step_contacts,  # not a copy: the world makes a new array at each step, never
            # changing one it gave out
        )

    def is_success(self, snap: Snapshot | None = None) -> bool:
        return success(snap or self.snapshot(), self.memory, self.goal, self.config.reward)

    def judge(self, snap: Snapshot | None = None) -> Verdict:
        """The current command judged as at the end of its window, with the reason when it failed."""
        return judge(snap or self.snapshot(), self.memory, self.goal, self.config.reward, self.object_names())

    def object_names(self) -> tuple[str, ...]:
        """Each object (the world's ``shapes`` order) as the scene names it, e.g. "red ball"."""
        scene = self.world.scene
        colour = {shape: col for shape, col in zip(scene.shapes, scene.colors)}
        return tuple(f"{colour[shape]} {shape}" for shape in self.world.shapes)

    def _observe(self, snap: Snapshot) -> np.ndarray:
        self._obs_arm[:] = [clip(x, -1.0, 1.0) for x in self.world.scaled_arm_angles()]
        self._obs_touch[0] = snap.touch
        if self._obs_hand is not None:
            self._obs_hand[:] = np.clip((snap.hand - self._table_centre) / 0.25, -1.0, 1.0)
        write_goal_blocks(self._goal_views, self.goal, self._seen_target, snap, self.config, self.world.start_positions,
                          self._seen_goal)
        return self._obs.copy()  # the action and target blocks hold the command (_write_command_obs)

    def _write_command_obs(self) -> None:
        """Write the command's blocks of the observation (action one-hot, target), which steps do not change."""
        write_command_blocks(self._obs_action, self._obs_target, self.action_index, self._target_obs)

    def _target_block(self, code: np.ndarray) -> np.ndarray:
        """The target block for the target code ``code``: the code itself, or the table position it points at."""
        return code if self.config.target_input == "slot" else self._target_position(code)

    def _target_position(self, code: np.ndarray) -> np.ndarray:
        """The table position the target code points at: the slots' centres weighted by the code (its negative
        parts as 0), relative to the table's centre, in units of 25 cm, within [-1, 1]."""
        xy = self.world.slot_xy
        w = np.maximum(code, 0.0)
        total = float(w.sum())
        point = w @ xy / total if total > 0 else xy.mean(axis=0)
        return np.clip((point - xy.mean(axis=0)) / 0.25, -1.0, 1.0)

    def _info(self, snap: Snapshot, terms: dict[str, float], distance: float | None = None,
              succeeded: bool | None = None) -> dict[str, Any]:
        keys = _INFO_KEYS
        info = {keys.get(k) or keys.setdefault(k, "reward_" + k): v for k, v in terms.items()}
        info["is_success"] = self.is_success(snap) if succeeded is None else succeeded
        info["hand_to_goal"] = hand_to_goal(snap, self.goal) if distance is None else distance
        info["action"] = self.vocab.actions[self.action_index]
        info["slot"] = self.slot
        info["target_displacement"] = float(snap.displacement[self.goal.target])
        info["touch"] = snap.touch
        if self.goal.stages is not None:
            info["stage"] = self.goal.stages.name
        return info

    def render_view(self, camera: str, width: int, height: int) -> np.ndarray:
        from actionwords.world.camera import Camera

        if self._camera is None or self._camera.renderer.width != width or self._camera.renderer.height != height:
            self.close()
            self._camera = Camera(self.world.model, width=width, height=height)
        return self._camera.render(self.world.data, camera)
