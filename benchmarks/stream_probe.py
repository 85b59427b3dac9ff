"""A quick probe of the action learner alone under the command-stream protocol (the true target position).

Trains one CACLA actor on the default plan as a stream (``stream.train_stream``)
and measures it greedily as ``actionwords train`` does, without the localizer
and the namer: 36 chains of 5 commands, 45 first commands from the rest
region, 90 changed commands.  It answers "does this change help?" in about a
minute a seed, before a whole-model sweep decides; ``benchmarks/results/
stream-probes.jsonl`` holds the probes behind docs/action.md's table.

    python benchmarks/stream_probe.py --seed 0 env.reward.hold_bonus=2.0 cacla.gamma=0.9

Each ``KEY=VALUE`` (VALUE in JSON) overrides the default config.  Prints one JSON line.
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import json
import math
import sys
import time

import mujoco
import numpy as np


from actionwords import stream as S
from actionwords.analysis.stats import ALL_COMBOS
from actionwords.cacla import MLP, CaclaAgent, training_plan
from actionwords.config import Config, with_overrides
from actionwords.lexicon import all_scenes
from actionwords.rewards import hand_to_goal
from actionwords.seeding import component_rng
from actionwords.verb_split import make_learner
from actionwords.world.env import ICubTableEnv
from actionwords.world.env_config import action_block


class CriticReplay(CaclaAgent):
    """CACLA whose critic also learns from a replay buffer: after each online step, ``k`` TD(0) updates of V on
    transitions drawn uniformly from the last ``capacity`` (the actor learns online only, as in CACLA).  A probe
    of the critic's accuracy as the limit (docs/action.md), not an option of the package."""

    def __init__(self, n_obs, n_act, config, rng, k: int, capacity: int = 20000):
        super().__init__(n_obs, n_act, config, rng)
        self.k, self.capacity = int(k), int(capacity)
        self.buffer: list[tuple] = []
        self._replay_rng = np.random.default_rng(rng.integers(2**32))

    def remember(self, item: tuple) -> None:
        """Keep a transition: appended while the buffer has room, then in place of one drawn at random."""
        if len(self.buffer) < self.capacity:
            self.buffer.append(item)
        else:
            self.buffer[int(self._replay_rng.integers(self.capacity))] = item

    def update(self, obs, action, reward, next_obs, terminated):
        out = super().update(obs, action, reward, next_obs, terminated)
        self.remember((obs.copy(), float(reward), next_obs.copy(), bool(terminated)))
        for i in self._replay_rng.integers(len(self.buffer), size=self.k):
            o, r, o2, term = self.buffer[i]
            self.learn_critic(o, self.td_target(r, o2, term) - self.value(o))
        return out


class FullReplay(CriticReplay):
    """CACLA whose actor and critic both learn from a replay buffer (in the manner of neural fitted actor-critic,
    Zimmer et al. 2016): after each online step, ``k`` transitions drawn uniformly from the last ``capacity``,
    each giving a TD(0) step of V and, where its TD error under the current critic is positive, one actor step
    towards the change the arm was sent then.  A probe of sample efficiency as the limit (docs/action.md), not an
    option of the package."""

    def update(self, obs, action, reward, next_obs, terminated):
        out = CaclaAgent.update(self, obs, action, reward, next_obs, terminated)
        self.remember((obs.copy(), np.array(action, dtype=float), float(reward), next_obs.copy(), bool(terminated)))
        for i in self._replay_rng.integers(len(self.buffer), size=self.k):
            o, a, r, o2, term = self.buffer[i]
            delta = self.td_target(r, o2, term) - self.value(o)
            self.learn_critic(o, delta)
            if delta > 0.0:
                self.actor_step(o, a)
        return out


class WrappedAgent:
    """A probe agent around a ``CaclaAgent`` (``self.agent``) that the training schedule sets through it."""

    def schedule(self, frac):
        self.agent.schedule(frac)

    def __setattr__(self, name, value):
        if name in ("sigma", "lr_scale"):  # the schedule's end values, set by train_stream
            setattr(self.agent, name, value)
        else:
            object.__setattr__(self, name, value)


class ExternalMemory(WrappedAgent):
    """CACLA with an external memory (Peshkin, Meuleau & Kaelbling 1999): the actor has ``k`` more outputs, a
    register it writes each step and reads back as ``k`` more inputs at the next; the register is 0 when a command
    is given (``new_command``, hooked to the env's ``set_command``).  CACLA explores and learns the register's
    values as it does the joint changes, so what the actor keeps there is what the reward paid for, a phase of
    the movement if that pays.  The critic reads the register too.  A probe (docs/action.md), not an option of
    the package."""

    def __init__(self, n_obs, n_act, config, rng, k: int):
        self.k, self.n_joint = int(k), int(n_act)
        self.agent = CaclaAgent(n_obs + self.k, n_act + self.k, config, rng)
        self.config = config
        self.memory = np.zeros(self.k)
        self._x = self._written = None

    def new_command(self) -> None:
        self.memory = np.zeros(self.k)

    def _inputs(self, obs):
        return np.concatenate([obs, self.memory])

    def act(self, obs):
        out = self.agent.act(self._inputs(obs))
        self.memory = out[self.n_joint:].copy()
        return out[:self.n_joint]

    def explore(self, obs, rng):
        self._x = self._inputs(obs)
        out = self.agent.explore(self._x, rng)
        self._written = out[self.n_joint:].copy()
        return out[:self.n_joint]

    def hidden(self, obs):
        return self.agent.hidden(self._inputs(obs))

    def update(self, obs, action, reward, next_obs, terminated):
        x_next = np.concatenate([next_obs, self._written])
        out = self.agent.update(self._x, np.concatenate([action, self._written]), reward, x_next, terminated)
        self.memory = self._written
        return out


