"""The lift skill: a second small actor, trained by reward alone, that raises the hand clear of the objects.

A command in a stream starts where the last one left the arm, and a touch or a push
leaves the hand among the objects.  From there the command's actor sweeps
sideways at the height of the objects' tops and knocks them (point succeeds 0.30
of the time from a fingertip less than 8 cm above the table, 0.97 from higher up).
With ``[lift] enabled``, a command whose fingertip starts below ``lift.height`` is
begun by the lift skill, a CACLA actor of the paper's size trained by its own
reward (``tasks.lift``: straight up, nothing touched, nothing moved), until the
fingertip is ``height`` above the table or ``max_steps`` have passed; the command's
actor then acts for the rest of the window.  The lift's steps are part of the
window, and whatever it moves counts against the command.  Handing over at a
height is the skill's goal test, as an option's termination condition; the
movements are learned.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from actionwords.cacla import CaclaAgent, CaclaConfig
from actionwords.checks import is_real
from actionwords.rollout import rollout


@dataclass
class LiftConfig:
    """The lift skill (off by default: the paper's one actor does everything)."""

    enabled: bool = False
    height: float = 0.08  # the fingertip at least this far above the table is clear of the objects (m)
    margin: float = 0.02  # the skill's goal lies this far above that height (m)
    max_steps: int = 20  # the skill hands over after this many steps even if not clear (and trains this long)
    actions: tuple[str, ...] = ("point", "touch", "push", "pull")  # the verbs whose commands the skill begins
    # (those the run does not have never occur)
    episodes: int = 600  # training: lifts from random low postures
    sigma_start: float = 0.6  # training: exploration width, decayed linearly ...
    sigma_end: float = 0.05  # ... to this

    def validate(self) -> None:
        for key in ("height", "margin", "sigma_start", "sigma_end"):
            v = getattr(self, key)
            if not is_real(v) or v < 0:
                raise ValueError(f"lift.{key} must be a finite number >= 0, got {v!r}")
        if isinstance(self.actions, str) or not all(isinstance(a, str) for a in self.actions):
            raise ValueError(f"lift.actions must be a list of verbs, got {self.actions!r}")
        for key in ("max_steps", "episodes"):
            if isinstance(getattr(self, key), bool) or getattr(self, key) < 1:
                raise ValueError(f"lift.{key} must be an integer >= 1, got {getattr(self, key)!r}")


@dataclass
class LiftSkill:
    """A trained lift actor and when it acts (``rollout`` reads it from the command actor's ``lift``)."""

    agent: CaclaAgent
    height: float
    margin: float
    max_steps: int
    actions: tuple[str, ...]

    def begins(self, env) -> bool:
        """Whether the skill begins the env's current command: the fingertip is low and the verb is one of its."""
        return env.vocab.actions[env.action_index] in self.actions and env.hand_height() < self.height


def low_posture(env, rng: np.random.Generator, height: float, max_tries: int = 200) -> np.ndarray:
    """A workspace posture (clear of everything) with the fingertip less than ``height`` above the table."""
    for _ in range(max_tries):
        q = env.sample_posture(rng, "workspace")
        if env.hand_height() < height:
            return q
    raise ValueError(f"no workspace posture has its fingertip below {height} m ({max_tries} tries)")


def train_lift(env, config: LiftConfig, cacla: CaclaConfig, scenes: list, rng: np.random.Generator,
               init_rng: np.random.Generator, progress: Callable[[dict], None] | None = None) -> LiftSkill:
    """CACLA on the lift task: ``config.episodes`` lifts of ``max_steps`` steps from random low postures,
    with random scenes and commands (the actor reads the command's inputs, which the lift does not need)."""
    n_obs = env.observation_space.shape[0]
    agent = CaclaAgent(n_obs, env.action_space.shape[0], cacla, init_rng)
    vocab = env.vocab
    for i in range(config.episodes):
        frac = i / max(1, config.episodes - 1)
        agent.schedule(frac)
        agent.sigma = config.sigma_start + (config.sigma_end - config.sigma_start) * frac
        scene = scenes[int(rng.integers(len(scenes)))]
        options = {"action": int(rng.integers(vocab.n_actions)), "slot": int(rng.integers(vocab.n_slots)),
                   "scene": scene}
        env.reset(seed=int(rng.integers(2**31)), options=options)
        options["arm"] = low_posture(env, rng, config.height)
        env.reset(seed=int(rng.integers(2**31)), options=options)
        env.start_lift(config.height, config.margin)
        res = rollout(env, agent, config.max_steps, rng=rng, learn=True)
        env.end_lift()
        if progress is not None:
            progress({"episode": i, "return": res["return"], "clear": env.hand_height() >= config.height})
    agent.sigma, agent.lr_scale = cacla.sigma_end, cacla.lr_end_fraction
    return LiftSkill(agent, config.height, config.margin, config.max_steps, tuple(config.actions))
