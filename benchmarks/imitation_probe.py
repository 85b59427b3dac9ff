"""Can the paper's actor network hold the behaviour the command stream asks for?  A diagnostic, not a learner.

The scripted arm of ``stream_ceiling.py`` meets nearly every bar of the stream; CACLA's actor, trained by
reward, succeeds on under a third of the commands.  That gap is either the network (11 inputs, 40 hidden
units, a reactive map from the state to a joint change: can it express the script's behaviour at all?) or
the learning (CACLA does not find a behaviour the network could express).  This probe tells them apart: it
fits an actor of the paper's shape (``CaclaConfig.actor_hidden`` tanh units, tanh outputs, the same inputs)
to the scripted arm's joint changes by supervised regression, with DAgger (Ross et al. 2011: each round runs
the network fitted so far, the script labels the states it visits, and the network is refitted on all the
labels), then measures it with ``stream_probe.evaluate``, the probes' evaluation, on the same commands.

Nothing here is a way to train the model: the package's actor learns from reward alone, and no learner of
it sees the script.  Commands for the labels come from chains of 5 on the probe's pairs and scenes, drawn
from their own seeds, apart from the evaluation's.

    python benchmarks/imitation_probe.py --seed 0 [--rounds 4] [--commands 600] [--hidden H] [--recurrent]
                                         [--extra target|moved|touched|phase ...]            # fit by DAgger
    python benchmarks/imitation_probe.py --seed 0 --learner cacla --extra target --extra phase   # by reward
    python benchmarks/imitation_probe.py --seed 0 --learner dagger+cacla [--critic-first] --extra target --extra phase
        [--nstep N | --actor-threshold K | --coin | --centred | --imitate-successes K | --imitate-greedy-successes K
         | --batch N | --explore-share P
         | --asymmetric | --paired | --paired-threshold K | --one-joint | --average TAU | --output-step ETA
         | --oracle H]
        [--checkpoints K]

The last fits the network, then trains it on as CACLA's actor by reward (does CACLA keep what it is given?);
``--checkpoints K`` also measures it at K points of that training (``curve``).
Prints one JSON line: the evaluation's figures (with dagger+cacla, the fitted network's under ``fitted``), and
each round's labels and fit error.
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import json
import sys
import time

import numpy as np

from stream_ceiling import ScriptedArm  # this folder
from stream_probe import (VARIANTS, Checkpoints, WrappedAgent, add_variant_options, checkpoint_figures, checkpointed,
                          chosen_variant, evaluate, hook_new_command, parse_overrides, window_verdicts)

from actionwords import stream as S
from actionwords.analysis.stats import ALL_COMBOS
from actionwords.cacla import MLP, CaclaAgent, training_plan
from actionwords.config import Config, with_overrides
from actionwords.lexicon import all_scenes
from actionwords.seeding import component_rng
from actionwords.world.env import ICubTableEnv


#: what ``--extra`` may add to the network's inputs, beyond the actor's: what the script steers by
EXTRAS = ("target", "moved", "touched", "phase")
#: the learner variants of ``stream_probe`` the cacla learners here take (``--nstep`` ...)
IMITATION_VARIANTS = ("nstep", "actor_threshold", "coin", "centred", "imitate_successes", "imitate_greedy_successes",
                      "batch", "explore_share", "asymmetric", "paired", "paired_threshold", "one_joint", "average",
                      "output_step", "oracle")
MAX_WAYPOINTS = 6  # the most waypoints a plan of the script has (push: 5); the phase is one of them, one-hot


def n_extra_inputs(extras: tuple[str, ...]) -> int:
    """How many values ``extra_inputs`` adds for ``extras``."""
    return (3 * ("target" in extras) + 3 * ("moved" in extras) + ("touched" in extras)
            + MAX_WAYPOINTS * ("phase" in extras))


def extra_inputs(env, script: ScriptedArm, extras: tuple[str, ...]) -> np.ndarray:
    """``target``: the fingertip relative to the commanded object's centre where it is now, in units of 25 cm
    (3 values); ``moved``: how far that object has moved since the command came, in units of 10 cm (3 values:
    what an eye tracking it sees, not the script's plan); ``touched``: 1 once the arm has touched that object since
    the command came, else 0 (a latch of the touch sense); ``phase``: which waypoint of its plan the script is
    heading for, counted from the last, one-hot."""
    out = []
    w = env.world
    if "target" in extras:
        out.append(np.clip((w.hand_position() - w.object_positions()[env.goal.target]) / 0.25, -1.0, 1.0))
    if "moved" in extras:
        t = env.goal.target
        out.append(np.clip((w.object_positions()[t] - w.start_positions[t]) / 0.10, -1.0, 1.0))
    if "touched" in extras:
        out.append(np.array([float(env.memory.ever_touched[env.goal.target])]))
    if "phase" in extras:
        out.append(np.eye(MAX_WAYPOINTS)[min(len(script.waypoints), MAX_WAYPOINTS) - 1])
    return np.concatenate(out) if out else np.zeros(0)


class Recurrent:
    """An Elman network of the actor's shape: h_t = tanh(W1 x_t + U h_{t-1} + b1), y_t = tanh(W2 h_t + b2), its
    state 0 at each command (``reset``)."""

    def __init__(self, n_in: int, n_hidden: int, n_out: int, rng: np.random.Generator, init_scale: float):
        self.W1 = rng.uniform(-init_scale, init_scale, (n_hidden, n_in))
        self.U = rng.uniform(-0.1, 0.1, (n_hidden, n_hidden))
        self.b1 = np.zeros(n_hidden)
        self.W2 = rng.uniform(-init_scale, init_scale, (n_out, n_hidden))
        self.b2 = np.zeros(n_out)
        self.reset()

    def params(self) -> dict[str, np.ndarray]:
        return {"W1": self.W1, "U": self.U, "b1": self.b1, "W2": self.W2, "b2": self.b2}

    def reset(self) -> None:
        self.h = np.zeros(self.b1.size)

    def __call__(self, x):
        self.h = np.tanh(self.W1 @ x + self.U @ self.h + self.b1)
        return np.tanh(self.W2 @ self.h + self.b2)


class Feedforward:
    """The actor's own shape (an ``MLP``) behind the same interface: no state."""

    def __init__(self, net: MLP):
        self.net = net
        self.W1 = net.W1

    def params(self) -> dict[str, np.ndarray]:
        return self.net.params()

    def reset(self) -> None:
        pass

    def __call__(self, x):
        return self.net.forward(x)


class Labeller:
    """An agent for ``rollout``: it acts with the fitted network (or, before any fit, the script) and records
    each state with the script's action there, one sequence a command."""

    config = None  # rollout reads agent.config only when learning

    def __init__(self, env, net: "Recurrent | Feedforward | None", extras: tuple[str, ...] = ()):
        self.env, self.script, self.net, self.extras = env, ScriptedArm(env), net, extras
        self.states: list[np.ndarray] = []
        self.labels: list[np.ndarray] = []
        self.starts: list[int] = []  # where each command's states begin
        self._memory = None

    def act(self, obs):
        if self.env.memory is not self._memory:  # a new command
            self._memory = self.env.memory
            self.starts.append(len(self.states))
            if self.net is not None:
                self.net.reset()
        label = self.script.act(obs)  # the script keeps its own plan of the command, whoever acts
        x = np.concatenate([obs, extra_inputs(self.env, self.script, self.extras)])
        self.states.append(x)
        self.labels.append(np.clip(label, -1.0, 1.0))
        return label if self.net is None else self.net(x)

    def sequences(self) -> tuple[np.ndarray, np.ndarray]:
        """(commands, steps, inputs) and (commands, steps, 4): the states and labels by command."""
        bounds = self.starts + [len(self.states)]
        lengths = {b - a for a, b in zip(bounds, bounds[1:])}
        if len(lengths) != 1:
            raise RuntimeError(f"commands of different lengths {sorted(lengths)}")  # pragma: no cover
        n = lengths.pop()
        return (np.array(self.states).reshape(len(self.starts), n, -1),
                np.array(self.labels).reshape(len(self.starts), n, -1))

    def hidden(self, obs):
        return np.zeros(1)


class Fitted:
    """The fitted network as an agent for ``stream_probe.evaluate`` (with ``extras``, a script runs beside it
    only to say where its plan is; its actions are not used)."""

    config = None

    def __init__(self, env, net: "Recurrent | Feedforward", extras: tuple[str, ...] = ()):
        self.env, self.net, self.extras = env, net, extras
        self.script = ScriptedArm(env)
        self._memory = None

    def _inputs(self, obs):
        if self.env.memory is not self._memory:  # a new command: a recurrent network starts afresh
            self._memory = self.env.memory
            self.net.reset()
        if not self.extras:
            return obs
        self.script.act(obs)
        return np.concatenate([obs, extra_inputs(self.env, self.script, self.extras)])

    def act(self, obs):
        return self.net(self._inputs(obs))

    def hidden(self, obs):
        return np.zeros(1)


class ScriptInputs(WrappedAgent):
    """A CACLA actor-critic of the configured sizes that reads ``extras`` (what the script steers by) beyond the
    actor's inputs, learning by reward alone as the package's actor does (``--learner cacla``): does CACLA learn
    the stream once it is told where the target is and which phase of the movement it is in?  The script runs
    beside it only to say where its plan is; its actions are not used."""

    def __init__(self, env, config, rng, extras: tuple[str, ...], variant: tuple[str, object] | None = None):
        self.env, self.extras, self.config = env, extras, config
        n_in = env.observation_space.shape[0] + n_extra_inputs(extras)
        n_act = env.action_space.shape[0]
        self.agent = (VARIANTS[variant[0]][0](n_in, n_act, config, rng, variant[1]) if variant
                      else CaclaAgent(n_in, n_act, config, rng))
        if hasattr(self.agent, "new_command"):  # a learner that keeps a state through a command
            hook_new_command(env, self.agent)
        if hasattr(self.agent, "attach"):  # a learner that reads the env itself
            self.agent.attach(env)
        if hasattr(self.agent, "twin_inputs"):  # a twin's next inputs, read from the twin and a copy of the script
            self.agent.twin_inputs = self._twin_inputs
        if hasattr(self.agent, "rollout_inputs"):  # the same through a rollout of a twin (``OracleCacla``)
            self.agent.rollout_inputs = self._rollout_inputs
        self.script = ScriptedArm(env)
        self._cache: tuple[object, int, np.ndarray] | None = None  # (command memory, step, inputs): once a state

    def _inputs(self, obs):
        env = self.env
        c = self._cache
        if c is not None and c[0] is env.memory and c[1] == env.steps:  # asked again in the same state
            return c[2]
        self.script.act(obs)  # the script's plan follows the arm, whoever acts (once a step)
        x = np.concatenate([obs, extra_inputs(env, self.script, self.extras)])
        self._cache = (env.memory, env.steps, x)
        return x

    def _twin_inputs(self, obs):
        """The inputs at a twin's next observation ``obs`` (``stream_probe.PairedCacla``): its own target, and the
        phase of a copy of the script, planned as far as the env's state it was twinned from and then following
        the twin's arm, as the script follows the env's at its next step."""
        twin = self.agent.twin
        script = self._twin_script(twin)
        script.act(obs)
        return np.concatenate([obs, extra_inputs(twin, script, self.extras)])

    def _twin_script(self, twin) -> ScriptedArm:
        """A copy of the script, planned as far as the env's state ``twin`` was twinned from, following ``twin``."""
        script = copy.copy(self.script)
        script.env, script.waypoints, script._memory = twin, [p.copy() for p in self.script.waypoints], twin.memory
        return script

    def _rollout_inputs(self, twin):
        """The inputs at each of ``twin``'s observations through a rollout from the env's state (``OracleCacla``):
        its own target, and the phase of a copy of the script that follows the twin's arm step by step."""
        script = self._twin_script(twin)

        def inputs(obs):
            script.act(obs)
            return np.concatenate([obs, extra_inputs(twin, script, self.extras)])

        return inputs

    def act(self, obs):
        return self.agent.act(self._inputs(obs))

    def explore(self, obs, rng):
        self._explored = self._inputs(obs)
        return self.agent.explore(self._explored, rng)

    def hidden(self, obs):
        return self.agent.hidden(self._inputs(obs))

    def update(self, obs, action, reward, next_obs, terminated):
        x = self._explored  # the inputs the action was explored at (the env has stepped since)
        return self.agent.update(x, action, reward, self._inputs(next_obs), terminated)


def fit(net: MLP, X: np.ndarray, Y: np.ndarray, rng: np.random.Generator, epochs: int, batch: int = 128,
        lr: float = 3e-3) -> float:
    """Minibatch Adam on 0.5 |Y - net(X)|^2, in place; returns the last epoch's mean squared error."""
    params, state, mse = net.params(), {}, float("nan")
    for _ in range(epochs):
        order = rng.permutation(len(X))
        errs = []
        for start in range(0, len(X), batch):
            idx = order[start:start + batch]
            x, y = X[idx], Y[idx]
            h = np.tanh(x @ net.W1.T + net.b1)
            out = np.tanh(h @ net.W2.T + net.b2)
            err = out - y
            errs.append(float(np.mean(err * err)))
            dz = err * (1.0 - out * out) / len(idx)
            dh = (dz @ net.W2) * (1.0 - h * h)
            _adam(params, {"W2": dz.T @ h, "b2": dz.sum(0), "W1": dh.T @ x, "b1": dh.sum(0)}, state, lr)
        mse = float(np.mean(errs))
    return mse


def _adam(params: dict, grads: dict, state: dict, lr: float) -> None:
    """One Adam step (Kingma & Ba; beta 0.9 and 0.999) of ``params`` in place; ``state`` keeps its moments."""
    state["t"] = t = state.get("t", 0) + 1
    for k, g in grads.items():
        m = state.setdefault("m" + k, np.zeros_like(g))
        v = state.setdefault("v" + k, np.zeros_like(g))
        m *= 0.9
        m += 0.1 * g
        v *= 0.999
        v += 0.001 * g * g
        params[k] -= lr * (m / (1 - 0.9 ** t)) / (np.sqrt(v / (1 - 0.999 ** t)) + 1e-8)


def fit_recurrent(net: Recurrent, X: np.ndarray, Y: np.ndarray, rng: np.random.Generator, epochs: int,
                  batch: int = 32, lr: float = 3e-3) -> float:
    """Minibatch Adam on 0.5 |Y - net(X)|^2 over whole commands (X: commands x steps x inputs), by
    backpropagation through all of a command's steps, each command from the state 0; returns the last epoch's
    mean squared error."""
    params, state, mse = net.params(), {}, float("nan")
    T = X.shape[1]
    for _ in range(epochs):
        errs = []
        order = rng.permutation(len(X))
        for start in range(0, len(X), batch):
            x, y = X[order[start:start + batch]], Y[order[start:start + batch]]
            hs = [np.zeros((len(x), net.b1.size))]
            for t in range(T):
                hs.append(np.tanh(x[:, t] @ net.W1.T + hs[-1] @ net.U.T + net.b1))
            H = np.stack(hs[1:], axis=1)  # (B, T, hidden)
            out = np.tanh(H @ net.W2.T + net.b2)
            err = out - y
            errs.append(float(np.mean(err * err)))
            dz = err * (1.0 - out * out) / (len(x) * T)
            grads = {"W2": np.einsum("bto,bth->oh", dz, H), "b2": dz.sum((0, 1)),
                     "W1": np.zeros_like(net.W1), "U": np.zeros_like(net.U), "b1": np.zeros_like(net.b1)}
            dh_next = np.zeros((len(x), net.b1.size))
            for t in range(T - 1, -1, -1):
                dh = (dz[:, t] @ net.W2 + dh_next) * (1.0 - H[:, t] ** 2)
                grads["W1"] += dh.T @ x[:, t]
                grads["U"] += dh.T @ hs[t]
                grads["b1"] += dh.sum(0)
                dh_next = dh @ net.U
            _adam(params, grads, state, lr)
        mse = float(np.mean(errs))
    return mse


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--rounds", type=int, default=4, help="DAgger rounds after the script's own (default 4)")
    p.add_argument("--commands", type=int, default=600,
                   help="commands labelled a round, rounded down to a whole number per (verb, slot) pair (default 600: "
                        "594)")
    p.add_argument("--epochs", type=int, default=20, help="epochs of each fit (default 20)")
    p.add_argument("--hidden", type=int, default=None, help="hidden units (default: the actor's, 40)")
    p.add_argument("--recurrent", action="store_true",
                   help="a recurrent network (Elman: the hidden units also read their own values of the step before, "
                        "0 at each command), fitted through whole commands, instead of the actor's feedforward one")
    p.add_argument("--learner", choices=("dagger", "cacla", "dagger+cacla"), default="dagger",
                   help="dagger: fit the network to the script (default); cacla: train the probe's CACLA actor "
                        "by reward on the actor's inputs plus --extra, on the default plan; dagger+cacla: fit, "
                        "then go on training the fitted network as CACLA's actor by reward (does CACLA keep what "
                        "it is given?)")
    p.add_argument("--critic-first", action="store_true",
                   help="dagger+cacla: the critic first learns the fitted actor's values, the actor held still")
    p.add_argument("--checkpoints", type=int, default=0, metavar="K",
                   help="dagger+cacla: also measure the greedy actor at K points of CACLA's training and before it "
                        "(a learner that acts as CACLA's does; the trained actor's figures are unchanged)")
    add_variant_options(p, IMITATION_VARIANTS)
    p.add_argument("--extra", action="append", default=[], choices=EXTRAS,
                   help="more inputs than the actor's: 'target' (the fingertip relative to the commanded object, "
                        "where it is now), 'moved' (how far that object has moved since the command), 'touched' "
                        "(whether the arm has touched it since) and/or 'phase' (the script's waypoint); repeatable")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE", help="config overrides (JSON values), as for "
                                                                       "stream_probe.py")
    args = p.parse_args(argv)
    overrides = parse_overrides(p, args.overrides)
    if args.rounds < 0 or args.commands < 5 or args.epochs < 1 or (args.hidden is not None and args.hidden < 1):
        p.error("--rounds must be >= 0, --commands >= 5, --epochs and --hidden >= 1")
    extras = tuple(e for e in EXTRAS if e in args.extra)
    if args.critic_first and args.learner != "dagger+cacla":
        p.error("--critic-first goes with --learner dagger+cacla")
    if args.checkpoints < 0 or (args.checkpoints and args.learner != "dagger+cacla"):
        p.error("--checkpoints K (K >= 0) goes with --learner dagger+cacla")
    if args.critic_first and (args.imitate_successes or args.imitate_greedy_successes):
        p.error("--critic-first and --imitate-successes do not go together (the critic's phase judges no window)")
    chosen = [(k, v) for k, v in chosen_variant(p, args, IMITATION_VARIANTS).items() if v]
    if chosen and args.learner == "dagger":
        p.error("the learner variants go with --learner cacla or dagger+cacla")
    variant = chosen[0] if chosen else None
    if args.checkpoints and variant and VARIANTS[variant[0]][0].act is not CaclaAgent.act:
        p.error(f"--checkpoints does not go with --{variant[0].replace('_', '-')} (its actor acts otherwise)")
    if args.learner == "cacla":
        fitting = [f"--{k}" for k in ("rounds", "commands", "epochs", "hidden", "recurrent")
                   if getattr(args, k) != p.get_default(k)]
        if fitting:
            p.error(f"{', '.join(fitting)} set how the network is fitted to the script; --learner cacla fits none "
                    f"(set the actor's size with cacla.actor_hidden=H)")
        return learn_by_reward(args.seed, extras, overrides, variant)
    cfg = with_overrides(Config(), {"seed": args.seed, **overrides})
    env = ICubTableEnv(cfg.env)
    scenes, pr = all_scenes(), cfg.protocol
    n_act = env.action_space.shape[0]
    n_obs = env.observation_space.shape[0] + n_extra_inputs(extras)
    init = component_rng(args.seed, "imitation.init")
    hidden = args.hidden or cfg.cacla.actor_hidden
    net = (Recurrent(n_obs, hidden, n_act, init, cfg.cacla.init_scale) if args.recurrent
           else Feedforward(MLP(n_obs, hidden, n_act, init, bounded=True, init_scale=cfg.cacla.init_scale)))
    fit_rng = component_rng(args.seed, "imitation.fit")
    X, Y, rounds, t0 = [], [], [], time.time()
    per_combo = max(1, args.commands // len(ALL_COMBOS))
    for r in range(args.rounds + 1):
        labeller = Labeller(env, None if r == 0 else net, extras)
        plan = S.stream_plan(ALL_COMBOS, per_combo, component_rng(args.seed, f"imitation.plan{r}"), len(scenes),
                             pr.chain_length)
        S.run_chains(env, labeller, plan, pr.chain_length, scenes, component_rng(args.seed, f"imitation.starts{r}"),
                     pr)
        if args.recurrent:
            xs, ys = labeller.sequences()
            X.append(xs)
            Y.append(ys)
            mse = fit_recurrent(net, np.concatenate(X), np.concatenate(Y), fit_rng, args.epochs)
        else:
            X.append(np.array(labeller.states))
            Y.append(np.array(labeller.labels))
            mse = fit(net.net, np.concatenate(X), np.concatenate(Y), fit_rng, args.epochs)
        rounds.append({"round": r, "labels": sum(x.size // x.shape[-1] for x in X), "fit_mse": round(mse, 4)})
    fit_s = time.time() - t0
    metrics = evaluate(env, Fitted(env, net, extras), args.seed, pr)
    metrics.pop("chain_results")
    if args.learner == "dagger+cacla":
        if args.recurrent:
            p.error("--learner dagger+cacla takes the feedforward network (leave out --recurrent)")
        metrics = {"fitted": metrics, **go_on_by_reward(env, cfg, net.net, extras, args.seed, args.critic_first,
                                                             variant, args.checkpoints)}
    env.close()
    print(json.dumps({"probe": "imitation", "seed": args.seed, "fit_s": round(fit_s, 1), **metrics,
                      "rounds": rounds, "over": {"rounds": args.rounds, "commands": args.commands,
                                                 "epochs": args.epochs, "hidden": net.W1.shape[0], **overrides,
                                                 **({"recurrent": True} if args.recurrent else {}),
                                                 **({"learner": args.learner} if args.learner != "dagger" else {}),
                                                 **({"critic_first": True} if args.critic_first else {}),
                                                 **(dict([variant]) if variant else {}),
                                                 **({"extra": list(extras)} if extras else {})}}))
    return 0


def train(env, agent: ScriptInputs, plan, scenes, rng, protocol, checkpoints: int = 0) -> Checkpoints | None:
    """``stream.train_stream`` of ``agent``, its learner told each window's verdict if it asks for it
    (``stream_probe.SuccessImitation``); with ``checkpoints`` K > 0, the actor's weights at K points of the plan."""
    progress = window_verdicts(agent.agent)
    if checkpoints:
        progress = checkpointed(agent.agent, len(plan), checkpoints, progress)
    S.train_stream(env, agent, plan, scenes, rng, protocol, progress=progress)
    return progress if checkpoints else None


def as_cacla_actor(env, cfg, net: MLP, extras: tuple[str, ...], seed: int,
                   variant: tuple[str, object] | None = None) -> ScriptInputs:
    """A CACLA agent reading ``extras`` whose actor is a copy of ``net`` (its critic fresh); ``variant``: one of
    ``stream_probe.VARIANTS`` and its value, for another rule than CACLA's."""
    agent = ScriptInputs(env, cfg.cacla, component_rng(seed, "cacla.init"), extras, variant)
    if agent.agent.actor.W1.shape != net.W1.shape:
        raise ValueError("the fitted network must have the actor's size (cacla.actor_hidden)")
    for k, v in net.params().items():
        agent.agent.actor.params()[k][...] = v
    return agent


def go_on_by_reward(env, cfg, net: MLP, extras: tuple[str, ...], seed: int, critic_first: bool = False,
                    variant: tuple[str, object] | None = None, checkpoints: int = 0) -> dict:
    """The fitted network as the actor of a CACLA agent (a fresh critic), trained by reward on the probe's default
    plan and stream, then evaluated as the probe evaluates.  With ``critic_first``, the critic first learns the
    fitted actor's values on a plan of the same length, the actor held still (its learning rate 0).  With
    ``checkpoints`` K > 0, also ``curve``: the greedy actor measured at K points of that training and before it."""
    agent = as_cacla_actor(env, cfg, net, extras, seed, variant)
    scenes = all_scenes()
    if critic_first:
        config = agent.agent.config
        agent.agent.config = dataclasses.replace(config, actor_lr=0.0)
        plan = training_plan(cfg.cacla.episodes_per_slot, component_rng(seed, "critic.plan"), n_scenes=len(scenes))
        S.train_stream(env, agent, plan, scenes, component_rng(seed, "critic.train"), cfg.protocol)
        agent.agent.config = config
    plan = training_plan(cfg.cacla.episodes_per_slot, component_rng(seed, "cacla.plan"), n_scenes=len(scenes))
    saved = train(env, agent, plan, scenes, component_rng(seed, "cacla.train"), cfg.protocol, checkpoints)
    metrics = evaluate(env, agent, seed, cfg.protocol)
    metrics.pop("chain_results")
    if saved is not None:  # after the trained actor's own figures, so they are those of a run without checkpoints
        metrics["curve"] = saved.curve(lambda: checkpoint_figures(env, agent, seed, cfg.protocol))
    return metrics


def learn_by_reward(seed: int, extras: tuple[str, ...], overrides: dict,
                    variant: tuple[str, object] | None = None) -> int:
    """``--learner cacla``: the probe's actor (``stream_probe.py``'s plan and stream) with the extra inputs."""
    cfg = with_overrides(Config(), {"seed": seed, **overrides})
    env = ICubTableEnv(cfg.env)
    scenes, pr, t0 = all_scenes(), cfg.protocol, time.time()
    agent = ScriptInputs(env, cfg.cacla, component_rng(seed, "cacla.init"), extras, variant)
    plan = training_plan(cfg.cacla.episodes_per_slot, component_rng(seed, "cacla.plan"), n_scenes=len(scenes))
    train(env, agent, plan, scenes, component_rng(seed, "cacla.train"), pr)
    train_s = time.time() - t0
    metrics = evaluate(env, agent, seed, pr)
    metrics.pop("chain_results")
    env.close()
    print(json.dumps({"probe": "cacla with script inputs", "seed": seed, "train_s": round(train_s, 1), **metrics,
                      "over": {**overrides, "learner": "cacla", "extra": list(extras),
                               **(dict([variant]) if variant else {})}}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