class RecurrentActor:
    """CACLA with a recurrent actor (an Elman network: its hidden units also read their own values of the step
    before, h_t = tanh(W1 x_t + U h_{t-1} + b1)), trained by CACLA's rule through time: where the TD error is
    positive, the output is moved towards the explored change by backpropagation through the last ``window``
    steps of the command.  The hidden state is 0 when a command is given (``new_command``), so the actor may keep a
    phase of the movement it learns to need.  The critic, of the configured size, reads the observation and the
    actor's hidden state before the step (what the actor's choice depends on).  CACLA+Var's number of steps and
    variance as in the package.  A probe (docs/action.md), not an option of the package."""

    def __init__(self, n_obs, n_act, config, rng, window: int = 8, recurrent_scale: float = 0.1):
        config.validate()
        self.config, self.window = config, int(window)
        H, s = config.actor_hidden, config.init_scale
        self.W1 = rng.uniform(-s, s, (H, n_obs))
        self.U = rng.uniform(-recurrent_scale, recurrent_scale, (H, H))
        self.b1 = np.zeros(H)
        self.W2 = rng.uniform(-s, s, (n_act, H))
        self.b2 = np.zeros(n_act)
        self.critic = MLP(n_obs + H, config.critic_hidden, 1, rng, bounded=False, init_scale=s)
        self.var, self.sigma, self.lr_scale = 1.0, config.sigma_start, 1.0
        self.new_command()

    def new_command(self) -> None:
        self.h = np.zeros(self.b1.size)
        self.inputs: list[np.ndarray] = []  # this command's inputs so far (the last ``window`` + 1 kept)
        self.starts: list[np.ndarray] = []  # ... and the hidden state each of them met

    def _step(self, x, h_prev):
        h = np.tanh(self.W1 @ x + self.U @ h_prev + self.b1)
        return h, np.tanh(self.W2 @ h + self.b2)

    def act(self, obs):
        self.inputs.append(obs.copy())
        self.starts.append(self.h)
        del self.inputs[:-self.window - 1], self.starts[:-self.window - 1]
        self.h, y = self._step(obs, self.h)
        return y

    def explore(self, obs, rng):
        y = self.act(obs)
        return np.clip(y + self.sigma * rng.standard_normal(y.size), -1.0, 1.0)

    def hidden(self, obs):
        return self._step(obs, self.h)[0]

    schedule = CaclaAgent.schedule  # exploration and learning rates decayed as the package's agent decays them

    def _towards(self, action, lr):
        """One step of 0.5 |action - y_t|^2 by backpropagation through the kept steps (from the hidden state the
        first of them met)."""
        xs = self.inputs[-self.window:]
        hs = [self.starts[-len(xs)]]
        for x in xs:
            hs.append(self._step(x, hs[-1])[0])
        y = np.tanh(self.W2 @ hs[-1] + self.b2)
        dz = (action - y) * (1.0 - y * y)
        gW2, gb2 = np.outer(dz, hs[-1]), dz
        gW1, gU, gb1 = np.zeros_like(self.W1), np.zeros_like(self.U), np.zeros_like(self.b1)
        dh = (self.W2.T @ dz) * (1.0 - hs[-1] ** 2)
        for j in range(len(xs) - 1, -1, -1):
            gW1 += np.outer(dh, xs[j])
            gU += np.outer(dh, hs[j])
            gb1 += dh
            dh = (self.U.T @ dh) * (1.0 - hs[j] ** 2)
        for param, g in ((self.W2, gW2), (self.b2, gb2), (self.W1, gW1), (self.U, gU), (self.b1, gb1)):
            param += lr * g

    def update(self, obs, action, reward, next_obs, terminated):
        c = self.config
        before = self.starts[-1]  # the hidden state the step's input met
        state = np.concatenate([obs, before])
        v = float(self.critic.forward(state)[0])
        v_next = 0.0 if terminated else float(self.critic.forward(np.concatenate([next_obs, self.h]))[0])
        delta = reward + c.gamma * v_next - v
        self.critic.step(state, np.array([delta]), c.critic_lr * self.lr_scale)
        n = 0
        if delta > 0.0:
            n = int(math.ceil(delta / math.sqrt(self.var))) if c.variance_scaled else 1
            for _ in range(n):
                self._towards(np.asarray(action, dtype=float), c.actor_lr * self.lr_scale)
        if c.variance_scaled:
            self.var = (1.0 - c.var_beta) * self.var + c.var_beta * delta * delta
        # the hidden state after the step, with the weights just learned, for the next input
        self.h = self._step(obs, before)[0]
        return delta, n


def hook_new_command(env, agent) -> None:
    """Call ``agent.new_command()`` whenever ``env`` is given a command (at a reset and at a change)."""
    set_command = env.set_command

    def hooked(*args, **kwargs):
        set_command(*args, **kwargs)
        agent.new_command()

    env.set_command = hooked


class CriticTraces(CaclaAgent):
    """CACLA whose critic learns by TD(lambda) with accumulating eligibility traces over all its weights; the
    actor's rule is CACLA's, on the same one-step TD error.  The traces are cleared wherever the stream jumps (a
    new command, a restart: the observation is not the last step's next one).  A probe (docs/action.md), not an
    option of the package."""

    def __init__(self, n_obs, n_act, config, rng, lam: float):
        super().__init__(n_obs, n_act, config, rng)
        self.lam = float(lam)
        self.traces = {k: np.zeros_like(v) for k, v in self.critic.params().items()}
        self._last_next = None

    def update(self, obs, action, reward, next_obs, terminated):
        c, net = self.config, self.critic
        if self._last_next is None or not np.array_equal(obs, self._last_next):
            for e in self.traces.values():
                e[...] = 0.0
        h = np.tanh(net.W1 @ obs + net.b1)
        v = float((net.W2 @ h + net.b2)[0])
        v_next = 0.0 if terminated else self.value(next_obs)
        delta = reward + c.gamma * v_next - v
        dh = net.W2[0] * (1.0 - h * h)  # dV/d(hidden pre-activation)
        grads = {"W2": h[None, :], "b2": np.ones(1), "W1": np.outer(dh, obs), "b1": dh}
        lr = c.critic_lr * self.lr_scale
        for k, param in net.params().items():
            e = self.traces[k]
            e *= c.gamma * self.lam
            e += grads[k]
            param += lr * delta * e
        self._last_next = None if terminated else next_obs.copy()
        return delta, self.actor_update(obs, action, delta)


class NStepCacla(CaclaAgent):
    """CACLA whose TD error is an n-step one, for the actor and the critic alike: the step at time t learns,
    ``n`` steps later, from delta_t = r_t + gamma r_(t+1) + ... + gamma^(n-1) r_(t+n-1) + gamma^n V(s_(t+n)) - V(s_t),
    with the critic of that time.  The error of V at the next state, which drives CACLA's one-step rule wherever the
    critic is wrong, then enters only as gamma^n of it.  Where the stream jumps (a new command, a restart: the
    observation is not the last step's next one) the steps still waiting learn from the returns they have,
    bootstrapped at the last next state.  A probe (docs/action.md), not an option of the package."""

    def __init__(self, n_obs, n_act, config, rng, n: int):
        super().__init__(n_obs, n_act, config, rng)
        self.n = int(n)
        self.pending: list[tuple[np.ndarray, np.ndarray, float]] = []
        self._last_next = None

    def _learn_first(self, v_end: float) -> tuple[float, int]:
        """The oldest waiting step learns from its return up to now, bootstrapped with ``v_end``."""
        c = self.config
        ret = v_end
        for _, _, r in reversed(self.pending):
            ret = r + c.gamma * ret
        o, a, _ = self.pending.pop(0)
        delta = ret - self.value(o)
        self.learn_critic(o, delta)
        return delta, self.actor_update(o, a, delta)

    def flush(self, v_end: float) -> None:
        while self.pending:
            self._learn_first(v_end)

    def update(self, obs, action, reward, next_obs, terminated):
        if self._last_next is not None and not np.array_equal(obs, self._last_next):
            self.flush(self.value(self._last_next))
        self.pending.append((obs.copy(), np.array(action, dtype=float), float(reward)))
        if terminated:
            self.flush(0.0)
            self._last_next = None
            return 0.0, 0
        self._last_next = next_obs.copy()
        if len(self.pending) >= self.n:
            return self._learn_first(self.value(next_obs))
        return 0.0, 0


