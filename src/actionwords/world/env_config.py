"""The environment's settings (``EnvConfig``, the ``env`` section of a run's config) and the layout of its
observation: which named blocks it holds, in what order, for a config and a world's verbs and slots
(``observation_blocks``).  The environment itself is ``world.env.ICubTableEnv``."""

from __future__ import annotations

from dataclasses import dataclass, field

from actionwords.checks import is_real
from actionwords.lexicon import DEFAULT_VOCABULARY, Vocabulary
from actionwords.rewards import RewardConfig
from actionwords.tasks import registered
from actionwords.tasks.base import STAGE_KINDS
from actionwords.world.kinematics import ARM_JOINTS

#: the arm's joints the actor moves: one action value, and one observed angle, each
N_JOINTS = len(ARM_JOINTS)
#: with ``observe_hand``: the fingertip's position relative to the table's centre, in units of 25 cm
HAND_BLOCK = ("hand", 3)
#: with ``stages``: the stage of the command's staged goal, one-hot (``STAGE_KINDS``)
STAGE_BLOCK = ("stage", len(STAGE_KINDS))
#: with ``observe_offset``: the fingertip's position relative to the centre, now, of the object the target code points
#: at (in the full model the localizer's answer), in units of 25 cm
TARGET_BLOCK = ("offset", 3)
#: with ``stages`` and ``observe_stage_time``: the steps spent in the current stage, as a share of its patience (at
#: most 1)
STAGE_TIME_BLOCK = ("stage_time", 1)
#: with ``stages`` and ``observe_stage_offset``: the fingertip's position relative to the current stage's point (in
#: the goal stage, the verb's goal point now), each coordinate as tanh(offset / scale), 3 values for each of the
#: ``stage_offset_scales``
STAGE_OFFSET = "stage_offset"
#: with ``observe_target_motion``: how far the object the target code points at has moved since the command came,
#: each coordinate as tanh(motion / target_motion_scale)
TARGET_MOTION_BLOCK = ("target_motion", 3)
#: with ``observe_obstacle``: the fingertip's position relative to the centre of the nearest object other than the
#: one the target code points at, each coordinate as tanh(offset / obstacle_scale)
OBSTACLE_BLOCK = ("obstacle", 3)


def observation_blocks(config: "EnvConfig", vocab: Vocabulary = DEFAULT_VOCABULARY) -> tuple[tuple[str, int], ...]:
    """The named blocks of the observation for ``config`` and the verbs of ``vocab``."""
    n_target = vocab.n_slots if config.target_input == "slot" else 2
    blocks = (("arm", N_JOINTS), ("touch", 1), ("action", vocab.n_actions), ("target", n_target))
    return (blocks + ((HAND_BLOCK,) if config.observe_hand else ()) + ((TARGET_BLOCK,) if config.observe_offset else ())
            + ((STAGE_BLOCK,) if config.stages else ())
            + ((STAGE_TIME_BLOCK,) if config.stages and config.observe_stage_time else ())
            + (((STAGE_OFFSET, 3 * len(config.stage_offset_scales)),) if config.stages and config.observe_stage_offset
               else ())
            + ((TARGET_MOTION_BLOCK,) if config.observe_target_motion else ())
            + ((OBSTACLE_BLOCK,) if config.observe_obstacle else ()))


def action_block(config: "EnvConfig", vocab: Vocabulary = DEFAULT_VOCABULARY) -> tuple[int, int]:
    """Where the action one-hot lies in the observation: (start, stop)."""
    start = 0
    for name, n in observation_blocks(config, vocab):
        if name == "action":
            return start, start + n
        start += n
    raise AssertionError("every observation has an action block")


def obs_size(config: "EnvConfig", vocab: Vocabulary = DEFAULT_VOCABULARY) -> int:
    return sum(n for _, n in observation_blocks(config, vocab))


#: how the actor sees the target (``EnvConfig.target_input``)
TARGET_INPUTS = ("slot", "position")
#: what the actor's outputs move (``EnvConfig.action_space``)
ACTION_SPACES = ("joints", "fingertip")
#: where a first posture may be drawn: the joint box, the whole workspace over the table, its rest region
INIT_REGIONS = ("box", "workspace", "rest")


