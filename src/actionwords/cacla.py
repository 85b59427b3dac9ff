"""CACLA: the Continuous Actor Critic Learning Automaton (van Hasselt & Wiering 2007).

Two small MLPs with tanh hidden units read the same inputs, the paper's 11
s = [4 arm angles in [-1,1], touch, action one-hot (3 verbs), target slot one-hot (3)] and, with staged goals (the
env's default), the stage one-hot (5 more) and the fingertip relative to the stage's point (3 more):

- the actor  A(s) = tanh(W2 tanh(W1 s + b1) + b2)   (19-40-4; the paper's 11-40-4), the joint change in [-1, 1]^4
- the critic V(s) = w2 . tanh(U1 s + c1) + c2       (19-20-1; the paper's 11-20-1), the value of the state

(The action one-hot has one unit per verb of the run, ``world.actions``.)

At each step the robot executes a Gaussian exploration around the actor,
a = clip(A(s) + N(0, sigma^2 I), -1, 1), and observes r and s'.  Then::

    delta = r + gamma V(s') - V(s)                 (V(s') = 0 only if the episode terminated)
    critic:  theta_V <- theta_V + beta delta dV(s)/dtheta_V
    actor:   if delta > 0:  theta_A <- theta_A + alpha (a - A(s)) dA(s)/dtheta_A

CACLA+Var ("variance_scaled"): keep var <- (1 - beta_var) var + beta_var delta^2 and
make the actor update ceil(delta / sqrt(var)) times when delta > 0.

Centred ("centred", off by default): a third network of the critic's shape,
R(s), learns the TD error to expect at the state (the critic's Bellman
residual there, theta_R <- theta_R + beta (delta - R(s)) dR(s)/dtheta_R), and
the actor's rule reads delta - R(s) instead of delta, so that a state where
the critic is wrong does not make every explored action there look good.

The learners split by verb (``per_verb``, ``critic_per_verb``, ``verb_heads``) are in ``actionwords.verb_split``.

Nothing here knows the arm: the learner sees only its inputs and the reward.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import asdict, dataclass
from typing import Callable

import numpy as np

from actionwords.checks import is_real
from actionwords.fileio import write_npz
from actionwords.lexicon import N_ACTIONS, N_SCENES, N_SLOTS, one_hot
from actionwords.rollout import Switch, rollout


@dataclass
class CaclaConfig:
    actor_hidden: int = 40
    critic_hidden: int = 20
    actor_lr: float = 0.05  # alpha
    critic_lr: float = 0.05  # beta
    gamma: float = 0.7  # short horizon: the approach term already carries the direction
    sigma_start: float = 0.6  # exploration width (actions are in [-1, 1]) at the first episode
    sigma_end: float = 0.05  # ... decayed linearly to this at the last training episode
    lr_end_fraction: float = 0.1  # learning rates decay linearly to this fraction of their start value
    learn_applied_action: bool = True  # the actor moves towards the change the arm was sent (env info
    # "applied_action": joint limits applied), not the explored action, so an actor pressing a joint against its
    # limit is pulled back to what the arm can do; with variance_scaled, over 20 first-success seeds 0.911 against
    # 0.894 for the plain rule, push 0.818 against 0.767 (docs/action.md)
    variance_scaled: bool = True  # CACLA+Var (with learn_applied_action; alone, either was a tie)
    centred: bool = False  # the actor's rule reads delta less the TD error a third network expects at the state
    var_beta: float = 0.001
    init_scale: float = 0.3  # initial weights ~ U(-init_scale, init_scale)
    episodes_per_slot: int = 400  # training budget: commands per target slot (the paper's ~200; twice that with the
    # speed governor gained +0.018 over twenty seeds, docs/RESULTS.md)
    hindsight: int = 0  # hindsight commands: at each step the actor also learns, by CACLA's rule and the critic's
    # values, from what the step would have paid under this many other commands of the plan, drawn for each window
    # (0: off, the paper's rule); the critic learns from the command given only
    per_verb: bool = False  # one actor-critic of these sizes per verb (ActorPerVerb): the commanded verb's acts and
    # learns, the others wait; off: the paper's one actor for every verb
    critic_per_verb: bool = False  # one actor for every verb, one critic of critic_hidden units per verb
    # (CriticPerVerb): each verb's values are learned apart, the actor's movements are shared
    verb_heads: bool = False  # the actor's hidden layer shared by every verb, one output layer per verb (VerbHeads)
    heads_hide_verb: bool = False  # with verb_heads: the actor's shared layer does not read the action one-hot (the
    # verb chooses the output layer; the stage input still differs between the verbs' legs)
    action_shares: tuple[float, ...] = ()  # how a slot's episodes are split among the verbs of world.actions
    # (relative weights, one per verb, in their order); empty: equal (the run's config writes them out, all 1.0)

    def validate(self) -> None:
        if int(self.hindsight) != self.hindsight or self.hindsight < 0:
            raise ValueError(f"cacla.hindsight must be a whole number >= 0, got {self.hindsight!r}")
        for name in ("actor_hidden", "critic_hidden", "episodes_per_slot"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"cacla.{name} must be >= 1")
        for name in ("actor_lr", "critic_lr", "sigma_start", "sigma_end", "var_beta", "init_scale", "lr_end_fraction"):
            v = getattr(self, name)
            if not is_real(v) or v < 0:
                raise ValueError(f"cacla.{name} must be a finite number >= 0, got {v!r}")
        if not 0.0 <= self.gamma < 1.0:
            raise ValueError("cacla.gamma must be in [0, 1)")
        shares = tuple(self.action_shares)
        if shares and (not all(is_real(v) and v >= 0 for v in shares) or sum(shares) <= 0):
            raise ValueError(f"cacla.action_shares must be finite weights >= 0 with a positive sum, got {shares!r}")
        split = [k for k in ("per_verb", "critic_per_verb", "verb_heads") if getattr(self, k)]
        if len(split) > 1:
            raise ValueError(f"cacla.{split[0]} and cacla.{split[1]} are different ways to split the learner by "
                             "verb; choose one")
        if self.heads_hide_verb and not self.verb_heads:
            raise ValueError("cacla.heads_hide_verb needs cacla.verb_heads")
        if self.critic_per_verb and self.centred:
            raise ValueError("cacla.critic_per_verb does not go with cacla.centred")
        if not 0.0 < self.var_beta <= 1.0 and self.variance_scaled:
            raise ValueError("cacla.var_beta must be in (0, 1]")


#: config keys that no longer exist, with the value at which they did nothing (weights saved with them load)
RETIRED_KEYS = {"actor_error": "output", "critic_state": False, "noise_correlation": 0.0}
#: retired keys that did nothing, whatever their value, while the retired switch they belong to was off
RETIRED_WITH = {"preactivation_limit": "actor_error"}


def without_retired(values: dict) -> dict:
    """A CaclaConfig's settings without the retired keys; ``ValueError`` naming the first one that was in use
    (a switch of ``RETIRED_KEYS`` away from its inert value)."""
    for key, inert in RETIRED_KEYS.items():
        if values.get(key, inert) != inert:
            raise ValueError(f"cacla.{key} = {values[key]!r}, which no longer exists")
    return {k: v for k, v in values.items() if k not in RETIRED_KEYS and k not in RETIRED_WITH}


class MLP:
    """One hidden layer of tanh units; output tanh (bounded) or linear.

    y = g(W2 h + b2),  h = tanh(W1 x + b1);   ``step(x, err, lr)`` does one
    gradient step of 0.5 |target - y|^2 with err = target - y, i.e.
    W <- W + lr * err-backpropagated * inputs.
    """

    def __init__(self, n_in: int, n_hidden: int, n_out: int, rng: np.random.Generator,
                 bounded: bool, init_scale: float):
        self.W1 = rng.uniform(-init_scale, init_scale, (n_hidden, n_in))
        self.b1 = np.zeros(n_hidden)
        self.W2 = rng.uniform(-init_scale, init_scale, (n_out, n_hidden))
        self.b2 = np.zeros(n_out)
        self.bounded = bool(bounded)

    def hidden(self, x: np.ndarray) -> np.ndarray:
        """Hidden activations tanh(W1 x + b1); x may be (n_in,) or (N, n_in)."""
        return np.tanh(x @ self.W1.T + self.b1)

    def forward(self, x: np.ndarray) -> np.ndarray:
        z = self.hidden(x) @ self.W2.T + self.b2
        return np.tanh(z) if self.bounded else z

    def step(self, x: np.ndarray, err: np.ndarray, lr: float) -> None:
        """One online gradient step towards y + err at the single input x."""
        h = np.tanh(self.W1 @ x + self.b1)
        dz = err * (1.0 - np.tanh(self.W2 @ h + self.b2) ** 2) if self.bounded else err
        self._backward(x, h, dz, lr)

    def step_towards(self, x: np.ndarray, target: np.ndarray, lr: float) -> None:
        """``step(x, target - forward(x), lr)`` with one forward pass instead of two (``W1 @ x`` and
        ``x @ W1.T`` give the same bits for a single input, so the result is ``step``'s)."""
        h = np.tanh(self.W1 @ x + self.b1)
        z = self.W2 @ h + self.b2
        if self.bounded:
            y = np.tanh(z)
            dz = (target - y) * (1.0 - y ** 2)
        else:
            dz = target - z
        self._backward(x, h, dz, lr)

    def _backward(self, x: np.ndarray, h: np.ndarray, dz: np.ndarray, lr: float) -> None:
        dh = (self.W2.T @ dz) * (1.0 - h * h)
        # multiply.outer: np.outer's products without its Python wrapper (on these small arrays the wrapper costs
        # more than the products)
        self.W2 += lr * np.multiply.outer(dz, h)
        self.b2 += lr * dz
        self.W1 += lr * np.multiply.outer(dh, x)
        self.b1 += lr * dh

    def params(self) -> dict[str, np.ndarray]:
        return {"W1": self.W1, "b1": self.b1, "W2": self.W2, "b2": self.b2}


class CaclaAgent:
    """Actor and critic (the paper's 11-40-4 and 11-20-1) learning by CACLA."""

    def __init__(self, n_obs: int, n_act: int, config: CaclaConfig, rng: np.random.Generator):
        config.validate()
        self.config = config
        self.n_obs, self.n_act = int(n_obs), int(n_act)
        self.actor = MLP(n_obs, config.actor_hidden, n_act, rng, bounded=True, init_scale=config.init_scale)
        self.critic = MLP(n_obs, config.critic_hidden, 1, rng, bounded=False, init_scale=config.init_scale)
        self.residual = (MLP(n_obs, config.critic_hidden, 1, rng, bounded=False, init_scale=config.init_scale)
                         if config.centred else None)  # R(s), the TD error to expect at s
        self.var = 1.0
        self.sigma = config.sigma_start
        self.lr_scale = 1.0  # set by the training schedule

    # ------------------------------------------------------------------ acting
    def act(self, obs: np.ndarray) -> np.ndarray:
        """The greedy action A(s)."""
        return self.actor.forward(obs)

    def explore(self, obs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Gaussian exploration around A(s), clipped to the action box."""
        # np.clip's values by two ufuncs: its Python wrapper costs more than the clip on four values
        return np.minimum(np.maximum(self.actor.forward(obs) + self.sigma * rng.standard_normal(self.n_act), -1.0),
                          1.0)

    def hidden(self, obs: np.ndarray) -> np.ndarray:
        """AL-HID: the actor's 40 hidden activations."""
        return self.actor.hidden(obs)

    def value(self, obs: np.ndarray) -> float:
        return float(self.critic.forward(obs)[0])

    # ---------------------------------------------------------------- learning
    def schedule(self, frac: float) -> None:
        """Set exploration and learning rates for the point ``frac`` (0..1) of the training plan: both
        decay linearly, sigma from ``sigma_start`` to ``sigma_end``, the rates to ``lr_end_fraction``."""
        c = self.config
        self.sigma = c.sigma_start + (c.sigma_end - c.sigma_start) * frac
        self.lr_scale = 1.0 + (c.lr_end_fraction - 1.0) * frac

    def update(self, obs, action, reward: float, next_obs, terminated: bool) -> tuple[float, int]:
        """One CACLA step; returns (TD error, number of actor updates made)."""
        v = self.value(obs)
        delta = self.td_target(reward, next_obs, terminated) - v
        return delta, self.actor_update(obs, action, delta - self.learn_critic(obs, delta))

    def td_target(self, reward: float, next_obs, terminated: bool) -> float:
        """r + gamma V(s'), with V(s') = 0 after a terminal step."""
        return reward + (0.0 if terminated else self.config.gamma * self.value(next_obs))

    def learn_critic(self, obs, delta: float) -> float:
        """One TD step of the critic at ``obs`` for the TD error ``delta`` (centred: and one of R towards delta);
        returns the TD error R expected there before its step (0 without R), which the actor's rule takes off."""
        lr = self.config.critic_lr * self.lr_scale
        expected = 0.0 if self.residual is None else float(self.residual.forward(obs)[0])
        self.critic.step(obs, np.array([delta]), lr)
        if self.residual is not None:
            self.residual.step(obs, np.array([delta - expected]), lr)
        return expected

    def actor_update(self, obs, action, delta: float) -> int:
        """CACLA's actor rule for the TD error ``delta`` (CACLA+Var: ceil(delta / sqrt(var)) steps towards
        ``action``, only where delta > 0; then the running variance of delta); returns the steps made."""
        c = self.config
        n_updates = 0
        if delta > 0.0:
            if c.variance_scaled:
                n_updates = int(math.ceil(delta / math.sqrt(self.var)))
            else:
                n_updates = 1
            for _ in range(n_updates):
                self.actor_step(obs, action)
        if c.variance_scaled:
            self.var = (1.0 - c.var_beta) * self.var + c.var_beta * delta * delta
        return n_updates

    def hindsight_update(self, obs, action, reward: float, next_obs) -> int:
        """CACLA's actor rule for a command that was not given (``hindsight``): the TD error of the step under it,
        by the critic's values; the critic and the running variance are left as they are.  Returns the steps.

        For the command stream only, whose windows never terminate (V(s') is always bootstrapped), and without the
        centred rule's correction (a centred agent's R(s) is not read here)."""
        delta = reward + self.config.gamma * self.value(next_obs) - self.value(obs)
        if delta <= 0.0:
            return 0
        n = int(math.ceil(delta / math.sqrt(self.var))) if self.config.variance_scaled else 1
        for _ in range(n):
            self.actor_step(obs, action)
        return n

    def actor_step(self, obs, target) -> None:
        """One gradient step of the actor at ``obs`` towards ``target``, at the actor's scheduled rate."""
        self.actor.step_towards(obs, target, self.config.actor_lr * self.lr_scale)

    # -------------------------------------------------------------- save/load
    def _nets(self) -> list[tuple[str, MLP]]:
        return [("actor", self.actor), ("critic", self.critic)] + (
            [("residual", self.residual)] if self.residual is not None else [])

    def arrays(self, prefix: str = "") -> dict[str, np.ndarray]:
        """The weights (``actor_W1`` ... ``critic_b2``, with ``centred`` also ``residual_W1`` ...) and ``var``,
        each name after ``prefix``."""
        out = {f"{prefix}{name}_{k}": v for name, net in self._nets() for k, v in net.params().items()}
        out[f"{prefix}var"] = np.array(self.var)
        return out

    def set_arrays(self, data: dict, path: str | os.PathLike, prefix: str = "") -> None:
        """Read back what ``arrays(prefix)`` gave; ``ValueError`` naming ``path`` for a missing or misshapen one."""
        for net_name, net in self._nets():
            for k, v in net.params().items():
                copy_checked(v, data, f"{prefix}{net_name}_{k}", path)
        self.var = float(data.get(f"{prefix}var", 1.0))
        self.sigma = self.config.sigma_end

    def save(self, path: str | os.PathLike) -> None:
        """Actor and critic weights in one .npz (``arrays()``; ``config`` as JSON, ``shape``); atomic."""
        arrays = self.arrays()
        var = arrays.pop("var")  # last, as the weights of earlier versions have it
        write_npz(path, **arrays, config=np.array(json.dumps(asdict(self.config))),
                  shape=np.array([self.n_obs, self.n_act]), var=var)

    @classmethod
    def load(cls, path: str | os.PathLike) -> "CaclaAgent":
        return cls.from_weights(*read_weights(path), path)

    @classmethod
    def from_weights(cls, data: dict, cfg: CaclaConfig, n_obs: int, n_act: int,
                     path: str | os.PathLike) -> "CaclaAgent":
        """The learner of what ``read_weights(path)`` gave (``path`` names the file in errors)."""
        agent = cls(n_obs, n_act, cfg, np.random.default_rng(0))
        agent.set_arrays(data, path)
        return agent


def copy_checked(into: np.ndarray, data: dict, name: str, path) -> None:
    """``into[...] = data[name]``; ``ValueError`` naming ``path`` where it is missing or of another shape."""
    arr = data.get(name)
    if arr is None or arr.shape != into.shape:
        raise ValueError(f"action learner weights {os.fspath(path)!r}: {name} missing or of the wrong shape")
    into[...] = arr


def read_weights(path: str | os.PathLike) -> tuple[dict, CaclaConfig, int, int]:
    """An action learner's .npz: its arrays, config, and observation and action sizes; ``ValueError`` if unreadable."""
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
        cfg = CaclaConfig(**without_retired(json.loads(str(data["config"]))))  # older weights included
        n_obs, n_act = (int(v) for v in data["shape"])
    except Exception as exc:  # noqa: BLE001 - any failure to read is a corrupt file
        raise ValueError(f"cannot read action learner weights {os.fspath(path)!r}: {exc}") from None
    return data, cfg, n_obs, n_act


def run_episode(env, agent: CaclaAgent, options: dict, rng: np.random.Generator | None = None,
                learn: bool = False, seed: int | None = None,
                on_step: Callable[[np.ndarray, np.ndarray, dict], None] | None = None) -> dict:
    """One episode of the plain Gymnasium loop; explores and learns when ``learn`` (then ``rng`` drives
    exploration), greedy otherwise.

    It needs nothing but ``reset`` and ``step`` (and ``info["is_success"]``, ``info["hand_to_goal"]``), so
    the learner can be tested on toy problems and trained by the first-success protocol on any env.  The
    world's own rollout, with window-end judging, command changes and recording, is ``rollout.rollout``.
    Returns ``{"return", "success", "steps", "final_distance"}``.
    """
    obs, info = env.reset(seed=seed, options=options)
    total = 0.0
    steps = 0
    while True:
        a = agent.explore(obs, rng) if learn else agent.act(obs)
        next_obs, r, terminated, truncated, info = env.step(a)
        if learn:
            learned = info["applied_action"] if agent.config.learn_applied_action else a
            agent.update(obs, learned, r, next_obs, terminated)
        if on_step is not None:
            on_step(obs, a, info)
        total += r
        steps += 1
        obs = next_obs
        if terminated or truncated:
            break
    return {"return": total, "success": bool(info["is_success"]), "steps": steps,
            "final_distance": float(info["hand_to_goal"])}


# ---------------------------------------------------------------------------
# Training protocol and evaluation
# ---------------------------------------------------------------------------

#: a target-code function: (scene, action index, true slot) -> the values (one per slot) the actor sees
TargetCode = Callable[[object, int, int], np.ndarray]


def training_plan(episodes_per_slot: int, rng: np.random.Generator, n_scenes: int = N_SCENES,
                  combos: list[tuple[int, int]] | None = None,
                  shares: tuple[float, ...] | None = None, n_actions: int | None = None,
                  n_slots: int = N_SLOTS) -> list[tuple[int, int, int]]:
    """Episodes as (action, slot, scene index): ``episodes_per_slot / n_actions`` per (action, slot) pair.

    ``n_actions``: the number of verbs (default: one per share, else the paper's three).  With all
    ``n_actions x n_slots`` pairs that is ``episodes_per_slot`` x ``n_slots`` in all; ``combos``
    restricts the pairs (held-out experiments) and keeps the budget per pair, so
    an actor trained on fewer pairs is not trained longer on each.  The pairs are
    visited in shuffled rounds so every pair gets an equal share; scenes are
    drawn uniformly.

    ``shares`` (a weight per action) splits each slot's episodes unequally among
    the actions: pair (a, s) gets ``episodes_per_slot * shares[a] / sum(shares)``
    episodes (rounded by largest remainder, so a slot keeps ``episodes_per_slot``),
    spread evenly (jittered) over the whole plan.
    """
    if n_actions is None:
        n_actions = len(shares) if shares else N_ACTIONS
    if shares and len(shares) != n_actions:
        raise ValueError(f"training_plan: {len(shares)} shares for {n_actions} actions")
    combos = list(combos) if combos is not None else [(a, s) for a in range(n_actions) for s in range(n_slots)]
    if shares and len(set(float(w) for w in shares)) > 1:
        exact = int(episodes_per_slot) * np.asarray(shares, dtype=float) / float(np.sum(shares))
        counts = np.floor(exact).astype(int)  # per action, within each slot; largest remainders get the rest
        for a in np.argsort(-(exact - counts), kind="stable")[: int(episodes_per_slot) - int(counts.sum())]:
            counts[a] += 1
        keyed = []
        for a, s in combos:
            n = int(counts[a])
            keyed.extend(((i + rng.random()) / n, a, s) for i in range(n))
        keyed.sort()
        return [(a, s, int(rng.integers(n_scenes))) for _, a, s in keyed]
    total = int(episodes_per_slot) * len(combos) // n_actions
    plan: list[tuple[int, int, int]] = []
    while len(plan) < total:
        for k in rng.permutation(len(combos)):
            if len(plan) == total:
                break
            a, s = combos[k]
            plan.append((a, s, int(rng.integers(n_scenes))))
    return plan


def train(env, agent: CaclaAgent, plan: list[tuple[int, int, int]], scenes: list, rng: np.random.Generator,
          target_code: TargetCode | None = None, progress: Callable[[dict], None] | None = None,
          attend: bool = False) -> list[dict]:
    """Run CACLA over the plan; returns the learning curve (one record per episode).

    Exploration width decays linearly from ``sigma_start`` to ``sigma_end``, and
    the learning rates from their values to ``lr_end_fraction`` of them.
    """
    curve = []
    n = len(plan)
    pairs = {(a, s) for a, s, _ in plan}
    for ep, (a, s, si) in enumerate(plan):
        agent.schedule(ep / max(1, n - 1))
        options = {"action": a, "slot": s, "scene": scenes[si]}
        if target_code is not None:
            options["target_code"] = target_code(scenes[si], a, s)
        episode_seed = int(rng.integers(2**31))
        goal_slot = s
        if attend and target_code is not None:
            goal_slot = int(np.argmax(options["target_code"]))
            if (a, goal_slot) not in pairs:  # it points at a pair this actor must never see: the true slot instead
                goal_slot = s
                options["target_code"] = one_hot(s, len(options["target_code"]))
            options["slot"] = goal_slot
        res = run_episode(env, agent, options, rng=rng, learn=True, seed=episode_seed)
        rec = {"episode": ep, "action": a, "slot": s, "scene": si, "return": res["return"],
               "success": res["success"], "final_distance": res["final_distance"]}
        if goal_slot != s:
            rec["goal_slot"] = goal_slot
        curve.append(rec)
        if progress is not None:
            progress(rec)
    agent.sigma, agent.lr_scale = agent.config.sigma_end, agent.config.lr_end_fraction
    return curve


def evaluate(env, agent: CaclaAgent, episodes: list[tuple[int, int, int]], scenes: list, rng: np.random.Generator,
             target_code: TargetCode | None = None, switch: list[tuple[int, int]] | None = None,
             record: bool = False) -> list[dict]:
    """Greedy episodes from fresh random postures drawn by ``rng``.

    ``switch`` (one (new action, new slot) per episode) changes the command half
    way through; success is then judged against the new command.  With
    ``record`` each result carries the per-step observations, AL-HID and hand
    positions (for the namer and the trajectory plots).
    """
    results = []
    for i, (a, s, si) in enumerate(episodes):
        options = {"action": a, "slot": s, "scene": scenes[si]}
        if target_code is not None:
            options["target_code"] = target_code(scenes[si], a, s)
        env.reset(seed=int(rng.integers(2**31)), options=options)
        steps = env.config.episode_steps
        change = None
        if switch is not None:
            na, ns = switch[i]
            change = Switch(steps // 2, na, ns, target_code(scenes[si], na, ns) if target_code is not None else None)
        out = rollout(env, agent, steps, switch=change, switch_extends=False, record=record)
        res = {"action": a, "slot": s, "scene": si, "success": out["met_now"], "return": out["return"],
               "final_distance": out["final_distance"]}
        if switch is not None:
            res["new_action"], res["new_slot"] = switch[i]
        if record:
            res["obs"], res["al_hid"], res["hand"] = out["obs"], out["al_hid"], out["hand"]
        results.append(res)
    return results