class ThresholdCacla(CaclaAgent):
    """CACLA+Var whose actor learns only where the TD error stands out from its own spread: delta > k sqrt(var)
    instead of delta > 0 (then ceil(delta / sqrt(var)) steps, as CACLA+Var makes them).  Where the critic cannot
    tell an explored action from the actor's own, the sign of delta is a coin, and every step towards a coin's
    choice moves the actor at random; a threshold keeps the steps the critic is surest of.  A probe
    (docs/action.md), not an option of the package."""

    def __init__(self, n_obs, n_act, config, rng, k: float):
        super().__init__(n_obs, n_act, config, rng)
        self.k = float(k)

    def actor_update(self, obs, action, delta: float) -> int:
        # below the threshold CACLA+Var's rule sees a delta that makes no step and tracks the same variance
        return super().actor_update(obs, action, delta if delta > self.k * math.sqrt(self.var) else -abs(delta))


class CentredCacla(CaclaAgent):
    """CACLA+Var with ``cacla.centred`` on (the actor's rule reads delta less the TD error a third network of the
    critic's shape expects at the state), for the probes' ``--centred``."""

    def __init__(self, n_obs, n_act, config, rng, on: bool):
        super().__init__(n_obs, n_act, dataclasses.replace(config, centred=True), rng)


class CoinCacla(CaclaAgent):
    """A control, not a learner: CACLA+Var whose actor steps towards the explored action where a coin says so,
    whatever the action earned, as often as delta > 0 (the coin's odds are the running share of steps with
    delta > 0, ``positive_share``, at CACLA+Var's rate ``var_beta``), ceil(|delta| / sqrt(var)) steps each time.
    How far the actor drifts from what it knows when its steps carry no information (docs/action.md)."""

    def __init__(self, n_obs, n_act, config, rng, on: bool):
        super().__init__(n_obs, n_act, config, rng)
        self._coin = np.random.default_rng(rng.integers(2**32))
        self.positive_share = 0.5

    def actor_update(self, obs, action, delta: float) -> int:
        b = self.config.var_beta
        self.positive_share = (1.0 - b) * self.positive_share + b * float(delta > 0.0)
        heads = self._coin.random() < self.positive_share
        return super().actor_update(obs, action, abs(delta) if heads else -abs(delta))


class SuccessImitation(CaclaAgent):
    """CACLA that also imitates its own successes: the (state, change sent) pairs of every training window judged
    a success at its end are kept (the last ``capacity``), and after each CACLA step the actor makes ``k``
    supervised steps, at the actor's rate, towards the change of a pair drawn from them (self-imitation, in the
    manner of Oh et al. 2018, with the window's verdict in place of a return above the critic's value).  What the
    actor once did well is so pulled back towards, whatever the TD errors since.  ``window_done`` is told each
    training window's verdict (``train_agent`` hooks it to the stream's rollouts).  A probe (docs/action.md), not
    an option of the package."""

    def __init__(self, n_obs, n_act, config, rng, k: int, capacity: int = 20000):
        super().__init__(n_obs, n_act, config, rng)
        self.k, self.capacity = int(k), int(capacity)
        self.window: list[tuple[np.ndarray, np.ndarray]] = []
        self.buffer: list[tuple[np.ndarray, np.ndarray]] = []
        self._next = 0  # where the next pair goes once the buffer is full (oldest first)
        self._draw = np.random.default_rng(rng.integers(2**32))

    def new_command(self) -> None:
        """A command is given (hooked to the env's ``set_command``): the steps so far belong to a command that is
        not the one the window will be judged on (a changed command), or to none (a new window)."""
        self.window = []

    def window_done(self, success: bool) -> None:
        if success:
            for item in self.window:
                if len(self.buffer) < self.capacity:
                    self.buffer.append(item)
                else:
                    self.buffer[self._next] = item
                    self._next = (self._next + 1) % self.capacity
        self.window = []

    def kept_change(self, obs, action) -> np.ndarray:
        """The change kept for ``obs`` should its window succeed: the one sent."""
        return np.array(action, dtype=float)

    def update(self, obs, action, reward, next_obs, terminated):
        kept = self.kept_change(obs, action)  # before this step's learning
        out = super().update(obs, action, reward, next_obs, terminated)
        self.window.append((obs.copy(), kept))
        if self.buffer:
            for i in self._draw.integers(len(self.buffer), size=self.k):
                self.actor_step(*self.buffer[i])
        return out


class GreedySuccessImitation(SuccessImitation):
    """``SuccessImitation`` that keeps, for each state of a successful window, the actor's own greedy change there
    (before that step's learning) instead of the explored one: the actor is pulled back towards what it did, noise
    left out, where a window succeeded, a memory of its good behaviour rather than of its lucky noise.  A probe
    (docs/action.md), not an option of the package."""

    def kept_change(self, obs, action) -> np.ndarray:
        return self.actor.forward(obs)


class BatchCacla(CaclaAgent):
    """CACLA's rule fitted on batches instead of applied step by step (in the manner of advantage-weighted
    regression, Peng et al. 2019, with CACLA's 0/1 weights).  The actor and critic stay fixed while ``n`` steps are
    gathered; then

    - each step's advantage is the GAE(lambda) sum of the TD errors that follow it on its stretch of the stream
      under that critic, A_t = delta_t + gamma lambda A_(t+1), cut where the stream jumps (a new command, a
      restart: the observation is not the last step's next one), bootstrapped there and at the batch's end;
    - the critic is fitted to the lambda-returns A_t + V(s_t), ``epochs`` passes in shuffled order at the
      critic's rate;
    - the actor is fitted, ``epochs`` passes in shuffled order at the actor's rate, towards the change sent where
      A_t > 0 (CACLA's rule) and towards its own output before this fit where A_t <= 0, so a state with no better
      change found keeps what the actor does there, however the other states' steps move the shared weights.

    Online CACLA steps towards every explored change whose TD error is positive, one state after another along a
    stream; noisy steps add up as a random walk of the weights (docs/action.md, "Why CACLA lets go of it").  In
    a fitted batch the steps towards noise at neighbouring states average out, and the anchored states hold the
    rest of the behaviour where it was.  The steps of a last batch left unfilled at the plan's end are not learned
    from.  A probe (docs/action.md), not an option of the package."""

    lam = 0.8
    epochs = 4

    def __init__(self, n_obs, n_act, config, rng, n: int):
        super().__init__(n_obs, n_act, config, rng)
        self.n = int(n)
        self.steps: list[tuple[np.ndarray, np.ndarray, float, np.ndarray, bool]] = []
        self._order = np.random.default_rng(rng.integers(2**32))
        self.fits: list[dict] = []  # per fit: the share of steps with A > 0, the actor's mean |output| before it

    def update(self, obs, action, reward, next_obs, terminated):
        self.steps.append((obs.copy(), np.array(action, dtype=float), float(reward), next_obs.copy(), bool(terminated)))
        if len(self.steps) >= self.n:
            self.fit()
        return 0.0, 0

    def advantages(self) -> tuple[np.ndarray, np.ndarray]:
        """(A_t, lambda-return_t) of the gathered steps under the current critic."""
        c = self.config
        obs = np.array([s[0] for s in self.steps])
        nxt = np.array([s[3] for s in self.steps])
        r = np.array([s[2] for s in self.steps])
        done = np.array([s[4] for s in self.steps])
        v = self.critic.forward(obs)[:, 0]
        v_next = np.where(done, 0.0, self.critic.forward(nxt)[:, 0])
        delta = r + c.gamma * v_next - v
        adv = np.zeros(len(r))
        carry = 0.0
        for t in range(len(r) - 1, -1, -1):
            continues = t + 1 < len(r) and not done[t] and np.array_equal(nxt[t], obs[t + 1])
            carry = delta[t] + (c.gamma * self.lam * carry if continues else 0.0)
            adv[t] = carry
        return adv, adv + v

    def fit(self) -> None:
        c = self.config
        adv, ret = self.advantages()
        obs = [s[0] for s in self.steps]
        targets = [s[1] if a > 0.0 else self.actor.forward(o) for s, a, o in zip(self.steps, adv, obs)]
        self.fits.append({"positive": round(float(np.mean(adv > 0.0)), 3),
                          "mean_abs_output": round(float(np.mean(np.abs(self.actor.forward(np.array(obs))))), 3)})
        for _ in range(self.epochs):
            for i in self._order.permutation(len(obs)):
                self.critic.step(obs[i], np.array([ret[i] - self.critic.forward(obs[i])[0]]),
                                 c.critic_lr * self.lr_scale)
        for _ in range(self.epochs):
            for i in self._order.permutation(len(obs)):
                self.actor_step(obs[i], targets[i])
        self.steps = []


