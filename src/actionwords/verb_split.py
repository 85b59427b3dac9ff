"""CACLA learners split by verb, each choosing by the observation's action one-hot (all off by default):

- ``per_verb``: one actor-critic of the configured sizes per verb (``ActorPerVerb``);
- ``critic_per_verb``: one critic per verb and the one actor (``CriticPerVerb``);
- ``verb_heads``: the actor's hidden layer shared and one output layer per verb (``VerbHeads``), with
  ``heads_hide_verb`` its shared layer blind to the verb.

``make_learner`` builds the learner a ``CaclaConfig`` asks for (the one ``CaclaAgent`` unless it is split), and
``load_learner`` reads any of them back.  Each offers what ``CaclaAgent`` offers to the rollouts, the training
loops and the run folders.
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict

import numpy as np

from actionwords.cacla import MLP, CaclaAgent, CaclaConfig, copy_checked, read_weights
from actionwords.fileio import write_npz


def _checked_block(action_block, n_obs: int, who: str) -> slice:
    start, stop = (int(v) for v in action_block)
    if not 0 <= start < stop <= int(n_obs):
        raise ValueError(f"{who}: action block {start}..{stop} outside the {n_obs} inputs")
    return slice(start, stop)


class _SplitByVerb:
    """What the learners split by verb share: the verb read from the observation's action block (``block``), and
    saving and loading their ``arrays()`` with ``config``, ``shape`` and that block in one .npz (atomic)."""

    block: slice

    def _verb(self, obs) -> int:
        """The index of the verb ``obs`` commands."""
        return int(np.argmax(obs[self.block]))

    def save(self, path: str | os.PathLike) -> None:
        write_npz(path, **self.arrays(), config=np.array(json.dumps(asdict(self.config))),
                  shape=np.array([self.n_obs, self.n_act]),
                  action_block=np.array([self.block.start, self.block.stop]))

    @classmethod
    def load(cls, path: str | os.PathLike):
        return cls.from_weights(*read_weights(path), path)

    @classmethod
    def from_weights(cls, data: dict, cfg: CaclaConfig, n_obs: int, n_act: int, path: str | os.PathLike):
        if "action_block" not in data:
            raise ValueError(f"action learner weights {os.fspath(path)!r}: action_block missing")
        agent = cls(n_obs, n_act, cfg, np.random.default_rng(0), tuple(int(v) for v in data["action_block"]))
        agent.set_arrays(data, path)
        return agent


class CriticPerVerb(_SplitByVerb, CaclaAgent):
    """CACLA with the one actor for every verb and one critic per verb (``cacla.critic_per_verb``), chosen by the
    observation's action one-hot: each verb's values, and so its TD errors, are learned apart, while what the
    actor learns of the arm is shared by the verbs (so a verb can still act at a slot it was never trained at)."""

    def __init__(self, n_obs: int, n_act: int, config: CaclaConfig, rng: np.random.Generator,
                 action_block: tuple[int, int]):
        self.block = _checked_block(action_block, n_obs, "CriticPerVerb")
        super().__init__(n_obs, n_act, config, rng)
        self.critics = [self.critic] + [
            MLP(n_obs, config.critic_hidden, 1, rng, bounded=False, init_scale=config.init_scale)
            for _ in range(self.block.stop - self.block.start - 1)]

    def _critic(self, obs) -> MLP:
        return self.critics[self._verb(obs)]

    def value(self, obs: np.ndarray) -> float:
        return float(self._critic(obs).forward(obs)[0])

    def learn_critic(self, obs, delta: float) -> float:
        self._critic(obs).step(obs, np.array([delta]), self.config.critic_lr * self.lr_scale)
        return 0.0

    def _nets(self) -> list[tuple[str, MLP]]:
        return [("actor", self.actor)] + [(f"critic{i}", c) for i, c in enumerate(self.critics)]


class VerbHeads(_SplitByVerb, CaclaAgent):
    """CACLA whose actor has one hidden layer for every verb and one output layer per verb (``cacla.verb_heads``),
    chosen by the observation's action one-hot: what the verbs' movements have in common (where the arm and the
    target are) is learned by all of them in the shared units, while each verb's joint changes are read out, and
    learned, apart.  The namer reads the shared hidden layer, AL-HID as in the paper.

    With ``heads_hide_verb`` the actor reads the observation with its action one-hot zeroed (the critic reads all
    of it): the shared units code a state alike under every verb but for what the other inputs carry of the verb
    (the stage, whose legs differ between the verbs), and the head tells the verbs apart.

    The head of the verb in force is swapped into the actor's MLP before each use, so its in-place gradient
    steps update that head (and the shared layer)."""

    def __init__(self, n_obs: int, n_act: int, config: CaclaConfig, rng: np.random.Generator,
                 action_block: tuple[int, int]):
        self.block = _checked_block(action_block, n_obs, "VerbHeads")
        super().__init__(n_obs, n_act, config, rng)
        c = config
        self.heads = [(self.actor.W2, self.actor.b2)] + [
            (rng.uniform(-c.init_scale, c.init_scale, self.actor.W2.shape), np.zeros_like(self.actor.b2))
            for _ in range(self.block.stop - self.block.start - 1)]

    def _use(self, obs) -> np.ndarray:
        """Swap in the head of the verb ``obs`` commands; returns what the actor reads of ``obs``."""
        self._select(self._verb(obs))
        if not self.config.heads_hide_verb:
            return obs
        seen = np.array(obs, dtype=float)
        seen[self.block] = 0.0
        return seen

    def _select(self, verb: int) -> None:
        self.actor.W2, self.actor.b2 = self.heads[verb]

    def act(self, obs: np.ndarray) -> np.ndarray:
        return super().act(self._use(obs))

    def explore(self, obs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        return super().explore(self._use(obs), rng)

    def hidden(self, obs: np.ndarray) -> np.ndarray:
        return super().hidden(self._use(obs))

    def actor_step(self, obs, target) -> None:
        super().actor_step(self._use(obs), target)

    def arrays(self, prefix: str = "") -> dict[str, np.ndarray]:
        """As ``CaclaAgent.arrays``, the actor's output layers as ``head{i}_W2``, ``head{i}_b2`` (one per verb)."""
        self._select(0)
        out = super().arrays(prefix)
        for i, (W2, b2) in enumerate(self.heads):
            out[f"{prefix}head{i}_W2"], out[f"{prefix}head{i}_b2"] = W2, b2
        del out[f"{prefix}actor_W2"], out[f"{prefix}actor_b2"]
        return out

    def set_arrays(self, data: dict, path: str | os.PathLike, prefix: str = "") -> None:
        self._select(0)
        for i, (W2, b2) in enumerate(self.heads):
            copy_checked(W2, data, f"{prefix}head{i}_W2", path)
            copy_checked(b2, data, f"{prefix}head{i}_b2", path)
        super().set_arrays({**data, f"{prefix}actor_W2": self.heads[0][0], f"{prefix}actor_b2": self.heads[0][1]},
                           path, prefix)