@dataclass
class EnvConfig:
    episode_steps: int = 60
    frame_skip: int = 8  # physics steps (``timestep`` each) per control step: 40 ms
    timestep: float = 0.005  # seconds of one physics step (the scene file's 5 ms, a test holds them equal); a
    # control step lasts frame_skip x timestep, and the limits per step (max_joint_delta_deg, max_hand_step) are
    # per control step: change frame_skip with it to keep 40 ms
    sleep: bool = False  # MuJoCo's sleeping islands: an object at rest leaves the physics until something awake
    # touches it (or the world moves it), and its contacts with the table are skipped while it sleeps
    max_joint_delta_deg: float = 6.0  # largest joint change per step
    action_base: str = "position"  # "position" (the paper) or "target" (the previous joint targets)
    max_hand_step: float = 0.03  # a speed governor: a joint change that would move the fingertip farther than this
    # (m, to first order) in one step is scaled down, its direction kept (0: off, the paper's arm)
    governed_actions: tuple[str, ...] = ("point", "touch")  # ... while the command is one of these verbs (empty:
    # every verb); push and pull keep full speed, which a slide of 5 cm within a window needs
    action_space: str = "joints"  # what the actor's four outputs are: "joints", each arm joint's change, in units
    # of max_joint_delta_deg (the paper's); "fingertip", the fingertip's change along x, y and z, in units of
    # fingertip_step, and the elbow's swivel about the shoulder-fingertip line (the arm's one spare degree of
    # freedom) in units of max_joint_delta_deg, turned into joint changes through the fingertip's Jacobian
    fingertip_step: float = 0.03  # action_space "fingertip": the fingertip's change per step at an output of 1 (m)
    init_region: str = "workspace"  # where first postures come from: "workspace" or "box" (the joint box below)
    init_low_deg: tuple[float, ...] = (-70.0, 15.0, 0.0, 16.0)  # one angle per arm joint (ARM_JOINTS)
    init_high_deg: tuple[float, ...] = (-30.0, 50.0, 50.0, 60.0)
    # the box: a reaching arm, elbow 16-60 deg: the hand starts 9-14 cm beyond the objects, 12-28 cm above the table
    init_min_hand_height: float = 0.12  # box: initial fingertip at least this high above the table (m)
    workspace_low: tuple[float, float, float] = (0.05, -0.35, 0.03)  # workspace: the fingertip's x, y and height
    workspace_high: tuple[float, float, float] = (0.45, 0.15, 0.35)  # above the table (m), any joint angles
    rest_max_x: float = 0.17  # rest region: the fingertip at most this far in front of the body (world x, m);
    # the objects' centres are at x = 0.25 and their near faces at about 0.22, so the hand is nearer the body
    observe_hand: bool = False  # add the fingertip's position to the observation (3 more inputs than the paper's)
    observe_offset: bool = False  # add the fingertip's position relative to the centre, now, of the object the
    # target code points at (3 more)
    observe_stage_time: bool = False  # with stages: add the steps spent in the stage, as a share of its patience
    # (in the goal stage, which has no patience, it goes on to 1)
    observe_stage_offset: bool = True  # with stages: add the fingertip's position relative to the point of the
    # stage it is in (in the goal stage, the verb's goal point now), 3 more: where the fingertip is sent, for the
    # object the target code points at (without stages there is no stage, and no such input)
    stage_offset_scales: tuple[float, ...] = (0.1,)  # m: each coordinate of the stage offset is tanh(offset /
    # scale), for each of these scales (3 inputs each)
    observe_target_motion: bool = False  # add how far the object the target code points at has moved since the
    # command came (3 more): what a hand on a ball feels as it starts to roll, or a push as its target slides
    target_motion_scale: float = 0.02  # m: each coordinate of that motion is tanh(motion / scale)
    observe_obstacle: bool = False  # add the fingertip's position relative to the nearest object that is not the
    # target (3 more inputs): what the arm may knock on its way
    obstacle_scale: float = 0.05  # m: each coordinate of that position is tanh(offset / scale)
    stage_offset_shaped: bool = False  # in the goal stage the offset as the verb's distance sees it: through point's
    # and touch's funnel, which lifts the goal as the hand is farther from it horizontally (off: the goal point)
    stages: bool = True  # staged goals: each command's reward leads the fingertip through a few sub-goals on the
    # way to the verb's goal (rise, over the target, for push and pull behind and low behind it;
    # ``tasks.base.Stages``, ``reward.stage_*``), and the stage it is in is 5 more inputs (one-hot); off: the
    # paper's 11 inputs and its reward's single goal (configs/paper_inputs.toml, configs/first_success.toml)
    target_input: str = "slot"  # how the actor sees the target: "slot", one input per slot (the one-hot of the
    # true slot or of the localizer's answer: the paper's); "position", the centre of the slot the code picks, x and
    # y relative to the table's centre in units of 25 cm (a soft code weights the slots' centres): 2 inputs for
    # any table
    touch_threshold: float = 0.05  # newtons: the touch sensor reads 1 above this
    terminate_on_success: bool = False  # the episode ends (terminated) at the first step the command succeeds
    terminate_actions: tuple[str, ...] = ("point", "touch", "push")  # ... for these actions (verbs of registered
    # tasks; those the run does not have never occur)
    reward: RewardConfig = field(default_factory=RewardConfig)

    def validate(self) -> None:
        if self.episode_steps < 1:
            raise ValueError("env.episode_steps must be >= 1")
        if self.frame_skip < 1:
            raise ValueError("env.frame_skip must be >= 1")
        if not (is_real(self.timestep) and 1e-4 <= self.timestep <= 0.02):
            raise ValueError(f"env.timestep must be a time from 0.0001 to 0.02 (s), got {self.timestep!r}")
        if not isinstance(self.sleep, bool):
            raise ValueError(f"env.sleep must be true or false, got {self.sleep!r}")
        if not 0 < self.max_joint_delta_deg <= 45:
            raise ValueError("env.max_joint_delta_deg must be in (0, 45]")
        if not (is_real(self.max_hand_step) and self.max_hand_step >= 0):
            raise ValueError(f"env.max_hand_step must be a distance >= 0 (m), got {self.max_hand_step!r}")
        if isinstance(self.governed_actions, str) or not all(isinstance(v, str) for v in self.governed_actions):
            raise ValueError(f"env.governed_actions must be a list of verbs, got {self.governed_actions!r}")
        unknown = [v for v in self.governed_actions if v not in registered()]
        if unknown:  # (a registered verb this world lacks is never in force: the default names point and touch)
            raise ValueError(f"env.governed_actions: {', '.join(map(repr, unknown))} "
                             f"{'is not a verb' if len(unknown) == 1 else 'are not verbs'} of a registered task "
                             f"({', '.join(registered())})")
        if self.action_base not in ("position", "target"):
            raise ValueError("env.action_base must be 'position' or 'target'")
        if self.action_space not in ACTION_SPACES:
            raise ValueError(f"env.action_space must be one of {', '.join(ACTION_SPACES)}, got {self.action_space!r}")
        if not (is_real(self.fingertip_step) and self.fingertip_step > 0):
            raise ValueError(f"env.fingertip_step must be a distance > 0 (m), got {self.fingertip_step!r}")
        if self.target_input not in TARGET_INPUTS:
            raise ValueError(f"env.target_input must be one of {', '.join(TARGET_INPUTS)}, got {self.target_input!r}")
        if len(self.init_low_deg) != N_JOINTS or len(self.init_high_deg) != N_JOINTS:
            raise ValueError(f"env.init_low_deg and env.init_high_deg need {N_JOINTS} angles each, one per arm joint "
                             f"({', '.join(ARM_JOINTS)})")
        if any(lo > hi for lo, hi in zip(self.init_low_deg, self.init_high_deg)):
            raise ValueError("env.init_low_deg must be <= env.init_high_deg, joint by joint")
        if self.observe_stage_time and not self.stages:
            raise ValueError("env.observe_stage_time reads the stage the command is in: it needs env.stages = true")
        scales = self.stage_offset_scales
        if isinstance(scales, (str, bytes)) or not scales or not all(is_real(x) and x > 0 for x in scales):
            raise ValueError(f"env.stage_offset_scales must be a list of distances > 0 (m), got {scales!r}")
        if not (is_real(self.target_motion_scale) and self.target_motion_scale > 0):
            raise ValueError(f"env.target_motion_scale must be a distance > 0 (m), got {self.target_motion_scale!r}")
        if not (is_real(self.obstacle_scale) and self.obstacle_scale > 0):
            raise ValueError(f"env.obstacle_scale must be a distance > 0 (m), got {self.obstacle_scale!r}")
        if not set(self.terminate_actions) <= set(registered()):
            raise ValueError(f"env.terminate_actions must name some of the registered tasks, "
                             f"{', '.join(registered())}, got {list(self.terminate_actions)!r}")
        if self.init_region not in INIT_REGIONS:
            raise ValueError(f"env.init_region must be one of {', '.join(INIT_REGIONS)}, got {self.init_region!r}")
        if len(self.workspace_low) != 3 or len(self.workspace_high) != 3 or any(
                lo >= hi for lo, hi in zip(self.workspace_low, self.workspace_high)):
            raise ValueError("env.workspace_low and env.workspace_high need 3 values each, low < high")
        if not self.workspace_low[0] < self.rest_max_x <= self.workspace_high[0]:
            raise ValueError("env.rest_max_x must lie in env.workspace_low[0]..env.workspace_high[0]")
        if self.init_min_hand_height < 0 or self.touch_threshold < 0:
            raise ValueError("env.init_min_hand_height and env.touch_threshold must be >= 0")
        self.reward.validate()