class GreedyCriticCacla(CaclaAgent):
    """CACLA+Var that explores at a share ``p`` of its steps only, acting greedily (A(s), no noise) at the others,
    and whose critic learns from the greedy steps alone.  V is then the value of the actor's own greedy behaviour
    (the one evaluated), not of the actor exploring, and the TD error of an exploring step,
    r + gamma V(s') - V(s), is the advantage of one explored change followed by the greedy actor: the yardstick
    of ``advantage_probe.py``.  A critic of the exploring actor, as CACLA's own is, values a state by the noise
    that follows it too, so near the objects, where noise knocks and drags them, every state looks bad and every
    change that keeps away looks good (as SARSA walks far from the cliff that Q-learning walks along).  The
    actor's rule is CACLA+Var's at every step (at a greedy one the change sent differs from A(s) only at a joint
    limit).  A probe (docs/action.md), not an option of the package."""

    def __init__(self, n_obs, n_act, config, rng, p: float):
        super().__init__(n_obs, n_act, config, rng)
        self.p = float(p)
        self.explored = False

    def explore(self, obs, rng):
        self.explored = bool(rng.random() < self.p)
        return super().explore(obs, rng) if self.explored else self.act(obs)

    def update(self, obs, action, reward, next_obs, terminated):
        delta = self.td_target(reward, next_obs, terminated) - self.value(obs)
        if not self.explored:
            self.learn_critic(obs, delta)
        return delta, self.actor_update(obs, action, delta)


class OneJointCacla(CaclaAgent):
    """CACLA+Var whose exploration moves one joint at a time: at each step the noise, N(0, sigma^2) as CACLA's, is
    added to one joint drawn at random, the others take the actor's own change.  CACLA's rule moves the actor
    the whole way towards the change explored wherever the TD error is positive, so a step towards a change
    explored on all four joints carries the noise of all four, of which only part made it better; with one joint
    explored, a step moves the actor's output mostly along the joint tried (the hidden units are shared, so the
    others move a little too).  A probe (docs/action.md), not an option of the package."""

    def __init__(self, n_obs, n_act, config, rng, on: bool):
        super().__init__(n_obs, n_act, config, rng)

    def explore(self, obs, rng):
        a = self.actor.forward(obs)
        j = int(rng.integers(self.n_act))
        a[j] = min(1.0, max(-1.0, a[j] + self.sigma * rng.standard_normal()))
        return a


class AveragedCacla(CaclaAgent):
    """CACLA+Var whose greedy actor is a running average of the learning actor's weights (Polyak-Ruppert
    averaging): after every update each weight of ``average`` moves a share ``tau`` of the way to the actor's,
    an exponential average over about 1 / tau steps.  Training explores around the learning actor as CACLA's own
    does; ``act`` and ``hidden`` (the evaluation, the greedy behaviour) read the average.  An online step towards
    an explored change that was right six times in ten moves the actor's output at random as much as it moves
    it on; where the final policy jitters about a good one, the average is nearer it.  A probe (docs/action.md),
    not an option of the package."""

    def __init__(self, n_obs, n_act, config, rng, tau: float):
        super().__init__(n_obs, n_act, config, rng)
        self.tau = float(tau)
        self.average = None  # the actor's copy at the first update (so a network written into it first counts)

    def act(self, obs):
        return (self.actor if self.average is None else self.average).forward(obs)

    def hidden(self, obs):
        return (self.actor if self.average is None else self.average).hidden(obs)

    def update(self, obs, action, reward, next_obs, terminated):
        if self.average is None:
            self.average = copy.deepcopy(self.actor)
        out = super().update(obs, action, reward, next_obs, terminated)
        live, avg = self.actor.params(), self.average.params()
        for k, w in avg.items():
            w += self.tau * (live[k] - w)
        return out


class ScaledRewardCacla(CaclaAgent):
    """CACLA+Var learning from the reward times ``scale``.  The critic's output is linear, so a scaled reward scales
    its targets and its output layer's steps alike, but the steps backpropagated into its tanh hidden layer grow with
    the TD error's size: at the stream's rewards (a step's terms reach 5 to 10, a window's return hundreds) one TD
    step moves the hidden units far.  The actor's rule is scale-free once CACLA+Var's running variance has adapted
    (it steps by delta / sqrt(var); var starts at 1 and follows delta^2 at 0.001 a step).  A probe
    (docs/action.md), not an option of the package."""

    def __init__(self, n_obs, n_act, config, rng, scale: float):
        super().__init__(n_obs, n_act, config, rng)
        self.scale = float(scale)

    def update(self, obs, action, reward, next_obs, terminated):
        return super().update(obs, action, self.scale * reward, next_obs, terminated)


#: how many values ``critic_state`` gives
N_CRITIC_STATE = 13