class ActorPerVerb(_SplitByVerb):
    """One CACLA actor-critic (the configured sizes, CACLA's rule) per verb, chosen by the observation's action
    one-hot (``cacla.per_verb``): the commanded verb's learner acts, and only it learns from the step, so what one
    verb learns cannot overwrite another's.  The namer reads the 40 hidden units of the actor in force.

    It offers what ``CaclaAgent`` offers to the rollouts, the training loops and the run folders; each method
    goes to the learner whose verb the observation it is given commands.  The learners are made one after
    another from ``rng``; the exploration and learning-rate schedule is the plan's, shared by all of them.
    """

    def __init__(self, n_obs: int, n_act: int, config: CaclaConfig, rng: np.random.Generator,
                 action_block: tuple[int, int]):
        block = _checked_block(action_block, n_obs, "ActorPerVerb")
        object.__setattr__(self, "agents", [CaclaAgent(n_obs, n_act, config, rng)
                                            for _ in range(block.stop - block.start)])
        self.block = block
        self.config, self.n_obs, self.n_act = config, int(n_obs), int(n_act)

    def agent(self, obs: np.ndarray) -> CaclaAgent:
        """The learner of the verb ``obs`` commands."""
        return self.agents[self._verb(obs)]

    def act(self, obs):
        return self.agent(obs).act(obs)

    def explore(self, obs, rng):
        return self.agent(obs).explore(obs, rng)

    def hidden(self, obs):
        return self.agent(obs).hidden(obs)

    def value(self, obs) -> float:
        return self.agent(obs).value(obs)

    def update(self, obs, action, reward, next_obs, terminated):
        return self.agent(obs).update(obs, action, reward, next_obs, terminated)

    def hindsight_update(self, obs, action, reward, next_obs):
        return self.agent(obs).hindsight_update(obs, action, reward, next_obs)

    def schedule(self, frac: float) -> None:
        for a in self.agents:
            a.schedule(frac)

    def __setattr__(self, name, value):
        if name in ("sigma", "lr_scale"):  # the schedule's end values, set by the training loops
            for a in self.agents:
                setattr(a, name, value)
        object.__setattr__(self, name, value)

    def arrays(self, prefix: str = "") -> dict[str, np.ndarray]:
        """Every learner's arrays, learner ``i`` (the i-th verb's) as ``verb{i}_actor_W1`` ..."""
        return {k: v for i, a in enumerate(self.agents) for k, v in a.arrays(f"{prefix}verb{i}_").items()}

    def set_arrays(self, data: dict, path: str | os.PathLike, prefix: str = "") -> None:
        for i, a in enumerate(self.agents):
            a.set_arrays(data, path, f"{prefix}verb{i}_")


#: what acts and learns: the one shared actor-critic (with one critic per verb or not), or one per verb
Learner = CaclaAgent | ActorPerVerb


def make_learner(n_obs: int, n_act: int, config: CaclaConfig, rng: np.random.Generator,
                 action_block: tuple[int, int]) -> Learner:
    """The learner ``config`` asks for: ``ActorPerVerb`` with ``per_verb``, ``CriticPerVerb`` with
    ``critic_per_verb``, ``VerbHeads`` with ``verb_heads``, else the one ``CaclaAgent`` (``action_block``:
    where the observation's action one-hot lies, start and stop)."""
    if config.per_verb:
        return ActorPerVerb(n_obs, n_act, config, rng, action_block)
    if config.critic_per_verb:
        return CriticPerVerb(n_obs, n_act, config, rng, action_block)
    if config.verb_heads:
        return VerbHeads(n_obs, n_act, config, rng, action_block)
    return CaclaAgent(n_obs, n_act, config, rng)


def load_learner(path: str | os.PathLike) -> Learner:
    """Weights saved by any of the learners, told apart by their config's ``per_verb``, ``critic_per_verb`` and
    ``verb_heads``."""
    data, cfg, n_obs, n_act = read_weights(path)  # read once
    kind = (ActorPerVerb if cfg.per_verb else CriticPerVerb if cfg.critic_per_verb
            else VerbHeads if cfg.verb_heads else CaclaAgent)
    return kind.from_weights(data, cfg, n_obs, n_act, path)
