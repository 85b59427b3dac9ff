"""A trained run: its networks (``Model``), the folder they were loaded from (``Run``), old configs.

``load_run`` reads a finished run folder's config and weights; a missing or
corrupt file is a one-line ``ValueError``.  Configs written before a key
existed load with the value that reproduces that older run
(``LEGACY_DEFAULTS``).  ``run_info`` is what ``run.json`` keeps: what is not
deterministic about a run.
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from actionwords import dataset
from actionwords.cacla import RETIRED_KEYS as CACLA_RETIRED_KEYS, RETIRED_WITH as CACLA_RETIRED_WITH
from actionwords.verb_split import Learner, load_learner
from actionwords.config import Config, from_dict
from actionwords.experiment.folder import check_run_dir
from actionwords.jsonio import read_json
from actionwords.lexicon import Vocabulary
from actionwords.localizer import TargetLocalizer
from actionwords.namer import ActionNamer
from actionwords.world.env_config import N_JOINTS, action_block, obs_size

#: the actor's outputs: a change of each arm joint
N_JOINT_CHANGES = N_JOINTS


def other_activation(activation: str) -> str:
    return "tanh" if activation == "linear" else "linear"


@dataclass
class Model:
    """The trained networks of a run."""

    config: Config
    localizer: TargetLocalizer
    agent: Learner
    namers: dict[str, ActionNamer]  # activation -> namer; config.namer.activation is the main one
    agent_heldout: Learner | None = None

    @property
    def namer(self) -> ActionNamer:
        return self.namers[self.config.namer.activation]

    @property
    def vocab(self) -> Vocabulary:
        return self.config.vocabulary


@dataclass
class Run:
    path: Path
    model: Model
    metrics: dict

    @property
    def config(self) -> Config:
        return self.model.config


def run_info(out: Path) -> dict:
    """What is not deterministic (kept out of metrics.json): when, where, how long, which versions."""
    import mujoco

    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5,
                                cwd=Path(__file__).resolve().parent).stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        commit = None
    return {
        "run_dir": str(out),
        "finished": time.strftime("%Y-%m-%d %H:%M:%S"),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "mujoco": mujoco.__version__,
        "platform": platform.platform(),
        "git_commit": commit,
        "argv": sys.argv,
    }


#: keys added after run folders were first written, with the value that reproduces such an older run:
#: episodes that end at success, the pointing funnel and the attended goal, the actor learning the applied
#: action (variance_scaled was always written), and everything of the command-stream protocol
LEGACY_DEFAULTS = ((("env", "terminate_on_success"), False),
                   (("env", "reward", "point_cone"), 0.0),
                   (("experiment", "train_goal"), "word"),
                   (("cacla", "learn_applied_action"), False),
                   # runs from before the command-stream protocol
                   (("protocol",), {"name": "first_success"}),
                   (("env", "init_region"), "box"),
                   (("env", "reward", "push_outward"), False),
                   (("env", "reward", "hold_bonus"), 0.0),
                   (("env", "reward", "disturb_penalty"), 0.0),
                   (("env", "reward", "push_follow_max"), 0.0),
                   (("env", "reward", "touch_clearance"), 0.005),
                   (("experiment", "heldout_rotation"), False),
                   # runs from before staged goals: the paper's 11 inputs and single goals
                   (("env", "stages"), False),
                   # runs from before the stage offset: staged goals, 16 inputs
                   (("env", "observe_stage_offset"), False),
                   # a following touch goal (touch_goal_follows, measured uncapped before the cap existed)
                   (("env", "reward", "touch_follow_max"), 0.0),
                   # runs from before the speed governor existed: the arm at full speed; and from before it could
                   # be limited to some verbs: a governor on every verb
                   (("env", "max_hand_step"), 0.0),
                   (("env", "governed_actions"), ()))

#: keys that no longer exist, with the value at which they did nothing: an old run that had them so loads
RETIRED = {("env", "reward", "push_cone"): 0.0, ("env", "reward", "push_drive"): 0.0,
           ("protocol", "eval_chains"): 36,  # the chains' count follows experiment.eval_episodes_per_combo
           # measured and not adopted (docs/action.md, "On the command stream: what was tried")
           ("env", "reward", "push_path"): False,
           ("protocol", "train_box_fraction"): 0.0, ("env", "reward", "history_as_changes"): False,
           ("protocol", "train_end_when_held"): 0, ("env", "reward", "lift_weight"): 0.0,
           ("lift", "enabled"): False,
           ("env", "observe_target"): False, ("env", "observe_phase"): False, ("env", "action_exponent"): 1.0,
           ("env", "governor_radius"): 0.0, ("env", "reward", "w_effort"): 0.0, ("protocol", "train_near_share"): 0.0,
           ("env", "touch_input"): "binary", ("env", "reward", "approach_cap"): 0.0, ("env", "hold_gate"): False,
           ("env", "observe_last_action"): False,
           **{("cacla", k): v for k, v in CACLA_RETIRED_KEYS.items()}}

#: retired keys that did nothing, whatever their value, while the retired switch they belong to was off
RETIRED_WITH = {("env", "reward", k): ("env", "reward", "push_path")
                for k in ("push_approach_back", "push_slide", "push_approach_radius", "push_corridor",
                          "push_approach_cone")}
RETIRED_WITH.update({("cacla", k): ("cacla", switch) for k, switch in CACLA_RETIRED_WITH.items()})
RETIRED_WITH[("env", "reward", "lift_height")] = ("env", "reward", "lift_weight")
RETIRED_WITH[("protocol", "train_near_radius")] = ("protocol", "train_near_share")
RETIRED_WITH[("env", "touch_scale")] = ("env", "touch_input")
#: retired sections: the section goes when its switch (in ``RETIRED``) is off, whatever its other keys say
RETIRED_SECTIONS = {("lift",): ("lift", "enabled")}


def _node(values: dict, path: tuple[str, ...]):
    node = values
    for key in path[:-1]:
        node = node.get(key) if isinstance(node, dict) else None
    return node if isinstance(node, dict) and path[-1] in node else None


def _without_retired(values: dict) -> dict:
    """``values`` without the retired keys; ``ValueError`` naming the first switch that was in use (its
    dependent keys and sections go with it, whatever they say, once every switch is known to be off)."""
    for path, inert in RETIRED.items():
        node = _node(values, path)
        if node is not None and node[path[-1]] != inert:
            raise ValueError(f"this run used {'.'.join(path)} = {node[path[-1]]!r}, which no longer exists")
    for path in (*RETIRED_WITH, *RETIRED, *RETIRED_SECTIONS):
        node = _node(values, path)
        if node is not None:
            del node[path[-1]]
    return values


def _with_missing(values: dict, path: tuple[str, ...], old) -> dict:
    """``values`` with the key at ``path`` set to ``old`` where it is missing but its section is there."""
    head, *rest = path
    if not rest:
        return values if head in values else {**values, head: old}
    section = values.get(head)
    if not isinstance(section, dict):
        return values
    return {**values, head: _with_missing(section, tuple(rest), old)}


def with_legacy_defaults(values: dict) -> dict:
    """A run's config values with each ``LEGACY_DEFAULTS`` key it lacks set to the value it was made with."""
    for key, old in LEGACY_DEFAULTS:
        values = _with_missing(values, key, old)
    return values