def critic_state(env) -> np.ndarray:
    """What the reward depends on and the paper's 11 inputs do not show, read from the env now: the fingertip
    from the goal (3 values, in 25 cm), the target's displacement since the command (3, in 10 cm), the largest
    displacement of another object so far (in 5 cm), whether an object is off the table, whether the arm has
    touched the target and another object since the command, whether it touches the target now, the steps since
    the window began as a share of a window (above 1 after a changed command, whose window runs a full window
    from the change), and whether the command is met now, as it would be judged."""
    snap, g, m = env.snapshot(), env.goal, env.memory
    others = np.arange(len(snap.displacement)) != g.target
    return np.concatenate([
        np.clip((snap.hand - g.position(snap)) / 0.25, -1.0, 1.0),
        np.clip((snap.positions[g.target] - env.world.start_positions[g.target]) / 0.10, -1.0, 1.0),
        [min(1.0, float(m.max_displacement[others].max(initial=0.0)) / 0.05), float(snap.fallen.any()),
         float(m.ever_touched[g.target]), float(m.ever_touched[others].any()), float(snap.arm_contacts[g.target]),
         env.steps / env.config.episode_steps, float(env.judge(snap).success)]])


class AsymmetricCacla(CaclaAgent):
    """CACLA+Var whose critic also reads ``critic_state``, what the reward depends on and the actor cannot see
    (an asymmetric actor-critic: the critic is needed only in training, where the simulator knows it all); the
    actor reads the paper's inputs.  A critic blind to the target's shape, its displacement and the other objects
    values a state by their average, a level that is off at each state, and CACLA's rule compares every explored
    change with it.  ``attach`` gives the agent the env it reads (``train_agent`` and ``imitation_probe`` call
    it).  A probe (docs/action.md), not an option of the package."""

    def __init__(self, n_obs, n_act, config, rng, on: bool):
        super().__init__(n_obs, n_act, config, rng)
        self.critic = MLP(n_obs + N_CRITIC_STATE, config.critic_hidden, 1, rng, bounded=False,
                          init_scale=config.init_scale)
        self.env, self._x = None, None

    def attach(self, env) -> None:
        self.env = env

    def value(self, obs) -> float:
        """V of the env's state now, whose observation is ``obs``."""
        return float(self.critic.forward(np.concatenate([obs, critic_state(self.env)]))[0])

    def explore(self, obs, rng):
        self._x = np.concatenate([obs, critic_state(self.env)])  # the state the step starts from, as the critic sees it
        return super().explore(obs, rng)

    def update(self, obs, action, reward, next_obs, terminated):
        # V(s') from the env's state now (``value``); V(s) from the state the step started from
        delta = self.td_target(reward, next_obs, terminated) - float(self.critic.forward(self._x)[0])
        self.learn_critic(self._x, delta)
        return delta, self.actor_update(obs, action, delta)


def make_twin(env) -> ICubTableEnv:
    """A second env of ``env``'s config and vocabulary, reset once, for ``sync_twin`` to put in ``env``'s state."""
    twin = ICubTableEnv(env.config, vocab=env.vocab)
    twin.reset(seed=0)
    return twin


def sync_twin(twin, env) -> None:
    """Put ``twin`` (an ``ICubTableEnv`` of the same config) in ``env``'s state: the physics (``mj_copyData``) and
    what the env keeps of the command (its step, command, goal, memory, start positions, scene, last contacts and
    observation), so that a step of either with one change gives the same bits."""
    w, tw = env.world, twin.world
    mujoco.mj_copyData(tw.data, w.model, w.data)
    tw.scene, tw.step_contacts = w.scene, w.step_contacts
    tw.start_positions = w.start_positions.copy()
    for key in ("steps", "allow_termination", "action_index", "_governed", "slot"):
        setattr(twin, key, getattr(env, key))
    twin.target_code, twin._target_obs = env.target_code.copy(), env._target_obs.copy()
    twin.goal, twin.memory = copy.deepcopy(env.goal), copy.deepcopy(env.memory)
    twin._obs[:] = env._obs


class PairedCacla(CaclaAgent):
    """A diagnostic, not a learner an arm could use: CACLA+Var whose actor reads, in place of the TD error, the
    difference between the explored change and the actor's own greedy change taken **from the same state** by a
    twin of the env (``sync_twin``; the physics is deterministic):
    delta_pair = [r + gamma V(s')] - [r_greedy + gamma V(s'_greedy)].  V(s), whose error at the state is the level
    that CACLA's delta compares each change with (``advantage_probe.py``), cancels; in the twins of
    ``advantage_probe.py`` this difference ranks the changes at a state with correlation 0.87, against 0.68 for
    delta.  The critic learns by CACLA's TD(0) rule as usual.  How far would CACLA's rule carry the actor were its
    signal this good?  An arm in the world cannot try two changes from one state; the simulator can.
    ``attach`` gives the agent the env it twins (``train_agent`` and ``imitation_probe`` call it);
    ``twin_inputs(obs)`` makes the critic's input of the twin's next observation, read right after its step (the
    observation itself; ``imitation_probe.ScriptInputs`` adds its extra inputs, read from the twin)."""

    def __init__(self, n_obs, n_act, config, rng, on: bool):
        super().__init__(n_obs, n_act, config, rng)
        self.env = self.twin = None
        self._greedy = None  # (reward, next observation, terminated) of the greedy change from this step's state

    def attach(self, env) -> None:
        self.env, self.twin = env, make_twin(env)

    def explore(self, obs, rng):
        a = super().explore(obs, rng)
        sync_twin(self.twin, self.env)
        o, r, terminated, _, _ = self.twin.step(self.act(obs))
        self._greedy = (r, self.twin_inputs(o), terminated)
        return a

    def twin_inputs(self, obs):
        return obs

    def update(self, obs, action, reward, next_obs, terminated):
        v = self.value(obs)
        follow = self.td_target(reward, next_obs, terminated)
        greedy = self.td_target(*self._greedy)  # with the same critic as ``follow``
        self.learn_critic(obs, follow - v)
        self.pair_signal = follow - greedy
        return follow - v, self.actor_update(obs, action, self.pair_signal)


class PairedThresholdCacla(PairedCacla):
    """The paired diagnostic (``PairedCacla``) whose actor steps only where the paired signal stands out from its
    own spread, above ``k`` times its running root mean square (CACLA+Var's sqrt(var), tracked on it), as
    ``ThresholdCacla`` does with the TD error: do the confident steps of a good signal still undo a good
    behaviour?  A diagnostic (docs/action.md), not a learner."""

    def __init__(self, n_obs, n_act, config, rng, k: float):
        super().__init__(n_obs, n_act, config, rng, True)
        self.k = float(k)

    def actor_update(self, obs, action, delta: float) -> int:
        return super().actor_update(obs, action, delta if delta > self.k * math.sqrt(self.var) else -abs(delta))


class OracleCacla(PairedCacla):
    """A diagnostic, not a learner an arm could use: CACLA+Var whose actor reads, in place of the TD error, the
    true advantage of the explored change over its own greedy change at the state, measured in the simulator.  Two
    twins of the env (``sync_twin``) start from the state; one takes the explored change, the other the greedy
    one, and each then follows the greedy actor for ``horizon`` more steps or to the end of the command's window
    (``window_end``, set at each command: a changed command's window runs a full window from the change).  The
    twins know only the command given so far: before a change they go on with the old one.  The actor's signal is
    the difference of their discounted returns (gamma^k r_k; at the default gamma 0.7 and 15 steps the rest weighs
    gamma^16 = 0.003).  No critic enters it (the critic still learns by TD(0), unused).  Would CACLA's rule learn
    the task were its signal the truth?  An arm in the world cannot try two futures from one state; the simulator
    can.  ``rollout_inputs(twin)`` gives the function that makes the actor's input of each of a twin's observations
    in a rollout (the observation itself; ``imitation_probe.ScriptInputs`` adds its extra inputs, read from the
    twin and a copy of its script)."""

    def __init__(self, n_obs, n_act, config, rng, horizon: int):
        super().__init__(n_obs, n_act, config, rng, True)
        self.horizon = int(horizon)
        self.twin2 = None
        self.oracle = 0.0
        self.window_end = 0  # the env's step count at which the current command's window ends

    def attach(self, env) -> None:
        super().attach(env)
        self.twin2 = make_twin(env)

    def new_command(self) -> None:
        """Called at each command (``hook_new_command``): its window ends a full window from now."""
        self.window_end = self.env.steps + self.env.config.episode_steps

    def rollout_inputs(self, twin):
        return lambda obs: obs

    def future(self, twin, change) -> float:
        """The discounted return of ``change`` from the env's state, then the greedy actor, in ``twin``, to the
        horizon or the window's end (the twin's own ``truncated`` counts from the window's first command only)."""
        sync_twin(twin, self.env)
        inputs = self.rollout_inputs(twin)
        obs, g, disc = None, 0.0, 1.0
        for k in range(max(1, min(self.horizon + 1, self.window_end - self.env.steps))):
            obs, r, terminated, _, _ = twin.step(change if k == 0 else self.act(inputs(obs)))
            g += disc * r
            disc *= self.config.gamma
            if terminated:
                break
        return g

    def explore(self, obs, rng):
        a = CaclaAgent.explore(self, obs, rng)
        self.oracle = self.future(self.twin, a) - self.future(self.twin2, self.act(obs))
        return a

    def update(self, obs, action, reward, next_obs, terminated):
        delta = self.td_target(reward, next_obs, terminated) - self.value(obs)
        self.learn_critic(obs, delta)
        return delta, self.actor_update(obs, action, self.oracle)


def window_verdicts(agent):
    """``stream.train_stream``'s ``progress`` for ``agent``: its ``window_done`` told each training window's verdict
    (``SuccessImitation``); None for an agent that does not ask."""
    if not hasattr(agent, "window_done"):
        return None
    return lambda record: agent.window_done(record["success"])


class OutputStepCacla(CaclaAgent):
    """CACLA+Var whose every actor step moves the actor's output at the state a share ``eta`` (times the schedule's
    rate factor) of the way towards the explored change, to first order, whatever the gradient's size there: the
    learning rate of each step is eta |e|^2 / (e' D K D e), e the output error, D = diag(1 - y^2) the output tanh's
    slope and K = (|h|^2 + 1) I + (|x|^2 + 1) W2 diag((1 - h^2)^2) W2' the network's kernel at x (the parameters'
    Jacobian times its transpose), but never above CACLA's own rate (``actor_lr`` times the factor): where the
    output saturates its slope is near 0 and the rate for the share would grow without bound.  With CACLA's fixed
    rate the output moves by rate x that kernel, which at 0.05 carries a fresh actor's output about a third of the
    way to a change that may have been better only by chance.  A probe (docs/action.md), not an option of the
    package."""

    def __init__(self, n_obs, n_act, config, rng, eta: float):
        super().__init__(n_obs, n_act, config, rng)
        self.eta = float(eta)

    def rate(self, obs, err) -> float:
        """The learning rate at which one step at ``obs`` moves the output a share eta of ``err`` (first order),
        at most CACLA's own."""
        net = self.actor
        h = np.tanh(net.W1 @ obs + net.b1)
        y = np.tanh(net.W2 @ h + net.b2)
        de = (1.0 - y * y) * err
        w = net.W2 * (1.0 - h * h)
        moved = float(de @ ((h @ h + 1.0) * de + (obs @ obs + 1.0) * (w @ (w.T @ de))))
        cap = self.config.actor_lr * self.lr_scale
        return min(self.eta * self.lr_scale * float(err @ err) / moved, cap) if moved > 0.0 else cap

    def actor_step(self, obs, target) -> None:
        err = target - self.actor.forward(obs)
        self.actor.step(obs, err, self.rate(obs, err))


class Checkpoints:
    """Copies of an actor's weights at ``k`` evenly spaced points of a training plan of ``n`` commands (and before
    it), for a learning curve of the greedy actor measured after training, so the training itself is untouched.
    As ``stream.train_stream``'s ``progress`` it counts the commands trained (then calls ``then``, if given);
    ``curve`` writes each copy into the actor in turn, measures it, and puts the trained weights back."""

    def __init__(self, actor: MLP, n: int, k: int, then=None):
        if not 1 <= k <= n:
            raise ValueError(f"checkpoints: K must be 1..{n} (the plan's commands), got {k}")
        self.actor, self.then, self.done = actor, then, 0
        self.at = sorted({round(n * i / k) for i in range(1, k + 1)})
        self.saved = [(0, self._copy())]

    def _copy(self) -> dict:
        return {name: w.copy() for name, w in self.actor.params().items()}

    def __call__(self, record) -> None:
        self.done += 1
        if self.done in self.at:
            self.saved.append((self.done, self._copy()))
        if self.then is not None:
            self.then(record)

    def curve(self, measure) -> list[dict]:
        """``[{"commands": n, **measure()}, ...]`` for each copy, the trained weights restored after."""
        trained, out = self._copy(), []
        try:
            for n, weights in self.saved:
                for name, w in self.actor.params().items():
                    w[...] = weights[name]
                out.append({"commands": n, **measure()})
        finally:
            for name, w in self.actor.params().items():
                w[...] = trained[name]
        return out


def checkpointed(learner, n: int, k: int, then=None) -> Checkpoints:
    """``Checkpoints`` of ``learner``'s actor over a plan of ``n`` commands; refuses (``ValueError``) a learner that
    does not act as CACLA's does, by its ``actor`` (whose copies would not be what is measured)."""
    if type(learner).act is not CaclaAgent.act:
        raise ValueError("checkpoints go with one actor that acts as CACLA's does (not with --actor-per-verb or "
                         "this learner variant)")
    return Checkpoints(learner.actor, n, k, then)


def checkpoint_figures(env, agent, seed: int, protocol) -> dict:
    """The probe's evaluation, cut to what a learning curve shows (overall and by verb)."""
    m = evaluate(env, agent, seed, protocol)
    return {k: m[k] for k in ("overall", *env.vocab.actions)}