def load_config_file(path: Path) -> Config:
    values = read_json(path, "run config")
    if not isinstance(values, dict):
        raise ValueError(f"run config {str(path)!r} is corrupt (not an object)")
    values = with_legacy_defaults(values)
    try:
        return from_dict(_without_retired(values))
    except ValueError as exc:
        raise ValueError(f"run config {str(path)!r} is invalid: {exc}") from None


def run_vocabulary(run_dir: str | os.PathLike) -> Vocabulary:
    """The words of a finished run (its config's ``world.actions``), read without its networks."""
    return load_config_file(check_run_dir(run_dir) / "config.json").vocabulary


def load_run(run_dir: str | os.PathLike) -> Run:
    """A finished run folder's config and networks; ``ValueError`` (one line) if missing or corrupt."""
    path = check_run_dir(run_dir)
    config = load_config_file(path / "config.json")
    vocab = config.vocabulary
    localizer = TargetLocalizer.load(path / "localizer.npz", n_in=dataset.input_size(vocab), n_out=vocab.n_slots)
    agent = _load_agent(path / "actor_critic.npz", config)
    namers = {config.namer.activation: ActionNamer.load(path / "namer.npz", vocab)}
    other = other_activation(config.namer.activation)
    if (path / f"namer_{other}.npz").exists():
        namers[other] = ActionNamer.load(path / f"namer_{other}.npz", vocab)
    n_in = localizer.config.hidden + config.cacla.actor_hidden
    for act, namer in namers.items():
        if namer.n_inputs != n_in:
            raise ValueError(f"{str(path)!r}: the {act} namer takes {namer.n_inputs} inputs, expected {n_in}")
        if namer.vocab != vocab:
            raise ValueError(f"{str(path)!r}: the {act} namer names the verbs {', '.join(namer.vocab.actions)}, "
                             f"the run's config world.actions {', '.join(vocab.actions)}")
    heldout = None
    if config.experiment.heldout:
        heldout = _load_agent(path / "actor_critic_heldout.npz", config)
    metrics = read_json(path / "metrics.json", "metrics file")
    if not isinstance(metrics, dict):
        raise ValueError(f"metrics file {str(path / 'metrics.json')!r} is corrupt")
    return Run(path, Model(config, localizer, agent, namers, heldout), metrics)


def _load_agent(path: Path, config: Config) -> Learner:
    """The action learner saved at ``path``, of the shape the run's config gives it; a learner split by verb must
    read the verb where the config's observation has it."""
    if not path.exists():
        raise ValueError(f"action learner weights {str(path)!r} are missing")
    agent = load_learner(path)
    n_obs = obs_size(config.env, config.vocabulary)
    if (agent.n_obs, agent.n_act) != (n_obs, N_JOINT_CHANGES):
        raise ValueError(f"{str(path)!r}: actor of shape {agent.n_obs}->{agent.n_act}, "
                         f"expected {n_obs}->{N_JOINT_CHANGES}")
    block = getattr(agent, "block", None)
    expected = action_block(config.env, config.vocabulary)
    if block is not None and (block.start, block.stop) != expected:
        raise ValueError(f"{str(path)!r}: reads the verb from inputs {block.start}..{block.stop}, "
                         f"the run's config puts it at {expected[0]}..{expected[1]}")
    return agent