def learn_commanded(env) -> None:
    """Make ``env``'s ``applied_action`` the change commanded before the speed governor (``env.max_hand_step``)
    scaled it down (``info["governor_scale"]``), joint limits applied, so that the actor learns the movement it
    asked for and the governor only slows it in the world.  A probe (docs/action.md), not an option of the
    package."""
    step = env.step

    def commanded_step(action):
        out = step(action)
        info = out[4]
        info["applied_action"] = info["applied_action"] / info.get("governor_scale", 1.0)
        return out

    env.step = commanded_step


def _valued(cls, metavar: str, help: str, type=int):
    return cls, dict(type=type, default=type(0), metavar=metavar, help=help + " (a probe; 0: off, CACLA's own rule)")


def _switch(cls, help: str):
    return cls, dict(action="store_true", help=help + " (a probe)")


#: the probe's learner variants by option (``--critic-replay`` for ``critic_replay``; one at a time): the class, built
#: as ``cls(n_obs, n_act, config, rng, value)`` with the option's value its own parameter, and the option's argparse
#: keywords
VARIANTS = {
    "critic_replay": _valued(CriticReplay, "K", "K extra critic updates a step on replayed transitions"),
    "critic_lambda": _valued(CriticTraces, "L", "the critic learns by TD(L) with eligibility traces", float),
    "replay": _valued(FullReplay, "K", "K extra updates a step of the actor and the critic on replayed transitions"),
    "memory": _valued(ExternalMemory, "K", "K memory outputs the actor writes and reads back at the next step"),
    "recurrent": _valued(RecurrentActor, "K", "a recurrent actor trained by CACLA's rule through the last K steps"),
    "nstep": _valued(NStepCacla, "N", "actor and critic learn from N-step TD errors (1: the one-step rule)"),
    "actor_threshold": _valued(ThresholdCacla, "K", "the actor learns only where delta > K sqrt(var)", float),
    "coin": _switch(CoinCacla, "a control: the actor steps where a coin says, as often as delta > 0, whatever its sign"),
    "centred": _switch(CentredCacla, "the actor steps where delta is above the TD error a second network expects at "
                                     "the state"),
    "imitate_successes": _valued(SuccessImitation, "K", "after each step, K supervised actor steps towards the "
                                                        "changes of its own successful windows"),
    "imitate_greedy_successes": _valued(GreedySuccessImitation, "K", "the same towards its own greedy changes (noise "
                                                                     "left out) in successful windows"),
    "batch": _valued(BatchCacla, "N", "CACLA's rule fitted on batches of N steps, GAE advantages, the actor anchored "
                                      "where no better change was found"),
    "asymmetric": _switch(AsymmetricCacla, "the critic also reads what the reward depends on and the actor cannot "
                                           "see"),
    "one_joint": _switch(OneJointCacla, "explore one joint at a time, drawn at random at each step"),
    "paired": _switch(PairedCacla, "a diagnostic: the actor reads the explored change against the greedy one taken "
                                   "from the same state by a twin of the env"),
    "paired_threshold": _valued(PairedThresholdCacla, "K", "the paired diagnostic, the actor stepping only where its "
                                                           "signal is above K times its rms", float),
    "average": _valued(AveragedCacla, "TAU", "the greedy actor is a running average of the actor's weights, each "
                                             "moving a share TAU of the way at every step", float),
    "reward_scale": _valued(ScaledRewardCacla, "C", "the learner reads the reward times C", float),
    "oracle": _valued(OracleCacla, "H", "a diagnostic: the actor reads the true advantage of the explored change over "
                                        "the greedy one, twins of the env following the actor H steps"),
    "output_step": _valued(OutputStepCacla, "ETA", "each actor step moves the actor's output at the state a share ETA "
                                                   "of the way to the explored change", float),
    "explore_share": _valued(GreedyCriticCacla, "P", "explore at a share P of the steps, greedy at the others, the "
                                                     "critic learning from the greedy steps alone", float),
}


def add_variant_options(parser: argparse.ArgumentParser, keys) -> None:
    """The options of the learner variants ``keys`` (of ``VARIANTS``), one at a time."""
    group = parser.add_argument_group("learner variants (one at a time)")
    for k in keys:
        group.add_argument("--" + k.replace("_", "-"), **VARIANTS[k][1])


def chosen_variant(parser: argparse.ArgumentParser, args, keys) -> dict:
    """The variant options ``keys`` of ``args`` as {key: value}; the parser's one-line error where one is negative or
    more than one is set."""
    values = {k: getattr(args, k) for k in keys}
    names = ", ".join("--" + k.replace("_", "-") for k in keys)
    if any(v < 0 for v in values.values()):
        parser.error(f"{names} must be >= 0")
    if values.get("explore_share", 0) >= 1:
        parser.error("--explore-share must be below 1 (at 1 the critic never learns)")
    if sum(bool(v) for v in values.values()) > 1:
        parser.error(f"{names} go one at a time")
    return values


def stages_ablated(env, part: str) -> None:
    """Take one half of staged goals (``env.stages``) out of ``env``: "input", the stage block held at 0 (only the
    reward is staged), or "reward", the reward's distance to the verb's goal alone (the stage is only an input,
    ending as it would).  A probe (docs/action.md), not an option of the package."""
    if not env.config.stages:
        raise ValueError("--stages-without needs staged goals: add env.stages=true")
    if part not in ("input", "reward"):
        raise ValueError(f"--stages-without: expected input or reward, got {part!r}")
    if env.config.observe_stage_offset:
        raise ValueError("--stages-without takes apart staged goals as they were before the stage offset: add "
                         "env.observe_stage_offset=false")
    env._goal_views = env._goal_views._replace(stage=None)  # _observe no longer writes the stage block
    if part == "input":
        return
    block, shown = env._slices["stage"], {}
    set_command, step, reset, observe = env.set_command, env.step, env.reset, env.observe

    def show(obs):
        obs[block] = 0.0
        obs[block.start + shown["stages"].kind] = 1.0
        return obs

    def unpaid_set_command(*args, **kwargs):
        set_command(*args, **kwargs)
        shown["stages"], env.goal.stages = env.goal.stages, None
        env.memory.last_distance = hand_to_goal(env.snapshot(), env.goal)

    def unpaid_step(action):
        obs, reward, terminated, truncated, info = step(action)
        shown["stages"].advance(env.world.hand_position())
        info["stage"] = shown["stages"].name
        return show(obs), reward, terminated, truncated, info

    def unpaid_reset(**kwargs):
        obs, info = reset(**kwargs)
        info["stage"] = shown["stages"].name
        return show(obs), info

    env.set_command, env.step, env.reset = unpaid_set_command, unpaid_step, unpaid_reset
    env.observe = lambda: show(observe())


def train_agent(seed: int, overrides: dict, per_verb: bool = False, commanded: bool = False, checkpoints: int = 0,
                without: str = "", **variant):
    """The probe's actor trained on the default plan as a stream: ``(cfg, env, agent, seconds)``.  ``variant``:
    at most one of ``VARIANTS``'s options, non-zero.  With ``checkpoints`` K > 0 (one actor that acts as CACLA's
    does) the agent's ``checkpoints`` holds its actor's weights at K points of the plan (``Checkpoints``)."""
    cfg = with_overrides(Config(), {"seed": seed, **overrides})
    env = ICubTableEnv(cfg.env)
    if without:
        stages_ablated(env, without)
    if commanded:
        learn_commanded(env)
    scenes, pr = all_scenes(), cfg.protocol
    t0 = time.time()
    if set(variant) - set(VARIANTS):
        raise TypeError(f"unknown learner variants {sorted(set(variant) - set(VARIANTS))}")
    if sum(bool(v) for v in variant.values()) > 1:
        raise TypeError(f"learner variants go one at a time, got {sorted(k for k, v in variant.items() if v)}")
    rng = component_rng(seed, "cacla.init")
    chosen = next(((VARIANTS[k][0], v) for k, v in variant.items() if v), None)
    if per_verb:
        cfg = with_overrides(cfg, {"cacla.per_verb": True})
    split = cfg.cacla.per_verb or cfg.cacla.critic_per_verb or cfg.cacla.verb_heads
    if split and chosen is not None:
        raise TypeError("a learner variant does not go with a learner split by verb (--actor-per-verb, "
                        "cacla.per_verb, critic_per_verb or verb_heads)")
    if chosen is not None:
        cls, value = chosen
        agent = cls(env.observation_space.shape[0], env.action_space.shape[0], cfg.cacla, rng, value)
        if hasattr(agent, "new_command"):  # an agent that keeps a state through a command
            hook_new_command(env, agent)
        if hasattr(agent, "attach"):  # an agent that reads the env itself
            agent.attach(env)
    else:  # the package's learner for the config (one CACLA agent unless it is split by verb)
        agent = make_learner(env.observation_space.shape[0], env.action_space.shape[0], cfg.cacla, rng,
                             action_block(cfg.env))
    plan = training_plan(cfg.cacla.episodes_per_slot, component_rng(seed, "cacla.plan"), n_scenes=len(scenes),
                         shares=cfg.cacla.action_shares)
    progress = window_verdicts(agent)
    if checkpoints:
        progress = agent.checkpoints = checkpointed(agent, len(plan), checkpoints, progress)
    S.train_stream(env, agent, plan, scenes, component_rng(seed, "cacla.train"), pr, progress=progress)
    return cfg, env, agent, time.time() - t0


def evaluate(env, agent, seed: int, protocol, scenes=None) -> dict:
    """The probe's greedy evaluation: 36 chains of 5 commands (20 per pair), 45 first commands from the rest region,
    90 changed commands, true targets; the paper's pairs and scenes, or, with ``scenes``, every (verb, slot) pair
    of the env's vocabulary on those.  The figures of a results line, and ``chain_results`` (the chains'
    commands as ``rollout`` returns them)."""
    vocab, pr = env.vocab, protocol
    combos = ALL_COMBOS if scenes is None else [(a, s) for a in range(vocab.n_actions) for s in range(vocab.n_slots)]
    scenes = all_scenes() if scenes is None else scenes
    n = len(scenes)
    chains = S.run_chains(env, agent, S.stream_plan(combos, 20, component_rng(seed, "e1"), n, pr.chain_length),
                          pr.chain_length, scenes, component_rng(seed, "e2"), pr)
    rest = S.run_chains(env, agent, S.stream_plan(combos, 5, component_rng(seed, "e3"), n), 1, scenes,
                        component_rng(seed, "e4"), pr, start="rest")
    switches = S.run_switches(env, agent, S.stream_plan(combos, 10, component_rng(seed, "e5"), n), combos,
                              scenes, component_rng(seed, "e6"), pr)
    m = S.summarize_commands(chains, vocab)
    return {"overall": m["success_rate"], **{a: m["by_action"][a] for a in vocab.actions},
            "rest": S.summarize_commands(rest, vocab)["success_rate"],
            "switch": S.switch_summary(switches, vocab)["success_rate"],
            "chains": S.chain_summary(chains, pr.chain_length)["mean_completed"],
            "toward": m["push_toward_robot_rate"], "pairs": m["by_pair"], "fails": m["failures_by_reason"],
            "chain_results": chains}


def parse_overrides(parser: argparse.ArgumentParser, items: list[str]) -> dict:
    """``KEY=VALUE`` arguments (VALUE in JSON) as a dict; a bad one is the parser's one-line error."""
    overrides = {}
    for kv in items:
        key, sep, value = kv.partition("=")
        if not sep:
            parser.error(f"{kv!r} is not KEY=VALUE")
        try:
            overrides[key] = json.loads(value)
        except json.JSONDecodeError:
            parser.error(f"{kv!r}: the value must be JSON (a number, true/false, \"text\")")
    return overrides


def probe(seed: int, overrides: dict, per_verb: bool = False, commanded: bool = False, checkpoints: int = 0,
          without: str = "", **variant) -> dict:
    cfg, env, agent, train_s = train_agent(seed, overrides, per_verb, commanded, checkpoints, without, **variant)
    metrics = evaluate(env, agent, seed, cfg.protocol)
    if checkpoints:  # after the trained actor's own figures, so they are those of a run without checkpoints
        metrics["curve"] = agent.checkpoints.curve(lambda: checkpoint_figures(env, agent, seed, cfg.protocol))
    env.close()
    metrics.pop("chain_results")
    return {"seed": seed, "train_s": round(train_s, 1), **metrics,
            **({"fits": agent.fits} if hasattr(agent, "fits") else {}),
            "over": {**overrides, **({"actor_per_verb": True} if per_verb else {}),
                     **({"learn_commanded": True} if commanded else {}),
                     **({"stages_without": without} if without else {}),
                     **{k: v for k, v in variant.items() if v}}}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--actor-per-verb", action="store_true",
                   help="one actor-critic per verb instead of one shared by all (as cacla.per_verb=true)")
    p.add_argument("--learn-commanded", action="store_true",
                   help="the actor learns the change it commanded, before the speed governor slowed it (a probe)")
    p.add_argument("--checkpoints", type=int, default=0, metavar="K",
                   help="also measure the greedy actor at K evenly spaced points of training and before it, after "
                        "training, as 'curve' (a learner that acts as CACLA's does; the trained actor's figures "
                        "are unchanged)")
    p.add_argument("--stages-without", choices=("input", "reward"), default="",
                   help="with env.stages=true: the stage block held at 0 (input), or the reward's distance to the "
                        "verb's goal alone (reward) (a probe)")
    add_variant_options(p, VARIANTS)
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")
    args = p.parse_args(argv)
    if args.checkpoints < 0:
        p.error("--checkpoints must be >= 0")
    if not args.critic_lambda < 1.0:
        p.error("--critic-lambda must be in [0, 1)")
    overrides = parse_overrides(p, args.overrides)
    try:
        variant = chosen_variant(p, args, VARIANTS)
        print(json.dumps(probe(args.seed, overrides, args.actor_per_verb, args.learn_commanded, args.checkpoints,
                               args.stages_without, **variant)))
    except ValueError as exc:
        print(f"stream_probe: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
